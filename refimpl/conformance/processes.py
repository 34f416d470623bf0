"""The processes the harness drives: an adapter run as a command (:class:`CommandProcess`, speaking the
stdio protocol of :mod:`.stdio`), and ``re.search`` of a case's ``match`` (:class:`Matcher`, since a
pattern may backtrack for ever). Each is a child in a process group of its own, read and written through
non-blocking pipes, every read and write bounded by a deadline (A-131), and killed whole, grandchildren
too, when it runs over, garbles its answer or the run ends (POSIX).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from typing import Any

from .outcome import Outcome
from .stdio import (
    MAX_LINE,
    Command,
    FactoryError,
    ProtocolError,
    answer_outcome,
    decode,
    hello_functions,
    request_line,
)
from .vector_schema import one_line

__all__ = ["STARTUP_TIMEOUT", "STDERR_TAIL", "CommandProcess", "Matcher"]

STDERR_TAIL = 8192
"""Bytes of an adapter's stderr kept (its last ones); the rest is read and dropped."""
STARTUP_TIMEOUT = 60.0
"""Seconds an adapter may take to start and say hello, whatever the per-case limit."""
_CHUNK = 65536


class _TimedOutError(Exception):
    pass


class _ClosedError(Exception):
    def __init__(self, partial: int) -> None:
        super().__init__(partial)
        self.partial = partial


class _TooLongError(Exception):
    pass


class _Tail:
    """Drains a stream in a thread, keeping its last ``STDERR_TAIL`` bytes."""

    def __init__(self, stream: Any) -> None:
        self.data, self.total = b"", 0
        self._thread = threading.Thread(target=self._drain, args=(stream,), daemon=True)
        self._thread.start()

    def _drain(self, stream: Any) -> None:
        with contextlib.suppress(OSError, ValueError):
            while chunk := stream.read1(_CHUNK) if hasattr(stream, "read1") else stream.read(_CHUNK):
                self.total += len(chunk)
                self.data = (self.data + chunk)[-STDERR_TAIL:]

    def join(self) -> None:
        self._thread.join(2)

    def last_line(self) -> str:
        lines = self.data.decode("utf-8", "replace").strip().splitlines()
        return one_line(lines[-1], 300) if lines else ""


def _remaining(deadline: float | None) -> float | None:
    return None if deadline is None else deadline - time.monotonic()


def _wait(poller: select.poll, deadline: float | None) -> None:
    """Wait until ``poller`` is ready; :class:`_TimedOutError` once ``deadline`` has passed."""
    left = _remaining(deadline)
    if (left is not None and left <= 0) or not poller.poll(_poll_ms(deadline)):
        raise _TimedOutError


def _poll_ms(deadline: float | None) -> int | None:
    left = _remaining(deadline)
    return None if left is None else max(0, math.ceil(left * 1000))


class _Pipe:
    """Lines out of a child's stdout, and bytes into its stdin, each bounded by a deadline."""

    def __init__(self, stdin: Any, stdout: Any) -> None:
        self.inp, self.out = stdin.fileno(), stdout.fileno()
        os.set_blocking(self.inp, False)
        os.set_blocking(self.out, False)
        self.buffer, self.scanned = bytearray(), 0

    def write(self, data: bytes, deadline: float | None) -> None:
        view = memoryview(data)
        poller = select.poll()
        poller.register(self.inp, select.POLLOUT)
        while view:
            _wait(poller, deadline)
            try:
                written = os.write(self.inp, view[:_CHUNK])
            except BlockingIOError:
                continue
            view = view[written:]

    def readline(self, deadline: float | None, limit: int = MAX_LINE) -> bytes:
        poller = select.poll()
        poller.register(self.out, select.POLLIN)
        while True:
            end = self.buffer.find(b"\n", self.scanned)
            if end >= 0:
                line = bytes(self.buffer[:end])
                del self.buffer[: end + 1]
                self.scanned = 0
                return line
            self.scanned = len(self.buffer)
            if len(self.buffer) > limit:
                raise _TooLongError
            _wait(poller, deadline)
            try:
                chunk = os.read(self.out, _CHUNK)
            except BlockingIOError:
                continue
            if not chunk:
                raise _ClosedError(len(self.buffer))
            self.buffer += chunk


class _Child:
    """A command in a process group of its own, with pipes on its stdin, stdout and stderr."""

    def __init__(self, argv: Sequence[str], env: Mapping[str, str] | None = None) -> None:
        self.process = subprocess.Popen(
            list(argv),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            env=None if env is None else dict(env),
        )
        self.pipe = _Pipe(self.process.stdin, self.process.stdout)
        self.stderr = _Tail(self.process.stderr)

    def kill(self) -> None:
        """Kill the whole process group (grandchildren too) and reap the command."""
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait()
        self.stderr.join()
        for stream in (self.process.stdin, self.process.stdout, self.process.stderr):
            with contextlib.suppress(OSError):
                stream.close()  # type: ignore[union-attr]

    def close(self) -> None:
        """Close its stdin (the end of the run), give it a moment to leave, then kill what is left."""
        with contextlib.suppress(OSError):
            self.process.stdin.close()  # type: ignore[union-attr]
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(2)
        self.kill()

    def ended(self) -> str:
        """Why the command's stdout closed: its exit code and its last line on stderr."""
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(5)
        self.stderr.join()
        said = self.stderr.last_line()
        return f"exit code {self.process.returncode}" + (f"; its last line on stderr: {said}" if said else "")


