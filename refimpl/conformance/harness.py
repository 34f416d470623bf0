"""The harness: run an adapter on the vectors, compare, and report pass / fail / skip per case.

A case passes when the adapter's outcome matches the case's expected outcome or, for an ``acceptable``
case, one of its alternatives. Outputs match by :func:`compare` (floats within the file's tolerances,
everything else exactly). An expected error matches when the adapter raises that type (or a subclass)
with a message naming the argument; with ``strict_messages`` the message must also match the case's
pattern (refimpl's own wording: used when refimpl itself runs through the harness).

A run is never silently green: :func:`coverage_problem` says when no case was verified (an ``xfail`` or
a skip verifies nothing) or a function the run requires was not covered, and :func:`unmatched_methods`
names adapter methods that match no function. An adapter named ``"module:factory"`` or given as a
:class:`.stdio.Command` runs in a process of its own, driven over the stdio protocol (:mod:`.stdio`),
each case (its call and the ``--strict-messages`` match) within the time limit.
"""

from __future__ import annotations

import difflib
import fnmatch
import json
import math
import re
import shlex
import sys
import time
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .._validation import fail, read_bounded
from .stdio import Command, CommandProcess, Matcher, request_line
from .trace import departure
from .vectors import VECTORS_DIR, Case, load_vectors
from .worker import Outcome, call, one_line, plain, public_methods

__all__ = [
    "DEFAULT_TIMEOUT",
    "MAX_TIMEOUT",
    "REPORT_SCHEMA",
    "SHIPPED",
    "STATUSES",
    "VERDICTS",
    "Report",
    "Result",
    "Runner",
    "compare",
    "coverage_problem",
    "expand_require",
    "failure_text",
    "judge",
    "names_argument",
    "plain",
    "read_patterns",
    "reproduction",
    "run_case",
    "run_cases",
    "selected",
    "summarise",
    "unmatched_methods",
]

REPORT_SCHEMA = "refimpl-conformance-report/2"
MAX_PATTERN_BYTES = 1 << 20  # a skip or xfail file
DEFAULT_TIMEOUT = 60.0
"""Seconds a case may take in a worker process before it fails as timed out (A-131)."""
MAX_TIMEOUT = 86400.0
"""Longest per-case time limit accepted (a day); 0 or ``None`` means none."""
SHIPPED = "shipped"
"""The requirement ``--require shipped``: every case of the vectors shipped with this version verified."""
MAX_PATTERN_BYTES = 2**20
"""Largest skip or xfail file read."""
Status = Literal["pass", "fail", "skip", "xfail", "xpass"]
STATUSES: tuple[Status, ...] = ("pass", "fail", "skip", "xfail", "xpass")
VERDICTS = ("valid", "invalid", "acceptable")
_SHORT_CALL = 300  # longest inputs printed inline in a reproduction; longer ones are loaded from the file


@dataclass(frozen=True)
class Result:
    """The status of one case and, unless it passed cleanly, why.

    ``deselected`` marks a skip the run asked for (skip patterns, a verdict filter), as opposed to one
    the adapter caused (no method, ``NotImplementedError``).
    """

    case: Case
    status: Status
    message: str = ""
    deselected: bool = False
    reproduce: str = ""

    @property
    def verified(self) -> bool:
        """Whether the case was checked and passed (an ``xpass`` too; an ``xfail`` verifies nothing)."""
        return self.status in ("pass", "xpass")

    def to_dict(self) -> dict[str, Any]:
        c = self.case
        extra = {"reproduce": self.reproduce} if self.reproduce else {}
        return (
            extra
            | {
                "file": c.file,
                "id": c.id,
                "function": c.function,
                "equation": c.equation,
                "flags": list(c.flags),
                "verdict": c.verdict,
                "status": self.status,
                "message": self.message,
            }
            | extra
        )


@dataclass(frozen=True)
class Report:
    """The results of one run, in case order, and the adapter's public methods."""

    adapter: str
    strict_messages: bool
    results: tuple[Result, ...]
    methods: tuple[str, ...] = ()
    summary: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "summary", summarise(self.results))

    @property
    def ok(self) -> bool:
        """True when no case failed and one was verified (see :func:`coverage_problem` for requirements)."""
        return self.summary["fail"] == 0 and any(result.verified for result in self.results)

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": REPORT_SCHEMA,
            "adapter": self.adapter,
            "strict_messages": self.strict_messages,
            "summary": self.summary,
            "cases": [result.to_dict() for result in self.results],
        }


