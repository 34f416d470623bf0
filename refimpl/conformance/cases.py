"""The cases of every vector file: inputs written here, expected outcomes computed by refimpl.

A case is declared with :class:`Cases` as valid, acceptable (with the alternatives the paper allows) or
invalid (with the error it must raise). Declaring runs :class:`refimpl.conformance.adapter.ReferenceAdapter`
on the inputs and records the outcome, checking that a declared error is raised as declared (type,
argument, message) and that nothing else raises, so the vectors cannot drift from the reference.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

from .._validation import fail
from ..firesearch import FireSearch
from ..mission import run_mission
from .adapter import MISSION_CONFIG, ReferenceAdapter, mission_outcome, network_from_json, team_member
from .harness import names_argument

__all__ = ["FILES", "FLAGS", "Cases", "Function", "Raises", "VectorFile"]

FLAGS: dict[str, tuple[str, tuple[str, ...]]] = {
    "rooms-as-states": ("dim(S) counts rooms: the PSE has 10 rooms and 11 actions", ("A-013",)),
    "r-equals-eta": (
        "r = eta is accepted though §III-B asks r > eta; rejecting it also conforms",
        ("A-004",),
    ),
    "round-robin": ("0-based agent i goes to sub-environment i mod eta", ("A-010",)),
    "ended-rows": ("rows of D may be all zero (ended agents); ending again changes nothing", ("A-011",)),
    "eq12-equation": ("eq. (12) as printed: complete once some N_w < l", ("A-005",)),
    "eq12-example": ("eq. (12) as its worked example: complete once l agents of one w ended", ("A-005",)),
    "eq12-half": ("eq. (12) as the companion code: complete once some N_w < N_w(0) / 2", ("A-005",)),
    "eq12-below-l": ("a sub-environment starting below l completes at once under 'equation'", ("A-006",)),
    "end-first": ("action 0 is end, 1 + k scouts room k, so ASRP's truncation keeps end", ("A-007",)),
    "padded-input": (
        "a smaller sub-environment's input is padded to the PSE; home keeps slot Δ_S",
        ("A-008",),
    ),
    "argmax-lowest": (
        "argmax ties go to the lowest index; other tied indices also conform",
        ("A-009", "A-041"),
    ),
    "e-equals-delta-a": ("ASRP accepts e = Δ_A (the plain argmax); rejecting it also conforms", ("A-012",)),
    "pomdp-layout": ("T[a][s][s'] = P(s' | s, a) and O[a][s'][o] = P(o | s', a)", ("A-020", "A-021")),
    "zero-evidence": ("an observation of probability 0 is rejected, not renormalised", ("A-023",)),
    "eq3-own-term": ("eq. (3) with the own term b_i(k); neighbour weights sum to <= 1", ("A-025", "A-026")),
    "consensus-stop": (
        "stop after the first step changing no component by more than tol",
        ("A-027", "A-028"),
    ),
    "nb-rule": ("the novelty-biased rule of the companion code of [1]", ("A-029",)),
    "fire-model": (
        "drift, initial belief, sensor and end observation of the case study",
        ("A-030", "A-031", "A-032", "A-033", "A-046"),
    ),
    "reward-of-1": (
        "the reward of [1]: ranks, cases, own-room penalty, tour term",
        ("A-034", "A-035", "A-036", "A-038", "A-039", "A-040"),
    ),
    "confidence-threshold": ("0.667 * K is the float64 product 2.0010000000000003", ("A-037",)),
    "mlp": ("ReLU hidden layers, linear output, x W + b with W of shape (n_in, n_out)", ("A-050", "A-056")),
    "mission-loop": ("the mission loop of refimpl.mission", ("A-060", "A-061", "A-062", "A-064", "A-103")),
    "consensus-nb": ("missions agree by the NB rule after each step", ("A-029", "A-063")),
    "consensus-average": ("missions agree by average consensus after each step", ("A-025", "A-027", "A-063")),
    "consensus-none": ("missions run without consensus", ("A-063",)),
}


def _escape(text: str) -> str:
    """A regex matching ``text`` literally that escapes only what every common dialect treats as special."""
    return re.sub(r"([\\.^$*+?{}\[\]|()])", r"\\\1", text)


@dataclass(frozen=True)
class Raises:
    """An expected error: its type, the argument its message names, a fragment of refimpl's message."""

    type: type[Exception]
    argument: str
    fragment: str

    def to_json(self) -> dict[str, str]:
        return {"type": self.type.__name__, "argument": self.argument, "match": _escape(self.fragment)}


@dataclass(frozen=True)
class Function:
    """A function the vectors call: its place in the paper, its arguments and what it returns."""

    equation: str
    arguments: dict[str, str]
    returns: str


@dataclass(frozen=True)
class VectorFile:
    """One vector file: its name, title, conventions, functions and the builder of its cases."""

    name: str
    title: str
    notes: tuple[str, ...]
    functions: dict[str, Function]
    cases: Callable[[], list[dict[str, Any]]]


_REFERENCE = ReferenceAdapter()


class Cases:
    """The cases of one function, in declaration order (``built``); keyword arguments are the inputs."""

    def __init__(self, function: str) -> None:
        self.function = function
        self.built: list[dict[str, Any]] = []

    def valid(self, slug: str, comment: str, *, flags: Sequence[str] = (), **inputs: Any) -> None:
        self._add(slug, comment, flags, inputs, None, ())

    def acceptable(
        self,
        slug: str,
        comment: str,
        alternatives: Sequence[Any],
        *,
        flags: Sequence[str] = (),
        **inputs: Any,
    ) -> None:
        """A case whose alternatives (outputs or :class:`Raises`) conform as well as refimpl's outcome."""
        self._add(slug, comment, flags, inputs, None, alternatives)

    def invalid(
        self, slug: str, comment: str, raises: Raises, *, flags: Sequence[str] = (), **inputs: Any
    ) -> None:
        self._add(slug, comment, flags, inputs, raises, ())

    def _add(
        self,
        slug: str,
        comment: str,
        flags: Sequence[str],
        inputs: dict[str, Any],
        raises: Raises | None,
        alternatives: Sequence[Any],
    ) -> None:
        case_id = f"{self.function}/{slug}"
        for flag in flags:
            if flag not in FLAGS:
                fail("flags", flag, f"of case {case_id} is not defined in FLAGS")
        verdict = "acceptable" if alternatives else "invalid" if raises else "valid"
        case: dict[str, Any]
        case = {"id": case_id, "function": self.function, "comment": comment, "flags": list(flags)}
        case |= {"verdict": verdict, "inputs": inputs} | _reference_outcome(
            case_id, self.function, inputs, raises
        )
        if alternatives:
            case["alternatives"] = [
                {"error": item.to_json()} if isinstance(item, Raises) else {"output": item}
                for item in alternatives
            ]
        self.built.append(case)


