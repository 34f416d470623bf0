"""Progress of a long command on stderr: a tqdm bar on a terminal, plain lines in a log (the command line's).

Below every command module (:mod:`refimpl.cli`, :mod:`refimpl.sensitivity.command`), so none imports
another for it.
"""

from __future__ import annotations

import contextlib
import sys
from types import SimpleNamespace
from typing import Any

__all__ = ["progress_bar"]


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
    """Progress as plain lines on stderr, one each time another tenth of the work is done, for logs:
    ``Table I: 2 of 11 rows done (18 %)``."""

    def __init__(self, total: int, description: str, unit: str) -> None:
        self.total, self.description, self.unit = total, description, unit
        self.n, self._tenths = 0, 0

    def update(self, n: int = 1) -> None:
        self.n += n
        tenths = 10 * min(self.n, self.total) // max(self.total, 1)
        if tenths > self._tenths:
            self._tenths = tenths
            done = min(self.n, self.total)
            share = 100 * done // max(self.total, 1)
            print(
                f"{self.description}: {done:,} of {self.total:,} {self.unit} done ({share} %)",
                file=sys.stderr,
            )