def summarise(results: Iterable[Result]) -> dict[str, int]:
    """The number of results of each status."""
    counts: dict[str, int] = {status: 0 for status in STATUSES}
    for result in results:
        counts[result.status] += 1
    return counts


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def compare(expected: Any, actual: Any, rtol: float, atol: float, path: str = "output") -> str | None:
    """None when ``actual`` (plain data) matches ``expected``, else the first mismatch and where it is."""
    if isinstance(expected, bool) or expected is None or isinstance(expected, str):
        if type(actual) is not type(expected) or actual != expected:
            return f"{path}: expected {expected!r}, got {_show(actual)}"
        return None
    if isinstance(expected, int):
        if isinstance(actual, bool) or not isinstance(actual, int) or actual != expected:
            return f"{path}: expected the integer {expected!r}, got {_show(actual)}"
        return None
    if isinstance(expected, float):
        if isinstance(actual, bool) or not isinstance(actual, (int, float)):
            return f"{path}: expected the number {expected!r}, got {_show(actual)}"
        if not (math.isfinite(actual) and abs(actual - expected) <= atol + rtol * abs(expected)):
            return f"{path}: expected {expected!r}, got {actual!r} (rtol {rtol!r}, atol {atol!r})"
        return None
    if isinstance(expected, list):
        return _compare_list(expected, actual, rtol, atol, path)
    return _compare_dict(expected, actual, rtol, atol, path)


def _compare_list(expected: list[Any], actual: Any, rtol: float, atol: float, path: str) -> str | None:
    if not isinstance(actual, list) or len(actual) != len(expected):
        return f"{path}: expected a list of length {len(expected)}, got {_show(actual)}"
    for index, (want, got) in enumerate(zip(expected, actual, strict=True)):
        if (problem := compare(want, got, rtol, atol, f"{path}[{index}]")) is not None:
            return problem
    return None


def _compare_dict(expected: dict[str, Any], actual: Any, rtol: float, atol: float, path: str) -> str | None:
    if not isinstance(actual, dict):
        return f"{path}: expected a mapping with keys {sorted(expected)}, got {_show(actual)}"
    if set(actual) != set(expected):
        return f"{path}: expected the keys {sorted(expected)}, got {sorted(actual)}"
    for key, want in expected.items():
        if (problem := compare(want, actual[key], rtol, atol, f"{path}.{key}")) is not None:
            return problem
    return None


def names_argument(message: str, argument: str) -> bool:
    """Whether ``message`` names ``argument`` as a whole word (``delta_s`` in ``"delta_s=0: ..."``)."""
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(argument)}(?![A-Za-z0-9_])", message) is not None


Search = Callable[[str, str], "bool | None"]
"""``search(pattern, text)``: whether the pattern matches, ``None`` when the case's time ran out."""


def _search_here(pattern: str, text: str) -> bool:
    return re.search(pattern, text) is not None


class _OutOfTimeError(Exception):
    """The case's time limit came while its message was matched against the pattern."""


def _error_problem(error: Mapping[str, str], outcome: Outcome, strict: bool, search: Search) -> str | None:
    wanted = f"{error['type']} naming {error['argument']!r}"
    if error["type"] not in outcome.types:
        return f"expected {wanted}, got {outcome.exception}"
    if not names_argument(outcome.message, error["argument"]):
        return f"expected {wanted}, got a message that does not name it: {outcome.exception}"
    if strict:
        found = search(error["match"], outcome.message)
        if found is None:
            raise _OutOfTimeError
        if not found:
            return f"expected {wanted} matching {error['match']!r}, got {outcome.exception}"
    return None


def _partial_problem(expected: Mapping[str, Any], outcome: Outcome, case: Case) -> str:
    """Where a replay that raised had got to: its first departing step, or the last step that agreed."""
    steps = outcome.partial
    where = departure({"trace": expected["trace"][: len(steps)]}, {"trace": steps}, case.rtol, case.atol)
    if where is not None and not where.startswith("the trace has"):
        return f"{where}; "
    agreed = min(len(steps), len(expected["trace"]))
    return f"the first {agreed} steps agree (last agreeing step {agreed}); " if agreed else ""