def _reference_outcome(
    case_id: str, function: str, inputs: dict[str, Any], raises: Raises | None
) -> dict[str, Any]:
    """Run refimpl on the inputs; a declared error must be raised exactly as declared."""
    try:
        output = getattr(_REFERENCE, function)(**copy.deepcopy(inputs))
    except (ValueError, TypeError) as exc:
        message = str(exc)
        if raises is None or not isinstance(exc, raises.type) or raises.fragment not in message:
            raise RuntimeError(f"case {case_id}: refimpl raised {type(exc).__name__}: {message}") from exc
        if not names_argument(message, raises.argument):
            raise RuntimeError(f"case {case_id}: {message!r} does not name {raises.argument!r}") from exc
        return {"error": raises.to_json()}
    if raises is not None:
        raise RuntimeError(f"case {case_id}: refimpl returned {output!r}, the case declares {raises}")
    return {"output": output}


def _network(seed: int, sizes: Sequence[int]) -> list[dict[str, Any]]:
    """A small network with weights and biases k/8 (dyadic, so its products and sums are exact)."""
    rng = np.random.default_rng(seed)
    layers = []
    for n_in, n_out in pairwise(sizes):
        W = rng.integers(-8, 9, size=(n_in, n_out)) / 8
        b = rng.integers(-4, 5, size=n_out) / 8
        layers.append({"W": W.tolist(), "b": b.tolist()})
    return layers


def _initial(n_rooms: int) -> list[float]:
    return FireSearch(n_rooms).initial_belief().tolist()


# --- §III-A -------------------------------------------------------------------------------------------


def _subenvironment_cases() -> list[dict[str, Any]]:
    eta, part, asrp = Cases("num_subenvironments"), Cases("partition_states"), Cases("asrp_action")
    rooms = ["rooms-as-states"]
    eta.valid("25-rooms", "25L of §IV: ceil(25 / 10) = 3", dim_s_env=25, delta_s=10, flags=rooms)
    eta.valid("18-rooms", "18L of §IV: 10 + 8 rooms", dim_s_env=18, delta_s=10, flags=rooms)
    eta.valid("20-rooms", "20L of §IV: an exact fit, 10 + 10", dim_s_env=20, delta_s=10, flags=rooms)
    eta.valid("pse-itself", "the PSE is one sub-environment", dim_s_env=10, delta_s=10)
    eta.valid("smaller-than-pse", "no larger than the PSE: eta = 1", dim_s_env=7, delta_s=10)
    eta.valid("unit-blocks", "Δ_S = 1: one state each", dim_s_env=5, delta_s=1)
    eta.invalid(
        "delta-zero", "Δ_S >= 1", Raises(ValueError, "delta_s", "must be >= 1"), dim_s_env=10, delta_s=0
    )
    eta.invalid(
        "dim-zero",
        "dim(S_env) >= 1",
        Raises(ValueError, "dim_s_env", "must be >= 1"),
        dim_s_env=0,
        delta_s=10,
    )
    not_int = "must be an integer"
    eta.invalid(
        "float-dim",
        "a dimension is an integer",
        Raises(TypeError, "dim_s_env", not_int),
        dim_s_env=2.5,
        delta_s=1,
    )
    eta.invalid(
        "bool-delta",
        "a boolean is no integer",
        Raises(TypeError, "delta_s", not_int),
        dim_s_env=10,
        delta_s=True,
    )

    part.valid(
        "25-rooms",
        "rooms 0-9, 10-19 and 20-24: the last block is smaller",
        dim_s_env=25,
        delta_s=10,
        flags=rooms,
    )
    part.valid("18-rooms", "rooms 0-9 and 10-17", dim_s_env=18, delta_s=10, flags=rooms)
    part.valid("smaller-than-pse", "one block of all 7 states", dim_s_env=7, delta_s=10)
    part.invalid(
        "delta-zero", "Δ_S >= 1", Raises(ValueError, "delta_s", "must be >= 1"), dim_s_env=4, delta_s=0
    )

    asrp.valid(
        "first-e-outputs-only",
        "q[3] = 0.9 is the largest value but output 3 is not among the first e = 3: ASRP returns 1",
        q=[0.1, 0.3, 0.2, 0.9, 0.4],
        e=3,
    )
    asrp.valid(
        "end-is-kept",
        "action 0 is end and survives the truncation to e = 2",
        q=[0.8, 0.5, 0.2, 0.9],
        e=2,
        flags=["end-first"],
    )
    asrp.valid("single-action", "e = 1 leaves only end", q=[-3.5, 2.0], e=1, flags=["end-first"])
    asrp.valid("negative-values", "the argmax of negative values", q=[-1.5, -0.25, -4.0, 0.0], e=3)
    asrp.acceptable(
        "tie",
        "outputs 1 and 2 tie: refimpl returns the lowest index",
        [2],
        q=[0.2, 0.7, 0.7, 0.1, 0.9],
        e=4,
        flags=["argmax-lowest"],
    )
    asrp.acceptable(
        "e-equals-delta-a",
        "e = len(q) = Δ_A: the unrestricted argmax; eq. (6) asks e < Δ_A",
        [Raises(ValueError, "e", "")],
        q=[0.1, 0.2, 0.6, 0.3],
        e=4,
        flags=["e-equals-delta-a"],
    )
    asrp.invalid("e-zero", "e >= 1", Raises(ValueError, "e", "must be >= 1"), q=[0.1, 0.2], e=0)
    asrp.invalid(
        "e-beyond-q", "e <= len(q)", Raises(ValueError, "e", "must be <= len(q) = 3"), q=[0.1, 0.2, 0.3], e=4
    )
    asrp.invalid(
        "empty-q",
        "q holds a value",
        Raises(ValueError, "q", "must hold at least one action value"),
        q=[],
        e=1,
    )
    asrp.invalid(
        "q-two-dimensional",
        "q is one vector",
        Raises(ValueError, "q", "must be 1-dimensional"),
        q=[[0.1, 0.2]],
        e=1,
    )
    asrp.invalid(
        "q-text",
        "q holds numbers",
        Raises(TypeError, "q", "must be an array of real numbers"),
        q="0.1, 0.2",
        e=1,
    )
    asrp.invalid("float-e", "e is an integer", Raises(TypeError, "e", not_int), q=[0.1, 0.2], e=1.5)
    return eta.built + part.built + asrp.built


_SIZES = {"dim_s_env": "dim(S_env), an integer >= 1", "delta_s": "Δ_S, an integer >= 1"}
SUBENVIRONMENTS = VectorFile(
    name="subenvironments",
    title="§III-A: sub-environments and the Action-Space Reduced Policy",
    notes=("States, sub-environments and actions are 0-based: paper index = index + 1 (A-010).",),
    functions={
        "num_subenvironments": Function(
            "Eq. (5), §III-A", _SIZES, "eta = ceil(dim_s_env / delta_s), an integer"
        ),
        "partition_states": Function(
            "§III-A 1) with Eq. (5)",
            _SIZES,
            "eta lists of consecutive state indices 0 … dim_s_env - 1, delta_s each; the last may be shorter",
        ),
        "asrp_action": Function(
            "Eqs. (6)–(7), §III-A",
            {
                "q": "the policy's action values, a non-empty list of finite reals",
                "e": "an integer, 1 <= e <= len(q)",
            },
            "the index (0-based) of the largest of q[0 … e - 1]",
        ),
    },
    cases=_subenvironment_cases,
)


