"""The mutation table of docs/conformance.md from a run's results: every surviving mutant sorted (A-142).

    python mutation/survivors.py [--results DIR]

Reads ``DIR/<module>.txt`` (default ``mutation/results``, written by ``mutation/mutate.py``), finds the
function each surviving mutant sits in (in the committed source), and sorts it as *equivalent* (it means
the same to every case a vector file can hold), *outside the vectors* (the adapter protocol cannot reach
it) or *not killed*, each with its reason: by the shape of the change (a wrapped message, an annotation, a
default) or by a rule below naming the module, the function and a fragment of the mutated line. Prints the
table and, per module, the reasons with their counts and every mutant not killed.
"""

from __future__ import annotations

import argparse
import ast
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENT, OUTSIDE, NOT_KILLED = "equivalent", "outside", "not killed"

WRAPPED = (
    EQUIVALENT,
    "the message wrapped in XX…XX: it still names the argument and holds the rule, all a vector checks "
    "(A-100)",
)
BY_SHAPE = {
    "message": WRAPPED,
    "annotation": (OUTSIDE, "type annotations and aliases"),
    "default": (OUTSIDE, "a default of a parameter every caller on a vector's path passes"),
}
BUILT = "checks of arguments the adapter or the mission builds itself"
RANDOM = "a path that needs a random stream (a new mission, message drops)"
FLAGS = "dataclass flags, read-only views and properties no vector path reads"
ADAPTER_BELIEFS = "the adapter checks the beliefs' form and count first (one list per agent)"
FAST_BELIEFS = (
    "the fast path of the belief check, which only a mission's own float64 arrays take (valid by "
    "construction), while the adapter's lists take the checked path"
)
RATIO = (
    "second = 0 still gives +inf (float64 top / 0 is +inf, a warning, not an error), and second = 1 "
    "cannot occur: top >= second in a belief that sums to 1"
)
RULES: tuple[tuple[str, str, str, str, str], ...] = (
    # (module stem, function, fragment of the change "old => new", class, reason); "" matches any
    ("completion", "coordination_applies", 'check_int("eta"', OUTSIDE, "η comes from the layout (Eq. (5))"),
    ("completion", "fixed_outcome", "_check_counts(", OUTSIDE, "the mission passes its layout's N(0)"),
    ("completion", "fixed_outcome", 'check_int("l"', OUTSIDE, "MissionOptions has checked l before"),
    ("completion", "fixed_outcome", "", EQUIVALENT, "the wording of A-192's message beyond its rule"),
    ("completion", "coordination_applies", "def coordination_applies", OUTSIDE, BY_SHAPE["default"][1]),
    ("consensus", "average_consensus", "max_iter: int = 10_000", EQUIVALENT,
     "the in-mission cap 10,000 → 10,001: every average consensus of the missions settles within 135"),
    ("consensus", "average_consensus", "_check_drop", OUTSIDE, RANDOM),
    ("consensus", "_check_drop", "", OUTSIDE, RANDOM),
    ("consensus", "member_gain", 'check_int("XXn_membersXX"', OUTSIDE,
     "the mission passes the number of agents that agree, two or more"),
    ("consensus", "_check_alpha", "PROBABILITY_ATOL", OUTSIDE, "refimpl's own tolerance for sums (A-024)"),
    ("consensus", "_check_gain", 'fail("gain", gain, f"gain * max_degree', EQUIVALENT,
     "the name changed, but the rule's own words ('gain * max_degree') still name gain"),
    ("mission", "Mission.__init__", "true_states", OUTSIDE, RANDOM),
    ("mission", "Mission._randomness", "", OUTSIDE, BUILT),
    ("mission", "draw_mission", "", OUTSIDE, RANDOM),
    ("mission", "Mission._record", "links = ", OUTSIDE,
     "the realised deliveries: an input, not in the outcome"),
    ("mission", "Mission._ask", "step=", OUTSIDE, "the step number in a failing policy's message"),
    ("options", "<module>", "_NOT_IN_VECTORS", OUTSIDE, "what only the generator reads"),
    ("options", "MissionOptions", "@dataclass", OUTSIDE, FLAGS),
    ("options", "MissionOptions", "", OUTSIDE, "a default of an option every case states"),
    ("options", "MissionOptions.__post_init__", "object.__setattr__", EQUIVALENT,
     "the conversion to float or bool of a value that already is one"),
    ("options", "MissionOptions.changed_readings", "", OUTSIDE, "the readings: inputs, not in the outcome"),
    ("options", "MissionOptions.of", "", OUTSIDE, "what only the generator and the entry points read"),
    ("options", "MissionOptions.vector_fields", "", OUTSIDE, "what only the generator reads"),
    ("success", "_checked", '_sequence("XXbeliefsXX"', OUTSIDE, ADAPTER_BELIEFS),
    ("success", "_checked", "models = _sequence(", OUTSIDE, BUILT),
    ("success", "_checked", "starts = _ints(", OUTSIDE, BUILT),
    ("success", "_checked", "subenv = _ints(", OUTSIDE, BUILT),
    ("success", "_checked", "local = _ints(", OUTSIDE, BUILT),
    ("success", "_checked", "0 <= w < len(models)", OUTSIDE, BUILT),
    ("success", "_sequence", "", OUTSIDE, f"{BUILT}, and the beliefs, whose form the adapter checks first"),
    ("success", "_ints", "", OUTSIDE, BUILT),
    ("success", "_beliefs", "type(b) is np.ndarray", OUTSIDE, FAST_BELIEFS),
    ("success", "_beliefs", "for b, n in zip(", OUTSIDE, FAST_BELIEFS),
    ("success", "_beliefs", "np.add.reduceat", OUTSIDE, FAST_BELIEFS),
    ("success", "_beliefs", "if flat.min()", OUTSIDE, FAST_BELIEFS),
    ("success", "_beliefs", "for i, (belief, n) in enumerate(zip(", EQUIVALENT,
     "strict=False on lists of one length: subenv was checked to hold one entry per belief"),
    ("layout", "Layout.true_states", "", OUTSIDE, RANDOM),
    ("layout", "_frozen", "", OUTSIDE, FLAGS),
    ("qnet", "Adam.__init__", "", OUTSIDE, "training (Adam)"),
    ("qnet", "Adam.steps", "", OUTSIDE, "training (Adam)"),
    ("qnet", "QNetwork.init", "", OUTSIDE, "the initialiser of a network to train"),
    ("qnet", "QNetwork.load", "", OUTSIDE, "the .npz file format"),
    ("qnet", "QNetwork.from_bytes", "", OUTSIDE, "the .npz file format"),
    ("qnet", "_read_only", "", OUTSIDE, FLAGS),
    ("pomdp", "_check_names", "", OUTSIDE, BUILT),
    ("pomdp", "_check_gamma", "", OUTSIDE, BUILT),
    ("pomdp", "_frozen_copy", "", OUTSIDE, FLAGS),
    ("baselines", "", "", OUTSIDE, FLAGS),
    ("policies", "QPolicy", "@dataclass", OUTSIDE, FLAGS),
    ("policies", "QPolicy.act", "check_int(", OUTSIDE, BUILT),
    ("policies", "QPolicy.act", "q.shape", OUTSIDE, "a check of values a decision rule never produces"),
    ("policies", "decide", "action", OUTSIDE, "a check of values a decision rule never produces"),
    ("policies", "as_decision_rule", "", OUTSIDE, "QPolicy has checked pse_rooms before"),
    ("policies", "assign_team", "", OUTSIDE, "the team, which the adapter builds for the case's Δ_S"),
    ("distribution", "agent_counts", "r / eta", EQUIVALENT,
     "r / η stored into an int64 array is r // η (r, η ≥ 1)"),
    ("distribution", "distribution_matrix", "(i + eta) % eta", EQUIVALENT, "(i + η) mod η = (i − η) mod η"),
    ("distribution", "check_distribution_matrix", '"XXiufXX"', EQUIVALENT,
     "a dtype's kind is one letter, never X: the test is the same"),
    ("qnet", "<module>", "Layers = ", OUTSIDE, BY_SHAPE["annotation"][1]),
    ("qnet", "QNetwork.__init__", "self._single", EQUIVALENT,
     "the fast path of forward: both paths compute the same"),
    ("qnet", "QNetwork.forward", "single = ", EQUIVALENT,
     "the fast path of forward: both paths compute the same"),
    ("qnet", "QNetwork.layers", "", OUTSIDE, FLAGS),
    ("qnet", "QNetwork.layer_sizes", "", OUTSIDE, FLAGS),
    ("qnet", "QNetwork.n_outputs", "", OUTSIDE, FLAGS),
    ("qnet", "QNetwork", "__call__", OUTSIDE, "the adapter calls forward"),
    ("qnet", "QNetwork._bind", "self._views", OUTSIDE, FLAGS),
    ("qnet", "_check_layers", "isinstance(", OUTSIDE, "the adapter checks the layers' JSON form first"),
    ("qnet", "_check_layers", "rule = f", EQUIVALENT, WRAPPED[1]),
    ("layout", "Layout", "@dataclass", OUTSIDE, FLAGS),
    ("layout", "Layout.sizes", "property", OUTSIDE, f"{FLAGS} (only the batched twin reads sizes)"),
    ("layout", "Layout.check_sizes", "@staticmethod", EQUIVALENT,
     "called on the class, a plain function alike"),
    ("layout", "Layout.check_sizes", 'check_int("XXn_agentsXX"', OUTSIDE,
     "the adapter shapes its tables by n_agents first"),
    ("layout", "Layout.of", 'check_int("XXpse_roomsXX"', OUTSIDE,
     "MissionOptions has checked pse_rooms before"),
    ("records", "StepRecord", "@dataclass", OUTSIDE, FLAGS),
    ("records", "MissionRecord", "@dataclass", OUTSIDE, FLAGS),
    ("records", "StepRecord", "received:", OUTSIDE, BY_SHAPE["default"][1]),
    ("records", "MissionRecord.to_dict", "", OUTSIDE,
     "the record's options and readings: inputs, not in the outcome"),
    ("records", "MissionRecord.observation_table", "", OUTSIDE, FLAGS),
    ("records", "MissionRecord.received_table", "", OUTSIDE, FLAGS),
    ("success", "<module>", "FLOAT64", EQUIVALENT,
     "the fast path of the check skipped: the slow one checks the same"),
    ("success", "<module>", "CLEAR_FACTOR", OUTSIDE, "what only the generator reads (claim_is_clear)"),
    ("success", "_ratio", "second == 0.0 else", EQUIVALENT, RATIO),
    ("success", "claim", '"XXunanimousXX")', EQUIVALENT,
     "by-script's 'unanimous' names claim's fall-through branch: no test reads it, any name reaches it"),
    ("firesearch_values", "<module>", "VIDEO, THERMAL", OUTSIDE,
     "observation codes used only to sample and by to_pomdp"),
    ("firesearch_values", "<module>", "OBSERVATIONS =", OUTSIDE, "observation names, used only by to_pomdp"),
    ("firesearch_values", "<module>", "END_OBSERVATION", EQUIVALENT,
     "the `unknown` likelihood after end scaled (normalised)"),
    ("firesearch_values", "<module>", "GAMMA", OUTSIDE, "training (γ)"),
    ("firesearch_reward", "RewardOf1.room_ranks", "break", EQUIVALENT,
     "break → continue once every room is ranked"),
    ("firesearch_reward", "RewardOf1._ratio", "second == 0.0 else", EQUIVALENT, RATIO),
    ("firesearch_reward", "RewardOf1.reward", "depth", EQUIVALENT, "a longer padding of the rank table"),
    ("firesearch", "FireSearch", "@dataclass", OUTSIDE, FLAGS),
    ("firesearch", "FireSearch.readings", "", OUTSIDE, FLAGS),
    ("firesearch", "FireSearch.__post_init__", '"XXn_roomsXX", check_int', EQUIVALENT,
     "the conversion to int of a value that already is one"),
    ("firesearch", "", "._index(", EQUIVALENT, "the wording of the allowed range in the message"),
    ("pomdp", "<module>", "PROBABILITY_ATOL", OUTSIDE, "refimpl's own tolerance for sums (A-024)"),
    ("pomdp", "_check_stochastic", "PROBABILITY_ATOL", OUTSIDE, "refimpl's own tolerance for sums (A-024)"),
    ("pomdp", "_check_stochastic", "row = ", EQUIVALENT, "the wording of the row in the message"),
    ("pomdp", "POMDP", "@dataclass", OUTSIDE, FLAGS),
    ("pomdp", "POMDP.__post_init__", "", OUTSIDE, BUILT),
    ("pomdp", "belief_update", "likelihood / peak", EQUIVALENT,
     "the likelihood scaled by a positive factor (normalised)"),
)  # fmt: skip


