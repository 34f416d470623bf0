"""Ctrl-C and SIGTERM held back while a few system calls must all happen (a swap of folders, the stop of
a pool's workers)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["signals_deferred"]


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM back while a few system calls must all happen; each arrives right after,
    to the handler that was in place (main thread only: other threads cannot take signals in Python)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    wanted = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda number, frame: caught.append(number)) for s in wanted}
    try:
        yield
    finally:
        for wanted_signal, handler in previous.items():
            signal.signal(wanted_signal, handler)
        for number in caught:
            handler = previous[signal.Signals(number)]
            if callable(handler):
                handler(number, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(number)