# --- §III-B -------------------------------------------------------------------------------------------


def _distribution_cases() -> list[dict[str, Any]]:
    counts, matrix, column = Cases("agent_counts"), Cases("distribution_matrix"), Cases("counts_from_matrix")
    too_few = Raises(ValueError, "r", "must be >= eta")
    robin, equal = ["round-robin"], ["r-equals-eta"]
    counts.valid("6-agents-2-subenvironments", "the worked example of §III-C: 3 + 3", r=6, eta=2)
    counts.valid("18x5", "18L x 5A: 3 + 2", r=5, eta=2)
    counts.valid("25x8", "25L x 8A: 3 + 3 + 2", r=8, eta=3)
    counts.valid("10x3", "the PSE: one sub-environment with 3 agents", r=3, eta=1)
    counts.acceptable(
        "r-equals-eta",
        "one agent each; §III-B asks r > eta",
        [Raises(ValueError, "r", "")],
        r=3,
        eta=3,
        flags=equal,
    )
    counts.invalid("fewer-agents", "a sub-environment would stay empty", too_few, r=2, eta=3)
    counts.invalid("no-agents", "r >= 1", Raises(ValueError, "r", "must be >= 1"), r=0, eta=1)
    counts.invalid("eta-zero", "eta >= 1", Raises(ValueError, "eta", "must be >= 1"), r=3, eta=0)
    counts.invalid("float-r", "r is an integer", Raises(TypeError, "r", "must be an integer"), r=2.5, eta=1)

    matrix.valid(
        "round-robin-7-over-3",
        "agents 0-2 by the initial allocation, then agents 3-6 round-robin to sub-environments 0, 1, 2, 0",
        r=7,
        eta=3,
        flags=robin,
    )
    matrix.valid("25x8", "8 agents over 3 sub-environments", r=8, eta=3, flags=robin)
    matrix.valid("18x5", "5 agents over 2 sub-environments", r=5, eta=2, flags=robin)
    matrix.acceptable(
        "r-equals-eta", "the initial allocation alone", [Raises(ValueError, "r", "")], r=2, eta=2, flags=equal
    )
    matrix.invalid("fewer-agents", "a sub-environment would stay empty", too_few, r=1, eta=2)

    column.valid(
        "25x8", "the column sums of D(8, 3)", D=[[1, 0, 0], [0, 1, 0], [0, 0, 1]] * 2 + [[1, 0, 0], [0, 1, 0]]
    )
    column.valid(
        "ended-rows",
        "all-zero rows are agents that ended",
        D=[[1, 0], [0, 0], [1, 0], [0, 1], [0, 0]],
        flags=["ended-rows"],
    )
    column.invalid(
        "two-ones-in-a-row",
        "an agent sits in one sub-environment",
        Raises(ValueError, "D", "has more than one 1"),
        D=[[1, 1], [0, 1]],
    )
    column.invalid(
        "entry-two", "entries are 0 or 1", Raises(ValueError, "D", "entries must be 0 or 1"), D=[[2, 0]]
    )
    column.invalid(
        "one-dimensional",
        "D is a matrix",
        Raises(ValueError, "D", "must be 2-D with at least one column"),
        D=[1, 0, 1],
    )
    column.invalid("text", "D holds numbers", Raises(TypeError, "D", "must be a 2-D array of 0/1"), D="1 0")
    return counts.built + matrix.built + column.built


_TEAM = {
    "r": "number of agents, an integer >= eta (A-004)",
    "eta": "number of sub-environments, an integer >= 1",
}
DISTRIBUTION = VectorFile(
    name="distribution",
    title="§III-B: distributing agents over sub-environments",
    notes=(
        "Agents and sub-environments are 0-based; agent i sits in sub-environment i mod eta (A-010).",
        "D has one row per agent and one column per sub-environment (A-002).",
    ),
    functions={
        "agent_counts": Function("Eq. (8), §III-B", _TEAM, "N_w for w = 0 … eta - 1, integers"),
        "distribution_matrix": Function(
            "Eq. (9), §III-B", _TEAM, "D: r rows of eta integers 0/1, exactly one 1 per row (A-002)"
        ),
        "counts_from_matrix": Function(
            "Eq. (10), §III-B",
            {"D": "a matrix of 0/1 integers with at most one 1 per row (A-011)"},
            "N_w = the column sums of D, integers (A-003)",
        ),
    },
    cases=_distribution_cases,
)


# --- §III-C -------------------------------------------------------------------------------------------

_READINGS = ("equation", "example", "half")
# (slug, situation, N_w now, N_w(0), l, the answer under each reading)
_SCENARIOS = (
    (
        "6x2-start",
        "the worked example (2 x 3 agents, l = 2) at the start",
        [3, 3],
        [3, 3],
        2,
        (False, False, False),
    ),
    ("6x2-one-end", "one agent of w = 0 has ended", [2, 3], [3, 3], 2, (False, False, False)),
    (
        "6x2-two-ends",
        "two agents of w = 0 have ended: the example's completion",
        [1, 3],
        [3, 3],
        2,
        (True, True, True),
    ),
    (
        "18x5-one-end-in-w1",
        "18L x 5A, l = 2: one of the 2 agents of w = 1 ended",
        [3, 1],
        [3, 2],
        2,
        (True, False, False),
    ),
    ("18x5-two-ends-in-w0", "two of the 3 agents of w = 0 ended", [1, 2], [3, 2], 2, (True, True, True)),
    ("7x2-l3-one-end", "N(0) = (4, 3), l = 3: one end in w = 1", [4, 2], [4, 3], 3, (True, False, False)),
    ("7x2-l3-two-ends-in-w1", "two ends in w = 1: below half there", [4, 1], [4, 3], 3, (True, False, True)),
    (
        "starts-below-l",
        "25L x 4A, l = 2: N(0) = (2, 1, 1) at the first step",
        [2, 1, 1],
        [2, 1, 1],
        2,
        (True, False, False),
    ),
)