def mutants(text: str) -> list[tuple[int, list[str], list[str]]]:
    """(line of the change in the committed source, removed lines, added lines) of each mutant shown."""
    found = []
    for part in text.split("\n--- ")[1:]:
        lines = part.splitlines()
        hunk = next((k for k, line in enumerate(lines) if line.startswith("@@")), None)
        if hunk is None:
            continue
        number = int(re.search(r"@@ -(\d+)", lines[hunk]).group(1))  # type: ignore[union-attr]
        first, minus, plus = 0, [], []
        for body in lines[hunk + 1 :]:
            if body.startswith("-"):
                minus.append(body[1:])
                first = first or number
                number += 1
            elif body.startswith("+"):
                plus.append(body[1:])
                first = first or number
            else:
                number += 1
        found.append((first, minus, plus))
    return found


_ANNOTATED = re.compile(r"^(\s*[\w.]+\s*:\s*)([^=]+?)(\s*=.*)$")


def shape(minus: list[str], plus: list[str]) -> str:
    """What kind of change a one-line mutant is: message, annotation, default or logic."""
    if len(minus) != 1 or len(plus) != 1:
        return "logic"
    old, new = minus[0], plus[0]
    if "Literal[" in old or "TypeVar(" in old:
        return "annotation"
    strip = [(_ANNOTATED.sub(r"\1\3", line)) for line in (old, new)]
    if strip[0] == strip[1]:
        return "annotation"
    if old.lstrip().startswith("def ") or re.match(r"^\s*\w+: [^=]+= [^=]+,\s*$", old):
        return "default"
    wrapped = re.search(r'f?"XX([^"]*)XX"', new)
    if wrapped is None or re.search(r'(==|!=|\bin\b)\s*\(?\s*f?"XX', new):
        return "logic"  # no wrapped string, or a compared value
    if " " not in wrapped.group(1):
        return "logic"  # a name: an argument's, a key, a reading's value
    return "message" if re.search(r"fail\(|Error\(|^\s*f?\"", old) else "logic"


