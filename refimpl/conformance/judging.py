"""Judging one case: does the adapter's outcome match the case's expected outcome, or one of its
acceptable alternatives?

Outputs match by :func:`compare` (floats within the file's tolerances, everything else exactly, A-102).
An expected error matches when the adapter raised that type (or a subclass) with a message naming the
argument as a whole word (A-100); with ``strict_messages`` the message must also match the case's
pattern (refimpl's own wording). A replay that departs is reported at its first departing step.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from typing import Any

from .outcome import Outcome
from .results import Result
from .trace import departure
from .vectors import Case

__all__ = ["Search", "compare", "judge", "names_argument"]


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