def _completion_cases() -> list[dict[str, Any]]:
    end, done = Cases("record_end"), Cases("mission_complete")
    d = [[1, 0], [0, 1], [1, 0], [0, 1], [1, 0]]
    end.valid("by-index", "agent 3 ends: its row becomes 0", D=d, ended=3)
    end.valid("by-mask", "agents 0 and 3 end together", D=d, ended=[True, False, False, True, False])
    end.valid(
        "already-ended",
        "ending an ended agent changes nothing",
        D=[[0, 0], [0, 1], [1, 0]],
        ended=0,
        flags=["ended-rows"],
    )
    end.invalid(
        "index-beyond-r",
        "agents are 0 … r - 1",
        Raises(ValueError, "ended", "must be an agent index < r = 5"),
        D=d,
        ended=5,
    )
    end.invalid(
        "bool",
        "a bare boolean is neither index nor mask",
        Raises(TypeError, "ended", "not a bool"),
        D=d,
        ended=True,
    )
    end.invalid(
        "short-mask",
        "one entry per agent",
        Raises(ValueError, "ended", "mask must have shape (5,)"),
        D=d,
        ended=[True, False],
    )
    end.invalid(
        "integer-mask",
        "a mask holds booleans",
        Raises(TypeError, "ended", "must be a boolean mask or an int"),
        D=d,
        ended=[1, 0, 0, 0, 0],
    )

    for slug, situation, now, start, l, answers in _SCENARIOS:
        for reading, answer in zip(_READINGS, answers, strict=True):
            flags = [f"eq12-{reading}"] + (["eq12-below-l"] if min(start) < l else [])
            comment = f"{situation}: {'complete' if answer else 'not complete'} under '{reading}'"
            done.valid(
                f"{slug}-{reading}",
                comment,
                counts=now,
                l=l,
                reading=reading,
                initial_counts=start,
                flags=flags,
            )
    done.valid(
        "equation-without-initial",
        "'equation' needs no N(0)",
        counts=[3, 1],
        l=2,
        reading="equation",
        initial_counts=None,
        flags=["eq12-equation"],
    )
    done.invalid(
        "example-without-initial",
        "'example' counts ended agents, so it needs N(0)",
        Raises(ValueError, "initial_counts", "is required by reading 'example'"),
        counts=[3, 1],
        l=2,
        reading="example",
        initial_counts=None,
    )
    done.invalid(
        "counts-above-initial",
        "agents only ever end",
        Raises(ValueError, "counts", "must be <= initial_counts elementwise"),
        counts=[3, 3],
        l=2,
        reading="half",
        initial_counts=[3, 2],
    )
    done.invalid(
        "unknown-reading",
        "the readings are equation, example, half",
        Raises(ValueError, "reading", "must be one of"),
        counts=[3, 3],
        l=2,
        reading="majority",
        initial_counts=[3, 3],
    )
    done.invalid(
        "l-zero",
        "l >= 1",
        Raises(ValueError, "l", "must be >= 1"),
        counts=[3, 3],
        l=0,
        reading="equation",
        initial_counts=None,
    )
    done.invalid(
        "negative-count",
        "counts are >= 0",
        Raises(ValueError, "counts", "entries must be >= 0"),
        counts=[3, -1],
        l=2,
        reading="equation",
        initial_counts=None,
    )
    done.invalid(
        "float-counts",
        "counts are integers",
        Raises(TypeError, "counts", "must hold integers"),
        counts=[3.0, 1.0],
        l=2,
        reading="equation",
        initial_counts=None,
    )
    return end.built + done.built


COMPLETION = VectorFile(
    name="completion",
    title="§III-C: completing the active-perception mission",
    notes=("Every mission_complete case names its reading of eq. (12) in 'reading' and as a flag (A-005).",),
    functions={
        "record_end": Function(
            "Eq. (11), §III-C",
            {
                "D": "a distribution matrix (rows of 0/1, at most one 1 each)",
                "ended": "an agent index or a boolean mask",
            },
            "D with the rows of the ended agents set to 0 (A-011)",
        ),
        "mission_complete": Function(
            "Eq. (12), §III-C",
            {
                "counts": "current N_w, integers >= 0",
                "l": "an integer >= 1",
                "reading": "'equation', 'example' or 'half' (A-005)",
                "initial_counts": "N_w(0) of eq. (8), or null; required by 'example' and 'half'",
            },
            "true when the coordinated end fires",
        ),
    },
    cases=_completion_cases,
)


# --- §II-A --------------------------------------------------------------------------------------------


def _pomdp_cases() -> list[dict[str, Any]]:
    update, layout = Cases("belief_update"), ["pomdp-layout"]
    listen: dict[str, Any] = {
        "T": [[[1.0, 0.0], [0.0, 1.0]], [[0.5, 0.5], [0.5, 0.5]]],
        "O": [[[0.85, 0.15], [0.15, 0.85]], [[0.5, 0.5], [0.5, 0.5]]],
    }
    relative = {
        "T": [[[0.8, 0.2, 0.0], [0.0, 0.6, 0.4], [0.1, 0.0, 0.9]]],
        "O": [[[0.7, 0.2, 0.1], [0.1, 0.8, 0.1], [0.2, 0.2, 0.6]]],
    }
    perfect = {"T": [[[1.0, 0.0], [0.0, 1.0]]], "O": [[[1.0, 0.0], [0.0, 1.0]]]}
    update.valid(
        "listen-normalised",
        "listening from (0.5, 0.5) and hearing o = 0: the joint (0.425, 0.075) divided by its sum",
        belief=[0.5, 0.5],
        action=0,
        observation=0,
        **listen,
        flags=layout,
    )
    update.valid(
        "listen-twice",
        "a second o = 0 from (0.85, 0.15)",
        belief=[0.85, 0.15],
        action=0,
        observation=0,
        **listen,
        flags=layout,
    )
    update.valid(
        "absolute-transition",
        "every row of T[1] is the same: the state is reset (§II-A)",
        belief=[0.9, 0.1],
        action=1,
        observation=1,
        **listen,
        flags=layout,
    )
    update.valid(
        "relative-transition",
        "a three-state relative model: prediction, then correction",
        belief=[0.2, 0.5, 0.3],
        action=0,
        observation=1,
        **relative,
        flags=layout,
    )
    update.invalid(
        "zero-evidence",
        "a perfect sensor cannot report state 1 from a belief sure of state 0",
        Raises(ValueError, "observation", "has probability 0"),
        belief=[1.0, 0.0],
        action=0,
        observation=1,
        **perfect,
        flags=["zero-evidence"],
    )
    update.invalid(
        "belief-not-normalised",
        "a belief sums to 1",
        Raises(ValueError, "belief", "must sum to 1"),
        belief=[0.5, 0.6],
        action=0,
        observation=0,
        **listen,
    )
    update.invalid(
        "belief-wrong-length",
        "one entry per state",
        Raises(ValueError, "belief", "must have length n_states=2"),
        belief=[0.5, 0.25, 0.25],
        action=0,
        observation=0,
        **listen,
    )
    update.invalid(
        "action-out-of-range",
        "actions are 0 … |A| - 1",
        Raises(ValueError, "action", "must be < n_actions=2"),
        belief=[0.5, 0.5],
        action=2,
        observation=0,
        **listen,
    )
    update.invalid(
        "transition-row-not-normalised",
        "rows of T sum to 1",
        Raises(ValueError, "T", "every row along the last axis must sum to 1"),
        belief=[0.5, 0.5],
        action=0,
        observation=0,
        T=[[[1.0, 0.0], [0.2, 0.7]]],
        O=perfect["O"],
    )
    return update.built


POMDP_FILE = VectorFile(
    name="pomdp",
    title="§II-A: the Bayes filter of the tabular POMDP",
    notes=("States, actions and observations are 0-based indices into T and O (A-020).",),
    functions={
        "belief_update": Function(
            "§II-A (Bayes filter)",
            {
                "belief": "b, a probability vector over the states",
                "action": "a, an action index",
                "observation": "o, an observation index",
                "T": "T[a][s][s'] = P(s' | s, a), rows summing to 1",
                "O": "O[a][s'][o] = P(o | s', a), rows summing to 1",
            },
            "b'(s') = O(o | s', a) sum_s T(s' | s, a) b(s), divided by its sum",
        ),
    },
    cases=_pomdp_cases,
)