def _problem(
    expected: Mapping[str, Any], outcome: Outcome, case: Case, strict: bool, search: Search
) -> str | None:
    """None when ``outcome`` fits ``expected`` (``{"output": ...}`` or ``{"error": ...}``)."""
    if "error" in expected:
        if outcome.kind == "output":
            error, got = expected["error"], _show(outcome.value)
            return f"expected {error['type']} naming {error['argument']!r}, got the output {got}"
        return _error_problem(expected["error"], outcome, strict, search)
    if outcome.kind == "raised":
        reached = ""
        if case.function == "replay_mission" and isinstance(outcome.partial, list):
            reached = _partial_problem(expected["output"], outcome, case)
        return f"{reached}expected an output, the adapter raised {outcome.exception}"
    problem = compare(expected["output"], outcome.value, case.rtol, case.atol)
    if problem is not None and case.function == "replay_mission":
        where = departure(expected["output"], outcome.value, case.rtol, case.atol)
        return problem if where is None else f"{where}; {problem}"
    return problem


def judge(
    case: Case, outcome: Outcome, *, strict_messages: bool = False, search: Search | None = None
) -> Result:
    """The result of ``case`` given what the adapter did.

    No method, a skip answer or ``NotImplementedError`` skips the case. A time-out, an adapter that
    died or broke the protocol, and a Python exception that is not an ``Exception`` (``SystemExit``,
    ``KeyboardInterrupt``, ...) fail it. ``search`` matches the strict messages (default ``re.search``
    here; a ``None`` from it means the case's time ran out, and the case fails as timed out).
    """
    if outcome.kind == "missing":
        return Result(case, "skip", outcome.message)
    if outcome.kind in ("timeout", "died", "garbled"):
        return Result(case, "fail", outcome.message)
    if outcome.kind == "raised":
        if "NotImplementedError" in outcome.types:
            return Result(case, "skip", outcome.exception)
        if "BaseException" in outcome.types and "Exception" not in outcome.types:
            return Result(case, "fail", f"the adapter raised {outcome.exception}, which is not an Exception")
    outcomes = [case.expected, *case.alternatives]
    try:
        problems = [
            _problem(expected, outcome, case, strict_messages, search or _search_here)
            for expected in outcomes
        ]
    except _OutOfTimeError:
        return Result(case, "fail", "timed out matching the message against the case's pattern")
    if problems[0] is None:
        return Result(case, "pass")
    if None in problems:
        return Result(case, "pass", f"matched acceptable alternative {problems.index(None) - 1}")
    extra = " (no acceptable alternative matched either)" if len(outcomes) > 1 else ""
    return Result(case, "fail", problems[0] + extra)


def run_case(adapter: object, case: Case, *, strict_messages: bool = False) -> Result:
    """Call the adapter's method for ``case`` here, on a copy of its inputs, and judge the outcome.

    In this process a ``KeyboardInterrupt`` stops the run (it cannot be told from Ctrl-C) and there is
    no time limit: :class:`Runner` with an adapter name runs the adapter in a worker process instead.
    """
    return judge(
        case,
        call(adapter, case.function, case.inputs, catch_interrupt=False),
        strict_messages=strict_messages,
    )


def read_patterns(path: str | Path | None) -> tuple[str, ...]:
    """Patterns of a skip or xfail file: one per line, ``#`` starts a comment, blank lines ignored.

    A pattern is a case id with shell wildcards (``replay_mission/*``) or ``flag:NAME`` (every case
    carrying that flag). ``None`` gives no patterns.
    """
    if path is None:
        return ()
    if not isinstance(path, (str, Path)):
        fail("path", path, "must be a str, a pathlib.Path or None", TypeError)
    data = read_bounded(path, MAX_PATTERN_BYTES, name="pattern file")  # a regular file only
    try:
        lines = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        fail("pattern file", str(path), f"is not UTF-8 text ({exc.reason} at byte {exc.start})")
    return tuple(line.split("#", 1)[0].strip() for line in lines if line.split("#", 1)[0].strip())


