"""The harness: run an adapter on the vectors, compare, and report pass / fail / skip per case.

A case passes when the adapter's outcome matches the case's expected outcome or, for an ``acceptable``
case, one of its alternatives. Outputs match by :func:`compare` (floats within the file's tolerances,
everything else exactly). An expected error matches when the adapter raises that type (or a subclass)
with a message naming the argument; with ``strict_messages`` the message must also match the case's
pattern (refimpl's own wording: used when refimpl itself runs through the harness).
"""

from __future__ import annotations

import copy
import fnmatch
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._validation import fail
from .vectors import VECTORS_DIR, Case

__all__ = [
    "REPORT_SCHEMA",
    "STATUSES",
    "Report",
    "Result",
    "compare",
    "failure_text",
    "names_argument",
    "plain",
    "read_patterns",
    "reproduction",
    "run_case",
    "run_cases",
    "selected",
]

REPORT_SCHEMA = "refimpl-conformance-report/1"
Status = Literal["pass", "fail", "skip", "xfail", "xpass"]
STATUSES: tuple[Status, ...] = ("pass", "fail", "skip", "xfail", "xpass")
_SHORT_CALL = 300  # longest inputs printed inline in a reproduction; longer ones are loaded from the file


@dataclass(frozen=True)
class Result:
    """The status of one case and, unless it passed cleanly, why."""

    case: Case
    status: Status
    message: str = ""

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
    """The results of one run, in case order."""

    adapter: str
    strict_messages: bool
    results: tuple[Result, ...]
    summary: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        counts = {status: 0 for status in STATUSES}
        for result in self.results:
            counts[result.status] += 1
        object.__setattr__(self, "summary", counts)

    @property
    def ok(self) -> bool:
        """True when no case failed."""
        return self.summary["fail"] == 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": REPORT_SCHEMA,
            "adapter": self.adapter,
            "strict_messages": self.strict_messages,
            "summary": self.summary,
            "cases": [result.to_dict() for result in self.results],
        }


def plain(value: Any) -> Any:
    """An adapter's return value as JSON-like data: numpy arrays and scalars, tuples and ranges converted."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, range)):
        return [plain(item) for item in value]
    return value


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


def _error_problem(error: Mapping[str, str], exc: BaseException, strict: bool) -> str | None:
    wanted = f"{error['type']} naming {error['argument']!r}"
    message = str(exc)
    got = f"{type(exc).__name__}: {message}"
    if error["type"] not in {cls.__name__ for cls in type(exc).__mro__}:
        return f"expected {wanted}, got {got}"
    if not names_argument(message, error["argument"]):
        return f"expected {wanted}, got a message that does not name it: {got}"
    if strict and re.search(error["match"], message) is None:
        return f"expected {wanted} matching {error['match']!r}, got {got}"
    return None


def _problem(
    outcome: Mapping[str, Any], raised: BaseException | None, output: Any, case: Case, strict: bool
) -> str | None:
    """None when the adapter's result fits ``outcome`` (``{"output": ...}`` or ``{"error": ...}``)."""
    if "error" in outcome:
        if raised is None:
            error = outcome["error"]
            return f"expected {error['type']} naming {error['argument']!r}, got the output {_show(output)}"
        return _error_problem(outcome["error"], raised, strict)
    if raised is not None:
        return f"expected an output, the adapter raised {type(raised).__name__}: {raised}"
    return compare(outcome["output"], output, case.rtol, case.atol)


def run_case(adapter: object, case: Case, *, strict_messages: bool = False) -> Result:
    """Call the adapter's method for ``case`` on a copy of its inputs and judge the outcome.

    A missing method or ``NotImplementedError`` skips the case; any other exception is its outcome.
    """
    method = getattr(adapter, case.function, None)
    if not callable(method):
        return Result(case, "skip", f"the adapter has no method {case.function!r}")
    raised: BaseException | None = None
    output: Any = None
    try:
        output = plain(method(**copy.deepcopy(case.inputs)))
    except NotImplementedError as exc:
        return Result(case, "skip", f"NotImplementedError: {exc}")
    except Exception as exc:  # the adapter's error is what the case judges
        raised = exc
    outcomes = [case.expected, *case.alternatives]
    problems = [_problem(outcome, raised, output, case, strict_messages) for outcome in outcomes]
    if problems[0] is None:
        return Result(case, "pass")
    if None in problems:
        return Result(case, "pass", f"matched acceptable alternative {problems.index(None) - 1}")
    extra = " (no acceptable alternative matched either)" if len(outcomes) > 1 else ""
    return Result(case, "fail", problems[0] + extra)


def read_patterns(path: str | Path | None) -> tuple[str, ...]:
    """Patterns of a skip or xfail file: one per line, ``#`` starts a comment, blank lines ignored.

    A pattern is a case id with shell wildcards (``replay_mission/*``) or ``flag:NAME`` (every case
    carrying that flag). ``None`` gives no patterns.
    """
    if path is None:
        return ()
    if not isinstance(path, (str, Path)):
        fail("path", path, "must be a str, a pathlib.Path or None", TypeError)
    lines = Path(path).read_text(encoding="utf-8").splitlines()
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


def run_cases(
    adapter: object,
    cases: Sequence[Case],
    *,
    adapter_name: str | None = None,
    skip: Iterable[str] = (),
    xfail: Iterable[str] = (),
    strict_messages: bool = False,
) -> Report:
    """Run every case; ``skip`` and ``xfail`` are patterns (see :func:`read_patterns`).

    A case selected by ``skip`` is not run. A failing case selected by ``xfail`` becomes ``xfail`` and
    a passing one ``xpass``; neither counts as a failure.
    """
    skip, xfail = tuple(skip), tuple(xfail)
    name = adapter_name or f"{type(adapter).__module__}:{type(adapter).__qualname__}"
    results = []
    for case in cases:
        if selected(case, skip):
            results.append(Result(case, "skip", "listed in the skip patterns"))
            continue
        result = run_case(adapter, case, strict_messages=strict_messages)
        if selected(case, xfail) and result.status in ("pass", "fail"):
            result = Result(case, "xfail" if result.status == "fail" else "xpass", result.message)
        results.append(result)
    return Report(name, strict_messages, tuple(results))


def _literal(value: Any) -> str:
    """Python source for a JSON value, strings in double quotes (safe inside a single-quoted shell word)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_literal(item) for item in value) + "]"
    return repr(value)


def reproduction(case: Case, adapter_name: str, directory: str | None = None) -> str:
    """A shell command that calls the adapter on the case's inputs and prints what it returns."""
    arguments = ", ".join(f"{key}={_literal(value)}" for key, value in case.inputs.items())
    load = "from refimpl.conformance.adapter import load_adapter"
    load += f"; adapter = load_adapter({json.dumps(adapter_name)})"
    if len(arguments) <= _SHORT_CALL and "'" not in arguments:
        call = f"adapter.{case.function}({arguments})"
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
        call = f"adapter.{case.function}(**case.inputs)"
    return f"python -c '{load}; print({call})'"


def failure_text(result: Result, adapter_name: str, directory: str | None = None) -> str:
    """The report of a failed case: id, equation, file, comment, the mismatch and a reproduction."""
    case = result.case
    return (
        f"FAIL {case.id} [{case.equation}] ({case.file})\n"
        f"  case: {case.comment}\n"
        f"  {result.message}\n"
        f"  reproduce: {reproduction(case, adapter_name, directory)}"
    )