# --- §II-C --------------------------------------------------------------------------------------------


def _consensus_cases() -> list[dict[str, Any]]:
    step, average, nb = Cases("consensus_step"), Cases("average_consensus"), Cases("novelty_biased_consensus")
    three = [[0.6, 0.3, 0.1], [0.2, 0.5, 0.3], [0.1, 0.1, 0.8]]
    two = [[0.5, 0.5], [0.2, 0.8]]
    path = [[False, True, False], [True, False, True], [False, True, False]]
    complete = [[False, True, True], [True, False, True], [True, True, False]]
    pair, half = [[False, True], [True, False]], [[0.0, 0.5], [0.5, 0.0]]
    own, stop, rule = ["eq3-own-term"], ["eq3-own-term", "consensus-stop"], ["nb-rule"]
    step.valid(
        "path-graph",
        "agents 0 - 1 - 2, weight 0.25 on each edge",
        beliefs=three,
        alpha=[[0.0, 0.25, 0.25]] * 3,
        adjacency=path,
        flags=own,
    )
    step.valid(
        "directed-weights",
        "agent 0 listens to 1 and 2 with different weights, 1 to 0, 2 to nobody",
        beliefs=three,
        alpha=[[0.0, 0.5, 0.125], [0.3, 0.0, 0.0], [0.9, 0.9, 0.0]],
        adjacency=[[False, True, True], [True, False, False], [False, False, False]],
        flags=own,
    )
    step.valid(
        "full-weight",
        "neighbour weights summing to 1 leave no own weight",
        beliefs=two,
        alpha=[[0.0, 1.0], [1.0, 0.0]],
        adjacency=pair,
        flags=own,
    )
    step.invalid(
        "weights-above-one",
        "an agent's neighbour weights sum to <= 1",
        Raises(ValueError, "alpha", "must sum to <= 1"),
        beliefs=three,
        alpha=[[0.0, 0.6, 0.6]] * 3,
        adjacency=complete,
    )
    step.invalid(
        "self-loop",
        "an agent is not its own neighbour",
        Raises(ValueError, "adjacency", "diagonal must be False"),
        beliefs=two,
        alpha=half,
        adjacency=[[True, True], [True, False]],
    )
    step.invalid(
        "integer-adjacency",
        "adjacency holds booleans",
        Raises(TypeError, "adjacency", "must be a bool array"),
        beliefs=two,
        alpha=half,
        adjacency=[[0, 1], [1, 0]],
    )
    step.invalid(
        "belief-not-normalised",
        "every row is a probability vector",
        Raises(ValueError, "beliefs", "must sum to 1"),
        beliefs=[[0.5, 0.5], [0.5, 0.6]],
        alpha=half,
        adjacency=pair,
    )

    average.valid(
        "complete-graph",
        "the note's gain 0.05 and tolerance 3e-5 on three agents",
        beliefs=three,
        adjacency=complete,
        gain=0.05,
        tol=3e-5,
        max_iter=10000,
        flags=stop,
    )
    average.valid(
        "max-iter",
        "three steps do not settle",
        beliefs=three,
        adjacency=complete,
        gain=0.05,
        tol=3e-5,
        max_iter=3,
        flags=stop,
    )
    average.valid(
        "two-components",
        "agents {0, 1} and {2} agree separately",
        beliefs=three,
        adjacency=[[False, True, False], [True, False, False], [False, False, False]],
        gain=0.2,
        tol=1e-6,
        max_iter=1000,
        flags=stop,
    )
    average.invalid(
        "gain-too-large",
        "gain * max_degree < 1",
        Raises(ValueError, "gain", "gain * max_degree must be < 1"),
        beliefs=three,
        adjacency=complete,
        gain=0.5,
        tol=3e-5,
        max_iter=10,
    )
    average.invalid(
        "negative-tol",
        "tol >= 0",
        Raises(ValueError, "tol", "must be >= 0"),
        beliefs=three,
        adjacency=complete,
        gain=0.05,
        tol=-1.0,
        max_iter=10,
    )
    average.invalid(
        "max-iter-zero",
        "max_iter >= 1",
        Raises(ValueError, "max_iter", "must be >= 1"),
        beliefs=three,
        adjacency=complete,
        gain=0.05,
        tol=3e-5,
        max_iter=0,
    )

    nb.valid(
        "different-rooms",
        "agents on components 1 and 2: weight 0.8 on the own value there",
        beliefs=[[0.4, 0.3, 0.2, 0.1], [0.5, 0.1, 0.3, 0.1]],
        components=[1, 2],
        focus_weight=0.8,
        flags=rule,
    )
    nb.valid(
        "shared-room",
        "agents 0 and 1 on component 2, agent 2 on component 3",
        beliefs=[[0.4, 0.2, 0.2, 0.2], [0.3, 0.3, 0.3, 0.1], [0.1, 0.2, 0.3, 0.4]],
        components=[2, 2, 3],
        focus_weight=0.8,
        flags=rule,
    )
    nb.valid(
        "all-on-one",
        "every agent on component 1: the plain mean there too",
        beliefs=[[0.5, 0.5, 0.0], [0.2, 0.4, 0.4]],
        components=[1, 1],
        focus_weight=0.8,
        flags=rule,
    )
    nb.valid(
        "nobody-on-a-component",
        "components -1: the plain mean everywhere",
        beliefs=[[0.5, 0.5, 0.0], [0.2, 0.4, 0.4]],
        components=[-1, -1],
        focus_weight=0.8,
        flags=rule,
    )
    nb.valid(
        "single-agent",
        "one agent keeps its belief",
        beliefs=[[0.25, 0.5, 0.25]],
        components=[1],
        focus_weight=0.8,
        flags=rule,
    )
    nb.invalid(
        "focus-weight-one",
        "0 < focus_weight < 1",
        Raises(ValueError, "focus_weight", "must lie in (0, 1)"),
        beliefs=two,
        components=[0, 1],
        focus_weight=1.0,
    )
    nb.invalid(
        "component-out-of-range",
        "components lie in -1 … S - 1",
        Raises(ValueError, "components", "entries must lie in [-1, S - 1]"),
        beliefs=two,
        components=[0, 2],
        focus_weight=0.8,
    )
    nb.invalid(
        "float-components",
        "components are integers",
        Raises(TypeError, "components", "must be an array of integers"),
        beliefs=two,
        components=[0.0, 1.0],
        focus_weight=0.8,
    )
    return step.built + average.built + nb.built