def selected(case: Case, patterns: Iterable[str]) -> bool:
    """Whether any pattern (see :func:`read_patterns`) selects ``case``."""
    for pattern in patterns:
        if pattern.startswith("flag:"):
            if pattern[len("flag:") :] in case.flags:
                return True
        elif fnmatch.fnmatchcase(case.id, pattern):
            return True
    return False


def python_command(spec: str) -> Command:
    """The command that serves the Python adapter ``spec`` (``"module:factory"``) over the stdio protocol."""
    return Command(
        (sys.executable, "-m", "refimpl.conformance.serve", spec), spec, python_path=tuple(sys.path)
    )


class Runner:
    """Runs cases one at a time: skip and xfail patterns, a verdict filter, then the adapter.

    ``adapter`` is an object (called in this process, with no time limit), a ``"module:factory"`` name
    (served by :mod:`.serve` in a process of its own) or a :class:`.stdio.Command` (any language, over
    the stdio protocol). In a process each case has ``timeout`` seconds (``None``: no limit) for its
    call and its strict-message match; starting it may raise :class:`.stdio.FactoryError`. ``vectors``
    is the directory the cases came from (for the reproduction lines). Use as a context manager, or
    call :meth:`close`.
    """

    def __init__(
        self,
        adapter: object,
        *,
        skip: Iterable[str] = (),
        xfail: Iterable[str] = (),
        only: Collection[str] = (),
        strict_messages: bool = False,
        timeout: float | None = DEFAULT_TIMEOUT,
        vectors: str | None = None,
    ) -> None:
        for verdict in only:
            if verdict not in VERDICTS:
                fail("only", verdict, f"must be one of {', '.join(VERDICTS)}")
        if timeout is not None and not (
            isinstance(timeout, (int, float)) and not isinstance(timeout, bool) and 0 < timeout <= MAX_TIMEOUT
        ):
            fail("timeout", timeout, f"must be a positive number of seconds up to {MAX_TIMEOUT:g}, or None")
        self.skip, self.xfail, self.only = tuple(skip), tuple(xfail), tuple(only)
        self.strict_messages, self.timeout, self.vectors = strict_messages, timeout, vectors
        self._adapter: object = adapter
        self.command: Command | None = None
        self._process: CommandProcess | None = None
        self._matcher: Matcher | None = None
        if isinstance(adapter, str):
            adapter = python_command(adapter)
        if isinstance(adapter, Command):
            self.name, self.command = adapter.name, adapter
            self._process = CommandProcess(adapter, timeout)
            self._process.start()
            self.methods = self._process.methods
        else:
            self.name, self.command = f"{type(adapter).__module__}:{type(adapter).__qualname__}", None
            self.methods = public_methods(adapter)

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the adapter's process and the matcher's, if any."""
        if self._process is not None:
            self._process.close()
        if self._matcher is not None:
            self._matcher.close()

    def _search(self, deadline: float | None) -> Search:
        if self._matcher is None:
            self._matcher = Matcher()
        matcher = self._matcher
        return lambda pattern, text: matcher.search(pattern, text, deadline)

    def run(self, case: Case) -> Result:
        """The result of one case (with its reproduction line when it fails)."""
        if selected(case, self.skip):
            return Result(case, "skip", "listed in the skip patterns", deselected=True)
        if self.only and case.verdict not in self.only:
            return Result(
                case, "skip", f"verdict {case.verdict} not selected (only {', '.join(self.only)})", True
            )
        if self._process is not None:
            deadline = None if self.timeout is None else time.monotonic() + self.timeout
            outcome = self._process.call(case.function, case.inputs, case.id, deadline)
            result = judge(case, outcome, strict_messages=self.strict_messages, search=self._search(deadline))
        else:
            outcome = call(self._adapter, case.function, case.inputs, catch_interrupt=False)
            result = judge(case, outcome, strict_messages=self.strict_messages)
        if selected(case, self.xfail) and result.status in ("pass", "fail"):
            result = Result(case, "xfail" if result.status == "fail" else "xpass", result.message)
        if result.status in ("fail", "xfail"):
            line = reproduction(case, self.name, self.vectors, command=self.command)
            result = Result(case, result.status, result.message, result.deselected, line)
        return result


def run_cases(
    adapter: object,
    cases: Sequence[Case],
    *,
    adapter_name: str | None = None,
    skip: Iterable[str] = (),
    xfail: Iterable[str] = (),
    only: Collection[str] = (),
    strict_messages: bool = False,
    timeout: float | None = DEFAULT_TIMEOUT,
    on_result: Callable[[Result], None] | None = None,
) -> Report:
    """Run every case (see :class:`Runner`); ``skip`` and ``xfail`` are patterns (:func:`read_patterns`).

    A case selected by ``skip``, or whose verdict is not in ``only`` (when given), is not run. A failing
    case selected by ``xfail`` becomes ``xfail`` and a passing one ``xpass``; neither counts as a
    failure, and an ``xfail`` verifies nothing. ``on_result`` is called after each case (to write a
    report as the run goes).
    """
    options = {"skip": skip, "xfail": xfail, "only": only, "strict_messages": strict_messages}
    with Runner(adapter, timeout=timeout, **options) as runner:  # type: ignore[arg-type]
        results = []
        for case in cases:
            results.append(runner.run(case))
            if on_result is not None:
                on_result(results[-1])
    return Report(adapter_name or runner.name, strict_messages, tuple(results), runner.methods)


def unmatched_methods(methods: Iterable[str], functions: Collection[str]) -> list[str]:
    """The adapter's methods that match no vector function, each with a close name if any."""
    out = []
    for name in methods:
        if name not in functions:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            out.append(f"{name} (did you mean {close[0]}?)" if close else name)
    return out


