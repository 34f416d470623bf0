"""Ctrl-C and SIGTERM held back while a few system calls must all happen (a swap of folders, the stop of
a pool's workers), and ended in one line while the command line starts."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

__all__ = ["blocked", "catch", "exit_on_signals", "signals_deferred"]


def catch(number: int, handler: Callable[[int, FrameType | None], Any]) -> Any:
    """Give the signal ``number`` to ``handler`` and return the handling before, unless the process was
    started with the signal ignored: then it stays ignored (A-154). A shell without job control starts a
    background job with Ctrl-C ignored: the terminal's Ctrl-C is not meant for it."""
    before = signal.getsignal(number)
    if before != signal.SIG_IGN:
        signal.signal(number, handler)
    return before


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


@contextlib.contextmanager
def blocked(*numbers: int) -> Iterator[None]:
    """Block the signals ``numbers`` in this thread for the block's duration: they stay pending and
    arrive when it ends. A process or thread started inside inherits the block (a process even across
    ``exec``), so it cannot meet the signal before it has set its own handling up (A-262)."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not on the platforms CI runs
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, numbers)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def exit_on_signals() -> None:
    """While the command line starts (its imports, its arguments), Ctrl-C or SIGTERM end the process at
    once with one line, exit 130 or 143: nothing is written or started yet (A-262). The command's own
    run then takes the signals over (:func:`refimpl.cli_safety.guarded`)."""
    if threading.current_thread() is threading.main_thread():
        catch(signal.SIGINT, _exit_now)
        catch(signal.SIGTERM, _exit_now)


def _exit_now(number: int, frame: object) -> None:
    word, status = ("interrupted", 130) if number == signal.SIGINT else ("terminated", 143)
    with contextlib.suppress(OSError):
        sys.stdout.flush()
    os.write(2, f"refimpl: {word}\n".encode())
    os._exit(status)