class CommandProcess:
    """An adapter run as a command that speaks the stdio protocol, each case within ``timeout`` seconds.

    ``timeout`` (``None``: no limit) bounds each case; starting and the hello get at least
    :data:`STARTUP_TIMEOUT`. A case that runs over, or an answer that breaks the protocol, kills the
    process group; the next case starts the command again. Use as a context manager, or call
    :meth:`close`.
    """

    def __init__(self, command: Command, timeout: float | None) -> None:
        self.command, self.timeout = command, timeout
        self.methods: tuple[str, ...] = ()
        self._child: _Child | None = None

    def __enter__(self) -> CommandProcess:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def stderr_bytes(self) -> int:
        """Bytes the current process wrote to stderr (kept: the last :data:`STDERR_TAIL`)."""
        return 0 if self._child is None else self._child.stderr.total

    def start(self) -> None:
        """Start the command and read its hello; :class:`FactoryError` if that fails."""
        name = self.command.name
        try:
            child = _Child(self.command.argv, self.command.environment())
        except OSError as exc:
            raise FactoryError(
                f"the adapter command {name!r} cannot be started ({exc.strerror or exc})"
            ) from None
        self._child = child
        limit = None if self.timeout is None else max(self.timeout, STARTUP_TIMEOUT)
        deadline = None if limit is None else time.monotonic() + limit
        try:
            hello = decode(child.pipe.readline(deadline))
        except _TimedOutError:
            self.kill()
            raise FactoryError(f"the adapter {name!r} did not say hello within {limit:g} s") from None
        except _ClosedError:
            why = child.ended()
            self.kill()
            raise FactoryError(f"the adapter {name!r} ended before its hello ({why})") from None
        except (_TooLongError, ProtocolError) as exc:
            self.kill()
            raise FactoryError(f"the adapter {name!r}'s hello {exc or 'is too long'}") from None
        try:
            self.methods = hello_functions(hello)
        except FactoryError:
            self.kill()
            raise
        except ProtocolError as exc:
            self.kill()
            raise FactoryError(f"the adapter {name!r}: {exc}") from None

    def call(
        self, function: str, inputs: Mapping[str, Any], case_id: str = "", deadline: float | None = None
    ) -> Any:
        """The :class:`.outcome.Outcome` of one case (``timeout``, ``died`` or ``garbled`` if so)."""
        if self._child is None:
            try:
                self.start()
            except FactoryError as exc:
                return Outcome("died", message=f"the adapter could not be started again: {exc}")
        if function not in self.methods:
            return Outcome("missing", message=f"the adapter has no method {function!r}")
        child = self._child
        assert child is not None
        if deadline is None and self.timeout is not None:
            deadline = time.monotonic() + self.timeout
        line = b""
        try:
            child.pipe.write(request_line(function, inputs, case_id), deadline)
            line = child.pipe.readline(deadline)
            return answer_outcome(decode(line))
        except _TimedOutError:
            self.kill()
            limit = "the time limit" if self.timeout is None else f"{self.timeout:g} s"
            return Outcome("timeout", message=f"timed out after {limit} (the worker was stopped)")
        except (BrokenPipeError, ConnectionResetError, _ClosedError) as exc:
            partial = (
                f" after {exc.partial} bytes of an answer"
                if isinstance(exc, _ClosedError) and exc.partial
                else ""
            )
            why = child.ended()
            self.kill()
            return Outcome("died", message=f"the adapter's process ended{partial} ({why})")
        except _TooLongError:
            self.kill()
            return Outcome("garbled", message=f"the adapter's answer is longer than {MAX_LINE} bytes")
        except ProtocolError as exc:
            self.kill()
            shown = one_line(line[:200].decode("utf-8", "replace"), 200)
            return Outcome("garbled", message=f"the adapter's answer {exc}: {shown}")

    def kill(self) -> None:
        """Stop the adapter's process group at once (the next :meth:`call` starts it again)."""
        if self._child is not None:
            self._child.kill()
        self._child = None

    def close(self) -> None:
        """End the run: close the adapter's stdin, and kill its process group if it does not leave."""
        if self._child is not None:
            self._child.close()
        self._child = None


_MATCH_SERVER = """\
import json, re, sys
for line in sys.stdin:
    pattern, text = json.loads(line)
    sys.stdout.write(("1" if re.search(pattern, text) else "0") + "\\n")
    sys.stdout.flush()
"""


class Matcher:
    """``re.search`` in a process of its own, stopped at a deadline (a pattern may backtrack for ever)."""

    def __init__(self) -> None:
        self._child: _Child | None = None

    def search(self, pattern: str, text: str, deadline: float | None) -> bool | None:
        """Whether ``pattern`` matches in ``text``; ``None`` when the deadline came first."""
        if self._child is None:
            self._child = _Child([sys.executable, "-I", "-c", _MATCH_SERVER])
        line = (json.dumps([pattern, text]) + "\n").encode("utf-8")
        try:
            self._child.pipe.write(line, deadline)
            return self._child.pipe.readline(deadline, limit=16) == b"1"
        except (_TimedOutError, _ClosedError, _TooLongError, OSError):
            self.close()
            return None

    def close(self) -> None:
        if self._child is not None:
            self._child.kill()
        self._child = None
