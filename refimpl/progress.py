"""Progress of a long command on stderr: a tqdm bar on a terminal, plain lines in a log (the command line's).

Below every command module (:mod:`refimpl.cli`, :mod:`refimpl.sensitivity.command`), so none imports
another for it.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

__all__ = ["HEARTBEAT_SECONDS", "progress_bar"]

HEARTBEAT_SECONDS = 600.0
"""In a log, the longest silence while the work advances: an hours-long training (the companion's)
still says every 10 minutes how far it is, between its tenths."""


def progress_bar(total: int, description: str, unit: str = "row") -> Any:
    """A progress bar on stderr: tqdm's when stderr is a terminal and the ``progress`` extra is installed;
    plain lines (no carriage returns) when stderr is not a terminal (a log); else a silent stand-in."""
    if not sys.stderr.isatty():
        return contextlib.nullcontext(_PlainProgress(total, description, unit))
    try:
        from tqdm import tqdm
    except ImportError:
        return contextlib.nullcontext(SimpleNamespace(n=0, update=lambda n=1: None))
    return tqdm(total=total, desc=description, unit=unit, file=sys.stderr, leave=False)


class _PlainProgress:
    """Progress as plain lines on stderr, for logs: one each time another tenth of the work is done, and
    one whenever :data:`HEARTBEAT_SECONDS` passed since the last while the work advanced:
    ``Table I: 2 of 11 rows done (18 %)``."""

    def __init__(
        self, total: int, description: str, unit: str, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.total, self.description, self.unit = total, description, unit
        self.n, self._tenths, self._clock = 0, 0, clock
        self._said, self._said_at = 0, clock()

    def update(self, n: int = 1) -> None:
        self.n += n
        done = min(self.n, self.total)
        tenths = 10 * done // max(self.total, 1)
        now = self._clock()
        if tenths > self._tenths or (done > self._said and now - self._said_at >= HEARTBEAT_SECONDS):
            self._tenths, self._said, self._said_at = max(tenths, self._tenths), done, now
            share = 100 * done // max(self.total, 1)
            print(
                f"{self.description}: {done:,} of {self.total:,} {self.unit} done ({share} %)",
                file=sys.stderr,
            )
