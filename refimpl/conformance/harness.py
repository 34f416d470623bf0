"""The harness: run an adapter on the vectors, compare, and report pass / fail / skip per case.

A case passes when the adapter's outcome matches the case's expected outcome or, for an ``acceptable``
case, one of its alternatives. Outputs match by :func:`compare` (floats within the file's tolerances,
everything else exactly). An expected error matches when the adapter raises that type (or a subclass)
with a message naming the argument; with ``strict_messages`` the message must also match the case's
pattern (refimpl's own wording: used when refimpl itself runs through the harness).

A run is never silently green: :func:`coverage_problem` says when nothing ran or a function the run
requires was not covered, and :func:`unmatched_methods` names adapter methods that match no function.
"""

from __future__ import annotations

import difflib
import fnmatch
import json
import math
import re
import shlex
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .._validation import fail, read_bounded
from .trace import departure
from .vectors import VECTORS_DIR, Case
from .worker import AdapterProcess, Outcome, call, one_line, plain, public_methods

__all__ = [
    "DEFAULT_TIMEOUT",
    "REPORT_SCHEMA",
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

    def to_dict(self) -> dict[str, Any]:
        c = self.case
        return {
            "file": c.file,
            "id": c.id,
            "function": c.function,
            "equation": c.equation,
            "flags": list(c.flags),
            "verdict": c.verdict,
            "status": self.status,
            "message": self.message,
        }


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
        """True when no case failed (see :func:`coverage_problem` for whether anything was checked)."""
        return self.summary["fail"] == 0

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


def _error_problem(error: Mapping[str, str], outcome: Outcome, strict: bool) -> str | None:
    wanted = f"{error['type']} naming {error['argument']!r}"
    if error["type"] not in outcome.types:
        return f"expected {wanted}, got {outcome.exception}"
    if not names_argument(outcome.message, error["argument"]):
        return f"expected {wanted}, got a message that does not name it: {outcome.exception}"
    if strict and re.search(error["match"], outcome.message) is None:
        return f"expected {wanted} matching {error['match']!r}, got {outcome.exception}"
    return None


def _problem(expected: Mapping[str, Any], outcome: Outcome, case: Case, strict: bool) -> str | None:
    """None when ``outcome`` fits ``expected`` (``{"output": ...}`` or ``{"error": ...}``)."""
    if "error" in expected:
        if outcome.kind == "output":
            error, got = expected["error"], _show(outcome.value)
            return f"expected {error['type']} naming {error['argument']!r}, got the output {got}"
        return _error_problem(expected["error"], outcome, strict)
    if outcome.kind == "raised":
        return f"expected an output, the adapter raised {outcome.exception}"
    problem = compare(expected["output"], outcome.value, case.rtol, case.atol)
    if problem is not None and case.function == "replay_mission":
        where = departure(expected["output"], outcome.value, case.rtol, case.atol)
        return problem if where is None else f"{where}; {problem}"
    return problem


def judge(case: Case, outcome: Outcome, *, strict_messages: bool = False) -> Result:
    """The result of ``case`` given what the adapter did.

    No method or ``NotImplementedError`` skips the case. A time-out, a worker that died and an
    exception that is not an ``Exception`` (``SystemExit``, ``KeyboardInterrupt``, ...) fail it.
    """
    if outcome.kind == "missing":
        return Result(case, "skip", outcome.message)
    if outcome.kind in ("timeout", "died"):
        return Result(case, "fail", outcome.message)
    if outcome.kind == "raised":
        if "NotImplementedError" in outcome.types:
            return Result(case, "skip", outcome.exception)
        if "Exception" not in outcome.types:
            return Result(case, "fail", f"the adapter raised {outcome.exception}, which is not an Exception")
    outcomes = [case.expected, *case.alternatives]
    problems = [_problem(expected, outcome, case, strict_messages) for expected in outcomes]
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
    lines = read_bounded(path, MAX_PATTERN_BYTES, name="pattern file").decode("utf-8").splitlines()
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


class Runner:
    """Runs cases one at a time: skip and xfail patterns, a verdict filter, then the adapter.

    ``adapter`` is an object (called in this process) or a ``"module:factory"`` name, built in a
    worker process where each case has ``timeout`` seconds (``None``: no limit); building it may raise
    :class:`.worker.FactoryError`. Use as a context manager, or call :meth:`close`.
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
    ) -> None:
        for verdict in only:
            if verdict not in VERDICTS:
                fail("only", verdict, f"must be one of {', '.join(VERDICTS)}")
        if timeout is not None and not (isinstance(timeout, (int, float)) and 0 < timeout < math.inf):
            fail("timeout", timeout, "must be a positive number of seconds or None")
        self.skip, self.xfail, self.only = tuple(skip), tuple(xfail), tuple(only)
        self.strict_messages = strict_messages
        self._adapter, self._process = adapter, None
        if isinstance(adapter, str):
            self.name = adapter
            self._process = AdapterProcess(adapter, timeout)
            self._process.start()
            self.methods = self._process.methods
        else:
            self.name = f"{type(adapter).__module__}:{type(adapter).__qualname__}"
            self.methods = public_methods(adapter)

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the worker process, if any."""
        if self._process is not None:
            self._process.close()

    def run(self, case: Case) -> Result:
        """The result of one case."""
        if selected(case, self.skip):
            return Result(case, "skip", "listed in the skip patterns", deselected=True)
        if self.only and case.verdict not in self.only:
            return Result(
                case, "skip", f"verdict {case.verdict} not selected (only {', '.join(self.only)})", True
            )
        if self._process is not None:
            outcome = self._process.call(case.function, case.inputs)
        else:
            outcome = call(self._adapter, case.function, case.inputs, catch_interrupt=False)
        result = judge(case, outcome, strict_messages=self.strict_messages)
        if selected(case, self.xfail) and result.status in ("pass", "fail"):
            result = Result(case, "xfail" if result.status == "fail" else "xpass", result.message)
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
    failure. ``on_result`` is called after each case (to write a report as the run goes).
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
    """The adapter's public methods that match no vector function, each with a close name if any."""
    out = []
    for name in methods:
        if name not in functions:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            out.append(f"{name} (did you mean {close[0]}?)" if close else name)
    return out


def expand_require(require: Iterable[str], functions: Collection[str]) -> list[str]:
    """The functions a run requires: ``all`` is every function of the vectors; unknown names raise."""
    names: list[str] = []
    for name in require:
        if name == "all":
            names.extend(sorted(functions))
        elif name in functions:
            names.append(name)
        else:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            fail("require", name, f"is not a function of the vectors{hint}")
    return list(dict.fromkeys(names))


def coverage_problem(results: Sequence[Result], require: Iterable[str] = ()) -> str | None:
    """None when the run checked something and covered every required function, else why not.

    A required function is covered when every one of its cases ran, apart from those the run itself
    deselected (skip patterns, verdict filter), and at least one ran.
    """
    if not any(result.status != "skip" for result in results):
        reasons = sorted({result.message for result in results})
        listed = "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else "")
        return f"nothing ran: all {len(results)} cases were skipped ({listed})"
    for function in require:
        own = [result for result in results if result.case.function == function]
        if not any(result.status != "skip" for result in own):
            return f"required function {function} was not checked: all its {len(own)} cases were skipped"
        missed = [result for result in own if result.status == "skip" and not result.deselected]
        if missed:
            first = missed[0]
            return (
                f"required function {function} is not fully covered: {len(missed)} of its {len(own)} "
                f"cases were skipped ({first.case.id}: {first.message})"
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


def reproduction(case: Case, adapter_name: str, directory: str | None = None) -> str:
    """A shell command (one line, safe to paste) that calls the adapter on the case's inputs and prints it.

    Short inputs are written into the command; long ones, and any whose names are not plain
    identifiers, are loaded from the vector file with :func:`.vectors.load_case`. The Python source is
    quoted with ``shlex.quote``, and every string in it is a JSON-escaped literal.
    """
    arguments = ", ".join(f"{key}={_literal(value)}" for key, value in case.inputs.items())
    load = "from refimpl.conformance.adapter import load_adapter"
    load += f"; adapter = load_adapter({json.dumps(adapter_name)})"
    inline = _is_name(case.function) and all(_is_name(key) for key in case.inputs)
    if inline and len(arguments) <= _SHORT_CALL:
        call_text = f"adapter.{case.function}({arguments})"
    else:
        where = (
            ""
            if directory is None or Path(directory) == VECTORS_DIR
            else f", directory={json.dumps(directory)}"
        )
        load += (
            "; from refimpl.conformance.vectors import load_case"
            f"; case = load_case({json.dumps(case.file)}, {json.dumps(case.id)}{where})"
        )
        call_text = "getattr(adapter, case.function)(**case.inputs)"
    return f"python -c {shlex.quote(f'{load}; print({call_text})')}"


def failure_text(result: Result, adapter_name: str, directory: str | None = None) -> str:
    """The report of a failed case: id, equation, file, flags, comment, the mismatch and a reproduction.

    Every line comes from the case or the adapter; each is kept to one line (newlines and control
    characters escaped), so a vector file cannot forge output lines.
    """
    case = result.case
    flags = f" [flags: {', '.join(case.flags)}]" if case.flags else ""
    return (
        f"FAIL {one_line(case.id)} [{one_line(case.equation)}] ({one_line(case.file)}){one_line(flags)}\n"
        f"  case: {one_line(case.comment)}\n"
        f"  {one_line(result.message)}\n"
        f"  reproduce: {reproduction(case, adapter_name, directory)}"
    )