_BELIEFS = "N rows, each a probability vector"
_ADJACENCY = "N x N booleans with a false diagonal; adjacency[i][j]: j is a neighbour of i"
CONSENSUS = VectorFile(
    name="consensus",
    title="§II-C: belief consensus and the novelty-biased rule",
    notes=("Message drops of average consensus need a random stream, so no vector covers them.",),
    functions={
        "consensus_step": Function(
            "Eq. (3), §II-C",
            {
                "beliefs": _BELIEFS,
                "alpha": "N x N weights >= 0, used on edges only; each row's used weights sum to <= 1",
                "adjacency": _ADJACENCY,
            },
            "b_i + sum_j alpha_ij (b_j - b_i) for every agent, N rows (A-025)",
        ),
        "average_consensus": Function(
            "Eq. (3) iterated, §II-C",
            {
                "beliefs": _BELIEFS,
                "adjacency": _ADJACENCY,
                "gain": "alpha on every edge, > 0, gain * max degree < 1",
                "tol": "stopping tolerance >= 0",
                "max_iter": "an integer >= 1",
            },
            '{"beliefs": N rows, "iterations": steps applied, "converged": rule met} (A-027, A-028)',
        ),
        "novelty_biased_consensus": Function(
            "§II-C, the NB rule of the case study",
            {
                "beliefs": "N rows of the agents that observed, each a probability vector",
                "components": "per agent the belief component it stands on, or -1",
                "focus_weight": "0 < w < 1",
            },
            "the common belief, normalised (A-029)",
        ),
    },
    cases=_consensus_cases,
)


# --- §IV ----------------------------------------------------------------------------------------------