def functions(source: str) -> list[tuple[int, int, str]]:
    """(first line, last line, qualified name) of every function and class of ``source``."""
    spans: list[tuple[int, int, str]] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                start = min([d.lineno for d in child.decorator_list] + [child.lineno])
                spans.append((start, child.end_lineno or start, prefix + child.name))
                visit(child, prefix + child.name + ".")

    visit(ast.parse(source), "")
    return spans


def enclosing(spans: list[tuple[int, int, str]], line: int) -> str:
    names = [name for first, last, name in spans if first <= line <= last]
    return names[-1] if names else "<module>"


def sort_module(text: str, source: str, stem: str) -> dict[str, list[tuple[str, int, str, str, str]]]:
    """The survivors of one module's results, by class: (function, line, reason, old, new)."""
    spans = functions(source)
    sorted_: dict[str, list[tuple[str, int, str, str, str]]] = defaultdict(list)
    for line, minus, plus in mutants(text):
        kind, where = shape(minus, plus), enclosing(spans, line)
        old = minus[0].strip() if minus else ""
        change = f"{old} => {plus[0].strip() if plus else ''}"
        rule = next(
            ((c, why) for m, f, frag, c, why in RULES if m == stem and f in ("", where) and frag in change),
            None,
        )
        verdict = WRAPPED if kind == "message" else rule or BY_SHAPE.get(kind) or (NOT_KILLED, "unexplained")
        new = plus[0].strip() if plus else "(removed)"
        sorted_[verdict[0]].append((where, line, verdict[1], old, new))
    return sorted_