def expand_require(require: Iterable[str], functions: Collection[str]) -> list[str]:
    """The functions a run requires: ``all`` is every function of the vectors, ``shipped`` stays as it
    is (every case of the shipped vectors, see :func:`coverage_problem`); unknown names raise."""
    names: list[str] = []
    for name in require:
        if name == "all":
            names.extend(sorted(functions))
        elif name in functions or name == SHIPPED:
            names.append(name)
        else:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            fail("require", name, f"is not a function of the vectors, 'all' or '{SHIPPED}'{hint}")
    return list(dict.fromkeys(names))


def _unverified(
    cases: Sequence[Case], results: Mapping[tuple[str, str], Result], declared: bool
) -> list[str]:
    """Why each case is not verified: no result (not run), or its status; ``declared`` lets the run's
    own skip patterns and verdict filter leave cases out."""
    why = []
    for case in cases:
        result = results.get((case.file, case.id))
        if result is None or result.case != case:
            why.append(
                f"{case.id}: not run" if result is None else f"{case.id}: differs from the shipped case"
            )
        elif not result.verified and not (declared and result.deselected):
            why.append(f"{case.id}: {result.status}" + (f" ({result.message})" if result.message else ""))
    return why


def coverage_problem(
    results: Sequence[Result], require: Iterable[str] = (), cases: Sequence[Case] | None = None
) -> str | None:
    """None when the run verified a case and covered every requirement, else why not (one line).

    A case is verified when it passed (``pass``, ``xpass``); an ``xfail`` or a skip verifies nothing.
    A required function is covered when every one of its ``cases`` (default: those with a result) was
    verified, apart from those the run itself deselected (skip patterns, verdict filter): a case with
    no result, such as one pytest's ``-k`` left out, is not. ``shipped`` requires every case of the
    vectors shipped with this version of refimpl verified, unchanged, with no exception.
    """
    require = list(require)
    if not any(result.verified for result in results):
        if not results:
            return "nothing was verified: no case ran"
        reasons = sorted({result.message for result in results if result.status == "skip"})
        why = "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else "")
        if all(result.status == "skip" for result in results):
            return f"nothing ran: all {len(results)} cases were skipped ({why})"
        counts = summarise(results)
        listed = ", ".join(f"{n} {status}" for status, n in counts.items() if n)
        note = "; an xfail verifies nothing" if counts["xfail"] else ""
        return f"nothing was verified: no case passed ({listed}{note})"
    by_key = {(result.case.file, result.case.id): result for result in results}
    universe = list(cases) if cases is not None else [result.case for result in results]
    for function in require:
        if function == SHIPPED:
            continue
        own = [case for case in universe if case.function == function]
        missed = _unverified(own, by_key, declared=True)
        checked = sum(by_key[(c.file, c.id)].verified for c in own if (c.file, c.id) in by_key)
        if not checked:
            return f"required function {function} was not checked: none of its {len(own)} cases was verified"
        if missed:
            return (
                f"required function {function} is not fully covered: {len(missed)} of its {len(own)} "
                f"cases were not verified ({missed[0]})"
            )
    if SHIPPED in require:
        shipped = load_vectors(VECTORS_DIR)
        missed = _unverified(shipped, by_key, declared=False)
        if missed:
            return (
                f"--require {SHIPPED}: {len(missed)} of the {len(shipped)} shipped cases were not verified "
                f"({missed[0]})"
            )
    return None