def _firesearch_cases() -> list[dict[str, Any]]:
    update, reward = Cases("firesearch_belief_update"), Cases("firesearch_reward")
    greedy, vector = Cases("firesearch_greedy_action"), Cases("firesearch_input_vector")
    model, rewards = ["fire-model"], ["reward-of-1"]
    search, sure = [0.1, 0.4, 0.3, 0.1, 0.1], [0.05, 0.8, 0.1, 0.05]
    b4 = _initial(4)
    update.valid(
        "scout-sees-video",
        "4 rooms, scout room 1 (action 2), video",
        n_rooms=4,
        belief=b4,
        action=2,
        observation=0,
        flags=model,
    )
    update.valid(
        "scout-sees-none",
        "the same scout seeing nothing",
        n_rooms=4,
        belief=b4,
        action=2,
        observation=2,
        flags=model,
    )
    update.valid(
        "pse-thermal",
        "the PSE (10 rooms), scout room 0, thermal",
        n_rooms=10,
        belief=_initial(10),
        action=1,
        observation=1,
        flags=model,
    )
    update.valid(
        "end-keeps-belief",
        "after end only 'unknown'; the belief stays",
        n_rooms=3,
        belief=[0.1, 0.6, 0.2, 0.1],
        action=0,
        observation=3,
        flags=model,
    )
    update.invalid(
        "end-then-video",
        "nothing is sensed after end",
        Raises(ValueError, "observation", "has probability 0 after action=0"),
        n_rooms=3,
        belief=[0.1, 0.6, 0.2, 0.1],
        action=0,
        observation=0,
        flags=[*model, "zero-evidence"],
    )
    update.invalid(
        "action-beyond-rooms",
        "actions are 0 … Δ",
        Raises(ValueError, "action", "must be <= 4"),
        n_rooms=4,
        belief=b4,
        action=5,
        observation=0,
    )
    update.invalid(
        "belief-wrong-length",
        "a belief has Δ + 1 entries",
        Raises(ValueError, "belief", "must have length n_rooms + 1 = 5"),
        n_rooms=4,
        belief=[0.5, 0.5],
        action=1,
        observation=0,
    )
    update.invalid(
        "observation-beyond-unknown",
        "observations are 0 … 3",
        Raises(ValueError, "observation", "must be <= 3"),
        n_rooms=4,
        belief=b4,
        action=1,
        observation=4,
    )

    reward.valid(
        "u-leads-agent-0",
        "u leads: rank value 20 plus agent 0's tour from home",
        n_rooms=4,
        belief=b4,
        location=4,
        agent=0,
        n_agents=2,
        flags=rewards,
    )
    reward.valid(
        "u-leads-agent-1",
        "agent 1 of 2 starts at room 2 and tours backwards",
        n_rooms=4,
        belief=b4,
        location=4,
        agent=1,
        n_agents=2,
        flags=rewards,
    )
    reward.valid(
        "u-leads-in-a-room",
        "agent 0 in room 1: tour from there, own room penalised",
        n_rooms=4,
        belief=b4,
        location=1,
        agent=0,
        n_agents=2,
        flags=rewards,
    )
    reward.valid(
        "search",
        "c = 0.4 / 0.3 < 0.667 K: ranks 200, 160, 120; the agent stands in room 0",
        n_rooms=4,
        belief=search,
        location=0,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    reward.valid(
        "nearly-sure",
        "c = 0.6 / 0.25 = 2.4: end +100",
        n_rooms=3,
        belief=[0.1, 0.6, 0.25, 0.05],
        location=3,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    reward.valid(
        "sure",
        "c = 8 >= K: end +200, rank 1 and 2 rooms 120 and 100",
        n_rooms=3,
        belief=sure,
        location=1,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    reward.valid(
        "rank-tolerance",
        "rooms 0 and 1 lie within 1e-4: they share rank 1",
        n_rooms=3,
        belief=[0.19996, 0.30004, 0.3, 0.2],
        location=3,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    reward.valid(
        "confidence-threshold",
        "c = 0.50025 / 0.25 = 2.001 lies just below 0.667 * 3 in float64: search",
        n_rooms=2,
        belief=[0.24975, 0.50025, 0.25],
        location=2,
        agent=0,
        n_agents=1,
        flags=[*rewards, "confidence-threshold"],
    )
    reward.invalid(
        "agent-beyond-team",
        "agents are 0 … n_agents - 1",
        Raises(ValueError, "agent", "must be <= 1"),
        n_rooms=4,
        belief=b4,
        location=4,
        agent=2,
        n_agents=2,
    )
    reward.invalid(
        "location-beyond-home",
        "locations are rooms 0 … Δ - 1 and home Δ",
        Raises(ValueError, "location", "must be <= 4"),
        n_rooms=4,
        belief=b4,
        location=5,
        agent=0,
        n_agents=1,
    )

    greedy.valid(
        "u-leads-from-home",
        "agent 0 starts its tour",
        n_rooms=4,
        belief=b4,
        location=4,
        agent=0,
        n_agents=2,
        flags=rewards,
    )
    greedy.valid(
        "sure-ends",
        "a sure belief ends",
        n_rooms=3,
        belief=sure,
        location=1,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    greedy.valid(
        "own-room-penalty",
        "standing in the top room, the agent scouts the next",
        n_rooms=4,
        belief=search,
        location=0,
        agent=0,
        n_agents=1,
        flags=rewards,
    )
    greedy.acceptable(
        "tie",
        "rooms 0 and 1 tie at 200: refimpl scouts room 0 (action 1)",
        [2],
        n_rooms=3,
        belief=[0.1, 0.4, 0.4, 0.1],
        location=3,
        agent=0,
        n_agents=1,
        flags=[*rewards, "argmax-lowest"],
    )
    greedy.invalid(
        "no-agents",
        "n_agents >= 1",
        Raises(ValueError, "n_agents", "must be >= 1"),
        n_rooms=3,
        belief=[0.1, 0.4, 0.4, 0.1],
        location=3,
        agent=0,
        n_agents=0,
    )

    padded = ["padded-input"]
    vector.valid(
        "full-size",
        "3 rooms in a PSE of 3, agent in room 1",
        n_rooms=3,
        location=1,
        belief=[0.1, 0.6, 0.2, 0.1],
        size=3,
    )
    vector.valid(
        "padded-home",
        "2 rooms in a PSE of 4: home keeps slot 4, zeros pad the belief",
        n_rooms=2,
        location=2,
        belief=_initial(2),
        size=4,
        flags=padded,
    )
    vector.valid(
        "padded-room",
        "2 rooms in a PSE of 4, agent in room 0",
        n_rooms=2,
        location=0,
        belief=[0.2, 0.5, 0.3],
        size=4,
        flags=padded,
    )
    vector.invalid(
        "size-below-rooms",
        "the PSE is at least as large",
        Raises(ValueError, "size", "must be >= 3"),
        n_rooms=3,
        location=0,
        belief=_initial(3),
        size=2,
    )
    return update.built + reward.built + greedy.built + vector.built


_ROOMS, _BELIEF, _LOCATION = "Δ, an integer >= 1", "Δ + 1 probabilities", "0 … Δ (Δ = home)"
_REWARD_ARGS = {
    "n_rooms": _ROOMS,
    "belief": _BELIEF,
    "location": _LOCATION,
    "agent": "0 … n_agents - 1, the agent's index in its sub-environment",
    "n_agents": "agents of the sub-environment, >= 1",
}
FIRESEARCH = VectorFile(
    name="firesearch",
    title="§IV: the fire-search model, the reward of [1] and the BM baseline",
    notes=(
        "One sub-environment of Δ = n_rooms rooms; room k is the paper's room k + 1.",
        "Belief and fire state: index 0 = u (no fire here), 1 + k = fire in room k (Δ + 1 entries).",
        "Location: 0 … Δ - 1 = rooms, Δ = home. Actions: 0 = end, 1 + k = scout room k (A-007).",
        "Observations: 0 video, 1 thermal, 2 none, 3 unknown.",
    ),
    functions={
        "firesearch_belief_update": Function(
            "§II-A filter with the §IV model",
            {"n_rooms": _ROOMS, "belief": _BELIEF, "action": "0 … Δ", "observation": "0 … 3"},
            "the updated belief, Δ + 1 probabilities",
        ),
        "firesearch_reward": Function(
            "§IV, the reward of [1]", _REWARD_ARGS, "R(b, a) for a = 0 … Δ (end first)"
        ),
        "firesearch_greedy_action": Function("§IV-A, BM", _REWARD_ARGS, "argmax_a R(b, a), an action index"),
        "firesearch_input_vector": Function(
            "§III-A 2) with the policy input of [1]",
            {
                "n_rooms": _ROOMS,
                "location": _LOCATION,
                "belief": _BELIEF,
                "size": "the PSE's rooms, >= n_rooms",
            },
            "2 (size + 1) floats: one-hot location (home at slot size), then the belief padded with zeros",
        ),
    },
    cases=_firesearch_cases,
)


# --- the Q-network and ASRP with padded inputs --------------------------------------------------------


def _qnet_cases() -> list[dict[str, Any]]:
    forward, mlp = Cases("qnetwork_forward"), ["mlp"]
    hidden = _network(2, (3, 4, 2))
    x = [0.5, -0.25, 1.0]
    forward.valid("linear", "one layer: q = x W + b", layers=_network(1, (3, 2)), x=x, flags=mlp)
    forward.valid("one-hidden-relu", "ReLU clips the negative hidden units", layers=hidden, x=x, flags=mlp)
    forward.valid(
        "two-hidden", "two ReLU layers", layers=_network(3, (4, 3, 3, 2)), x=[1.0, 0.0, 0.25, -0.5], flags=mlp
    )
    forward.valid(
        "batch", "two inputs as the rows of a batch", layers=hidden, x=[x, [0.0, 1.0, 0.0]], flags=mlp
    )
    forward.valid(
        "pse-input",
        "a policy-sized network on the input of 3 rooms at home",
        layers=_network(4, (8, 6, 4)),
        x=[0.0, 0.0, 0.0, 1.0, 0.5, 0.125, 0.125, 0.25],
        flags=mlp,
    )
    forward.invalid(
        "input-too-short",
        "x has n_inputs entries",
        Raises(ValueError, "x", "must have shape (3,) or (B, 3)"),
        layers=hidden,
        x=[0.5, 1.0],
    )
    forward.invalid(
        "layers-do-not-chain",
        "layer 1 takes the 4 outputs of layer 0",
        Raises(ValueError, "layers", "must have 4 rows to chain with layer 0"),
        layers=[hidden[0], {"W": [[1.0, 0.0]] * 3, "b": [0.0, 0.0]}],
        x=x,
    )
    forward.invalid(
        "bias-wrong-length",
        "b has one entry per output",
        Raises(ValueError, "layers", "must have shape (2,)"),
        layers=[{"W": [[1.0, 0.0]], "b": [0.0]}],
        x=[0.5],
    )
    return forward.built


QNET = VectorFile(
    name="qnet",
    title="The Q-network's forward pass with given weights",
    notes=("Weights and biases are multiples of 1/8, so most products and sums here are exact in float64.",),
    functions={
        "qnetwork_forward": Function(
            "Q(s) of §II-B, the network of the case study",
            {
                "layers": 'list of {"W": n_in rows of n_out, "b": n_out}, input layer first',
                "x": "one input of n_inputs reals, or a batch of such rows",
            },
            "relu on every hidden layer, linear output: n_outputs reals (a batch gives rows)",
        ),
    },
    cases=_qnet_cases,
)


def _policy_cases() -> list[dict[str, Any]]:
    act, flags = Cases("qpolicy_action"), ["padded-input", "end-first"]
    net = _network(14, (8, 6, 4))
    act.valid(
        "full-size",
        "3 rooms in a PSE of 3: the plain argmax of 4 outputs",
        layers=net,
        pse_rooms=3,
        n_rooms=3,
        location=3,
        belief=_initial(3),
        flags=flags,
    )
    act.valid(
        "reduced-at-home",
        "2 rooms: padded input with home at slot 3, argmax over e = 3 of 4 outputs",
        layers=net,
        pse_rooms=3,
        n_rooms=2,
        location=2,
        belief=_initial(2),
        flags=flags,
    )
    act.valid(
        "reduced-in-room",
        "2 rooms, agent in room 1",
        layers=net,
        pse_rooms=3,
        n_rooms=2,
        location=1,
        belief=[0.2, 0.3, 0.5],
        flags=flags,
    )
    act.valid(
        "single-room",
        "1 room: e = 2 (end and scout room 0)",
        layers=net,
        pse_rooms=3,
        n_rooms=1,
        location=1,
        belief=_initial(1),
        flags=flags,
    )
    act.invalid(
        "larger-than-pse",
        "a sub-environment never exceeds the PSE (eq. (5))",
        Raises(ValueError, "n_rooms", "a sub-environment may not exceed the PSE's 3 rooms"),
        layers=net,
        pse_rooms=3,
        n_rooms=4,
        location=4,
        belief=_initial(4),
    )
    _check_truncation_binds(act.built[1:4])
    return act.built


def _check_truncation_binds(cases: list[dict[str, Any]]) -> None:
    """Each reduced case must be one where ASRP changes the action (the plain argmax lies beyond e)."""
    for case in cases:
        inputs = case["inputs"]
        model = FireSearch(inputs["n_rooms"])
        x = model.input_vector(inputs["location"], np.asarray(inputs["belief"]), size=inputs["pse_rooms"])
        if int(np.argmax(network_from_json(inputs["layers"]).forward(x))) < model.n_actions:
            raise RuntimeError(f"case {case['id']}: the truncation does not change the action")


POLICIES = VectorFile(
    name="policies",
    title="Eqs. (6)–(7), §III-A: a PSE network applied with ASRP and padded inputs",
    notes=(
        "The input is firesearch_input_vector(n_rooms, location, belief, size=pse_rooms) (A-008).",
        "The action is asrp_action(qnetwork_forward(layers, input), e = n_rooms + 1) (A-007).",
    ),
    functions={
        "qpolicy_action": Function(
            "Eqs. (6)–(7), §III-A",
            {
                "layers": "a network with 2 (pse_rooms + 1) inputs and pse_rooms + 1 outputs",
                "pse_rooms": "Δ_S, the PSE's rooms",
                "n_rooms": "the sub-environment's rooms, 1 … pse_rooms",
                "location": "0 … n_rooms (home = n_rooms)",
                "belief": "n_rooms + 1 probabilities",
            },
            "the action index 0 … n_rooms",
        ),
    },
    cases=_policy_cases,
)


# --- whole missions -----------------------------------------------------------------------------------


def _mission(
    missions: Cases,
    slug: str,
    comment: str,
    team: list[dict[str, Any]],
    seed: int,
    flags: Sequence[str],
    **config: Any,
) -> None:
    """Run the mission with its seed; store the fire room and the realised observations as inputs."""
    config = {key: ({"max_steps": 8} | config)[key] for key in MISSION_CONFIG}
    members = [team_member(member, index) for index, member in enumerate(team)]
    options = {key: value for key, value in config.items() if key not in ("n_rooms", "n_agents")}
    record = run_mission(
        config["n_rooms"], config["n_agents"], members, rng=np.random.default_rng(seed), **options
    )
    realised = {
        "team": team,
        "fire_room": record.fire_room,
        "observations": record.observation_table.tolist(),
    }
    missions.valid(slug, comment, **config, **realised, flags=flags)
    if missions.built[-1]["output"] != mission_outcome(record):
        raise RuntimeError(f"case {missions.built[-1]['id']}: the replay differs from the recorded mission")


def _mission_cases() -> list[dict[str, Any]]:
    missions = Cases("replay_mission")
    bm = [{"rule": "greedy"}]
    nets = [{"rule": "qnetwork", "layers": _network(seed, (8, 6, 4))} for seed in (14, 15)]
    loop = ("mission-loop", "fire-model", "eq12-equation")
    bm_flags, net_flags = (*loop, "reward-of-1"), (*loop, "padded-input", "end-first", "mlp")
    common = {"l": 2, "reading": "equation"}
    _mission(
        missions,
        "bm-4x2-nb",
        "4 rooms, 2 BM agents, one environment",
        bm,
        0,
        (*bm_flags, "consensus-nb"),
        n_rooms=4,
        n_agents=2,
        pse_rooms=4,
        consensus="nb",
        **common,
    )
    _mission(
        missions,
        "bm-7x5-nb",
        "7 rooms as 4 + 3, N(0) = (3, 2)",
        bm,
        1,
        (*bm_flags, "consensus-nb"),
        n_rooms=7,
        n_agents=5,
        pse_rooms=4,
        consensus="nb",
        **common,
    )
    _mission(
        missions,
        "bm-7x5-average",
        "as bm-7x5-nb with average consensus",
        bm,
        1,
        (*bm_flags, "consensus-average"),
        n_rooms=7,
        n_agents=5,
        pse_rooms=4,
        consensus="average",
        **common,
    )
    for reading in _READINGS:
        _mission(
            missions,
            f"bm-7x7-l3-{reading}",
            f"N(0) = (4, 3), l = 3, no consensus: the readings part ways ({reading})",
            bm,
            2,
            ("mission-loop", "fire-model", "reward-of-1", f"eq12-{reading}", "consensus-none"),
            n_rooms=7,
            n_agents=7,
            pse_rooms=4,
            l=3,
            reading=reading,
            consensus="none",
        )
    _mission(
        missions,
        "qnet-5x4-nb",
        "5 rooms as 3 + 2, two PSE networks of 3 rooms: ASRP in w = 1",
        nets,
        0,
        (*net_flags, "consensus-nb"),
        n_rooms=5,
        n_agents=4,
        pse_rooms=3,
        consensus="nb",
        **common,
    )
    _mission(
        missions,
        "qnet-5x4-none",
        "as qnet-5x4-nb without consensus, another seed",
        nets,
        3,
        (*net_flags, "consensus-none"),
        n_rooms=5,
        n_agents=4,
        pse_rooms=3,
        consensus="none",
        **common,
    )
    return missions.built


MISSIONS = VectorFile(
    name="missions",
    title="Whole missions (§III over §IV), replayable step by step from their realised observations",
    notes=(
        "Agent i sits in sub-environment i mod eta as its (i // eta)-th agent and uses "
        "team[(i // eta) mod len(team)] (A-060).",
        "A step: eq. (12) on the counts after the previous step; every active agent acts; scouts move, "
        "observe observations[t][i] and update their belief; ends are recorded (eq. (11)); the agents of a "
        "sub-environment that observed agree (consensus); an agent that has taken max_steps steps retires "
        "(A-061, A-063, A-064).",
        "observations[t][i] is -1 where agent i did not observe at step t; in the trace -1 is 'no action'.",
        "trace[t].beliefs[i] is agent i's belief over its own sub-environment after step t.",
        "The mission succeeds when the most confident agent names the fire's room (A-062).",
    ),
    functions={
        "replay_mission": Function(
            "§III (eqs. (5)–(12)) over the §IV case study",
            {
                "n_rooms": "rooms of the building",
                "n_agents": "r",
                "team": 'decision rules: {"rule": "greedy"} (BM) or {"rule": "qnetwork", "layers": [...]}',
                "pse_rooms": "Δ_S",
                "l": "l of eq. (12)",
                "reading": "reading of eq. (12) (A-005)",
                "max_steps": "per-agent step cap (A-064)",
                "consensus": "'nb', 'average' (gain 0.05, tol 3e-5) or 'none' (A-063)",
                "fire_room": "the room on fire, 0 … n_rooms - 1",
                "observations": "realised observations, a row per step, an entry per agent (-1 = none)",
            },
            '{"claimed_room", "claimant", "success", "iterations", '
            '"trace": [{"actions", "observations", "beliefs"}, ...]}',
        ),
    },
    cases=_mission_cases,
)

FILES = (
    SUBENVIRONMENTS,
    DISTRIBUTION,
    COMPLETION,
    POMDP_FILE,
    CONSENSUS,
    FIRESEARCH,
    QNET,
    POLICIES,
    MISSIONS,
)
"""Every vector file, in the order the docs list them."""