def report(results: Path) -> str:
    """The table and the survivors' reasons, as Markdown."""
    table = [
        "| module | mutants | killed | equivalent | outside the vectors | not killed | score |",
        "|---|---|---|---|---|---|---|",
    ]
    notes = []
    for path in sorted(results.glob("*.txt")):
        text = path.read_text(encoding="utf-8")
        head = text.splitlines()[0]
        module = head.split(":")[0]
        counts = {word: int(n) for n, word in re.findall(r"(\d+) (mutants|killed|suspicious)", head)}
        sorted_ = sort_module(text, (ROOT / module).read_text(encoding="utf-8"), Path(module).stem)
        killed = counts["killed"] + counts["suspicious"]
        equivalent, outside, left = (len(sorted_[c]) for c in (EQUIVALENT, OUTSIDE, NOT_KILLED))
        base = counts["mutants"] - equivalent - outside
        score = f"{100 * killed / base:.1f} %" if base else "—"
        table.append(
            f"| `{module}` | {counts['mutants']} | {killed} | {equivalent} | {outside} | {left} | {score} |"
        )
        parts = []
        for verdict in (EQUIVALENT, OUTSIDE):
            by_reason: dict[str, set[str]] = defaultdict(set)
            count: dict[str, int] = defaultdict(int)
            for where, _, why, _, _ in sorted_[verdict]:
                by_reason[why].add(where)
                count[why] += 1
            for why, wheres in by_reason.items():
                parts.append(f"{verdict} {count[why]}: {why} ({', '.join(f'`{w}`' for w in sorted(wheres))})")
        for where, line, why, old, new in sorted_[NOT_KILLED]:
            parts.append(f"**not killed**: `{where}` (line {line}) `{old}` → `{new}` ({why})")
        if parts:
            notes.append(f"- `{module}`: " + "; ".join(parts) + ".")
    return "\n".join([*table, "", *notes])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=ROOT / "mutation" / "results")
    print(report(parser.parse_args().results))


if __name__ == "__main__":
    main()
