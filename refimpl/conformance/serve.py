"""A Python adapter behind the stdio protocol: ``python -m refimpl.conformance.serve MODULE:FACTORY``.

This is how the harness runs a ``--adapter MODULE:FACTORY``: in a process of its own that builds the
adapter and answers each request line (:mod:`.stdio`) with one answer line of JSON, so a case that hangs
is stopped by killing the process and nothing but text comes back (A-131). The module is looked up as
``python -m`` looks it up: the current folder first on ``sys.path``, then the caller's ``sys.path``
(``REFIMPL_ADAPTER_PATH``, set by the harness). What the adapter prints goes to
stderr (the protocol owns stdout), and it reads nothing from stdin.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from typing import Any, BinaryIO

from .outcome import Opaque, Outcome
from .stdio import PROTOCOL
from .vector_schema import one_line
from .worker import call, public_methods, raised

__all__ = ["answer", "main"]


def answer(outcome: Outcome) -> dict[str, Any]:
    """The protocol's answer for one outcome of :func:`.worker.call`."""
    if outcome.kind == "missing":
        return {"skip": outcome.message}
    if outcome.kind == "raised":
        error: dict[str, Any] = {
            "type": outcome.types[0],
            "message": outcome.message,
            "bases": list(outcome.types[1:]),
        }
        if outcome.partial is not None:
            error["trace"] = outcome.partial
        return {"error": error}
    if isinstance(outcome.value, Opaque):
        return {"not-plain-data": repr(outcome.value)}  # not an answer: the case fails, naming it
    return {"output": outcome.value}


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:  # the run ended without closing us (killed): leave too
            os._exit(3)


def _channels() -> tuple[BinaryIO, BinaryIO]:
    """The protocol's own streams; fd 1 then points at stderr and fd 0 at /dev/null, for the adapter."""
    requests = os.fdopen(os.dup(0), "rb")
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.close(null)
    sys.stdout = sys.stderr
    return requests, answers


def _send(stream: BinaryIO, value: dict[str, Any]) -> None:
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError, RecursionError) as exc:
        text = json.dumps({"not-plain-data": f"an answer that cannot be written as JSON ({exc})"})
    stream.write(text.encode("utf-8") + b"\n")
    stream.flush()


def main(argv: list[str] | None = None) -> int:
    """Serve the adapter named by the one argument until stdin closes."""
    from .adapter import adapter_factory

    args = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the run, which then ends this process
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    requests, answers = _channels()
    if len(args) != 1:
        _send(
            answers,
            {"protocol": PROTOCOL, "error": "usage: python -m refimpl.conformance.serve MODULE:FACTORY"},
        )
        return 2
    spec = args[0]
    inherited = os.environ.get("REFIMPL_ADAPTER_PATH", "")
    sys.path.extend(entry for entry in inherited.split(os.pathsep) if entry and entry not in sys.path)
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        factory = adapter_factory(spec)
    except BaseException as exc:
        _send(answers, {"protocol": PROTOCOL, "error": one_line(str(exc))})
        return 2
    try:
        adapter = factory()
    except BaseException as exc:
        reason = f"the adapter factory {spec!r} raised {raised(exc).exception}"
        _send(answers, {"protocol": PROTOCOL, "error": reason})
        return 2
    _send(answers, {"protocol": PROTOCOL, "functions": list(public_methods(adapter))})
    for line in requests:
        request = json.loads(line)
        _send(answers, answer(call(adapter, request["function"], request["inputs"], catch_interrupt=True)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
