"""Where a replayed mission departs from the expected one: the first step and agent that differ.

A mission trace is a chain of discrete decisions, so its final outcome says little about what went
wrong; :func:`departure` names the first step (1-based, as the paper counts steps) and the 0-based
agent at which an implementation's trace leaves the expected one, and what differs there: the action,
the observation or the belief (beyond the vectors' tolerance). The harness reports it for a failing
``replay_mission`` case; the generator uses it to describe a case that depends on a tie.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["departure"]


def _close(expected: Any, actual: Any, rtol: float, atol: float) -> bool:
    if isinstance(expected, bool) or isinstance(actual, bool):
        return expected is actual
    if isinstance(expected, (int, float)) and isinstance(actual, (int, float)):
        return math.isfinite(actual) and abs(actual - expected) <= atol + rtol * abs(expected)
    return bool(expected == actual)


def _belief_differs(expected: Sequence[Any], actual: Any, rtol: float, atol: float) -> bool:
    if not isinstance(actual, Sequence) or len(actual) != len(expected):
        return True
    return not all(_close(e, a, rtol, atol) for e, a in zip(expected, actual, strict=True))


def _step_departure(t: int, want: Mapping[str, Any], got: Any, rtol: float, atol: float) -> str | None:
    where = f"step {t + 1} (trace[{t}])"
    if not isinstance(got, Mapping):
        return f"{where}: expected a mapping with actions, observations and beliefs, got {got!r}"
    for field, what in (("actions", "action"), ("observations", "observation")):
        expected, actual = list(want.get(field, ())), got.get(field)
        if not isinstance(actual, Sequence) or len(actual) != len(expected):
            return f"{where}: expected {len(expected)} {field}, got {actual!r}"
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            if e != a or isinstance(a, bool):
                return f"{where}, agent {i}: expected {what} {e}, got {a!r}"
    if "beliefs" in want:
        expected_rows, actual_rows = want["beliefs"], got.get("beliefs")
        if not isinstance(actual_rows, Sequence) or len(actual_rows) != len(expected_rows):
            return f"{where}: expected {len(expected_rows)} beliefs, got {actual_rows!r}"
        for i, (e, a) in enumerate(zip(expected_rows, actual_rows, strict=True)):
            if _belief_differs(e, a, rtol, atol):
                return f"{where}, agent {i}: expected belief {list(e)}, got {a!r}"
    return None


def departure(
    expected: Mapping[str, Any], actual: Any, rtol: float = 1e-9, atol: float = 1e-12
) -> str | None:
    """The first difference between an expected ``replay_mission`` output and an actual one, as one
    line naming the step and agent (``None`` when the traces and outcomes agree)."""
    if not isinstance(actual, Mapping):
        return f"expected a mission outcome (a mapping), got {actual!r}"
    want_trace, got_trace = list(expected.get("trace", ())), actual.get("trace")
    if not isinstance(got_trace, Sequence) or isinstance(got_trace, (str, bytes)):
        return f"expected a trace of {len(want_trace)} steps, got {got_trace!r}"
    for t, (want, got) in enumerate(zip(want_trace, got_trace, strict=False)):
        problem = _step_departure(t, want, got, rtol, atol)
        if problem is not None:
            return problem
    if len(got_trace) != len(want_trace):
        return (
            f"the trace has {len(got_trace)} steps, expected {len(want_trace)} (the mission ends elsewhere)"
        )
    for key in ("iterations", "claimed_room", "claimant", "success"):
        if key in expected and (
            actual.get(key) != expected[key]
            or isinstance(actual.get(key), bool) is not isinstance(expected[key], bool)
        ):
            return f"the traces agree but {key} is {actual.get(key)!r}, expected {expected[key]!r}"
    return None