def _literal(value: Any) -> str:
    """Python source for a JSON value; strings and keys as JSON literals (valid Python escapes)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_literal(item) for item in value) + "]"
    return repr(value)


def _is_name(text: str) -> bool:
    return text.isidentifier() and text.isascii()


def _load_case_source(case: Case, directory: str | None) -> str:
    where = (
        "" if directory is None or Path(directory) == VECTORS_DIR else f", directory={json.dumps(directory)}"
    )
    return (
        "from refimpl.conformance.vectors import load_case"
        f"; case = load_case({json.dumps(case.file)}, {json.dumps(case.id)}{where})"
    )


def _command_reproduction(case: Case, command: Command, directory: str | None) -> str:
    """Pipe the case's request into the command (its answer follows its hello line)."""
    line = request_line(case.function, case.inputs, case.id).decode("ascii").rstrip("\n")
    if len(line) <= _SHORT_CALL:
        feed = f"printf '%s\\n' {shlex.quote(line)}"
    else:
        source = (
            f"{_load_case_source(case, directory)}; from refimpl.conformance.stdio import request_line"
            "; import sys; sys.stdout.buffer.write(request_line(case.function, case.inputs, case.id))"
        )
        feed = f"python -c {shlex.quote(source)}"
    return f"{feed} | {one_line(command.name)}"


def reproduction(
    case: Case, adapter_name: str, directory: str | None = None, *, command: Command | None = None
) -> str:
    """A shell command (one line, safe to paste) that calls the adapter on the case's inputs and prints it.

    For a Python adapter, short inputs are written into the command; long ones, and any whose names are
    not plain identifiers, are loaded from the vector file with :func:`.vectors.load_case`. The Python
    source is quoted with ``shlex.quote``, and every string in it is a JSON-escaped literal. For an
    adapter ``command``, the case's request line is piped into it.
    """
    if command is not None and command.argv[1:3] != ("-m", "refimpl.conformance.serve"):
        return _command_reproduction(case, command, directory)
    arguments = ", ".join(f"{key}={_literal(value)}" for key, value in case.inputs.items())
    load = "from refimpl.conformance.adapter import load_adapter"
    load += f"; adapter = load_adapter({json.dumps(adapter_name)})"
    inline = _is_name(case.function) and all(_is_name(key) for key in case.inputs)
    if inline and len(arguments) <= _SHORT_CALL:
        call_text = f"adapter.{case.function}({arguments})"
    else:
        load += "; " + _load_case_source(case, directory)
        call_text = "getattr(adapter, case.function)(**case.inputs)"
    return f"python -c {shlex.quote(f'{load}; print({call_text})')}"


def failure_text(result: Result, adapter_name: str, directory: str | None = None) -> str:
    """The report of a failed case: id, equation, file, flags, comment, the mismatch and a reproduction.

    Every line comes from the case or the adapter; each is kept to one line (newlines and control
    characters escaped), so a vector file cannot forge output lines.
    """
    case = result.case
    flags = f" [flags: {', '.join(case.flags)}]" if case.flags else ""
    reproduce = result.reproduce or reproduction(case, adapter_name, directory)
    return (
        f"FAIL {one_line(case.id)} [{one_line(case.equation)}] ({one_line(case.file)}){one_line(flags)}\n"
        f"  case: {one_line(case.comment)}\n"
        f"  {one_line(result.message)}\n"
        f"  reproduce: {reproduce}"
    )
