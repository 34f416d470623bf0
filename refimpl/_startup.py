"""Imported first by the package: when this process is the ``refimpl`` command (the console script,
``python -m refimpl`` or ``python -m refimpl.cli``), a signal during its start-up is one line; when it is a
worker process the command spawned (a Dask worker), Ctrl-C is ignored from its start, as the command
stops its workers itself (A-262). Imported as a library, it does nothing."""

import signal
import sys
import threading
from pathlib import Path

from .interrupts import exit_on_signals


def _names_the_command(word: str) -> bool:
    path = Path(word)
    return path.name == "refimpl" or (
        path.parent.name == "refimpl" and path.name in ("cli.py", "__main__.py")
    )


def _role() -> str:
    """``"command"``, ``"worker"`` (spawned by the command: its ``sys.argv`` inherited, its own command
    line ``python -c "from multiprocessing.spawn import …"``) or ``"library"``."""
    line = list(getattr(sys, "orig_argv", []))
    if "-m" in line[1:]:
        module = line[line.index("-m") + 1 : line.index("-m") + 2]
        return "command" if module in (["refimpl"], ["refimpl.cli"]) else "library"
    if any(_names_the_command(word) for word in line[:2]):
        return "command"
    spawned = "-c" in line and any("multiprocessing.spawn" in word for word in line)
    return "worker" if spawned and sys.argv and _names_the_command(sys.argv[0]) else "library"


if threading.current_thread() is threading.main_thread():
    if (_ROLE := _role()) == "command":
        exit_on_signals()
    elif _ROLE == "worker":
        signal.signal(signal.SIGINT, signal.SIG_IGN)
