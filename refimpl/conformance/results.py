"""A run's results: the status of each case (pass, fail, skip, xfail, xpass) and the report they make,
as the JSON report ``refimpl conformance --report`` writes (schema :data:`REPORT_SCHEMA`)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

from .vectors import Case

__all__ = ["REPORT_SCHEMA", "STATUSES", "Report", "Result", "Status", "summarise"]

REPORT_SCHEMA = "refimpl-conformance-report/2"
Status = Literal["pass", "fail", "skip", "xfail", "xpass"]
STATUSES: tuple[Status, ...] = ("pass", "fail", "skip", "xfail", "xpass")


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
        return extra | {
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
