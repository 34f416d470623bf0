"""One call's outcome as plain data: what the adapter returned or raised, or why it gave no outcome.

Made by :func:`.worker.call` in the adapter's own process, by :func:`.stdio.answer_outcome` from an
answer line, and by :mod:`.processes` for a case that timed out, died or garbled its answer; judged by
:func:`.judging.judge`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["Kind", "Opaque", "Outcome"]

Kind = Literal["output", "raised", "missing", "timeout", "died", "garbled"]


@dataclass(frozen=True)
class Opaque:
    """A returned value that is not plain data (or could not be sent back), shown by its ``repr``."""

    text: str

    def __repr__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Outcome:
    """What one call did: ``output`` (``value``), ``raised`` (``types``, ``message``), or no outcome.

    ``types`` are the names of the raised exception's class and its bases, most derived first, and
    ``partial`` the steps of a replay done before it (its ``trace`` attribute, if a list); ``missing``,
    ``timeout``, ``died`` and ``garbled`` (an answer outside the protocol) say in ``message`` why the
    call has no outcome.
    """

    kind: Kind
    value: Any = None
    types: tuple[str, ...] = ()
    message: str = ""
    partial: Any = None

    @property
    def exception(self) -> str:
        """``"Type: message"`` of a raised exception."""
        return f"{self.types[0]}: {self.message}" if self.types else self.message
