"""Calling an adapter: one call's outcome as plain data, here or in a worker process with a time limit.

:func:`call` runs one method and turns whatever happens into an :class:`Outcome`: a return value (as
plain data), a raised exception (any ``BaseException``: ``SystemExit`` and ``KeyboardInterrupt`` too),
or a missing method. :class:`AdapterProcess` does the same in a separate process built from the
adapter's ``"module:factory"`` name, so that a case which hangs is ended at its time limit by killing
that process (the factory is called again for the next case), and a method that calls ``os._exit`` or
crashes the interpreter ends the worker, not the run. A thread could only be abandoned, never stopped:
it would keep the adapter's state and a share of the CPU for the rest of the run (A-131).
"""

from __future__ import annotations

import contextlib
import copy
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .adapter import adapter_factory
from .vector_schema import one_line

__all__ = [
    "AdapterProcess",
    "FactoryError",
    "Opaque",
    "Outcome",
    "call",
    "one_line",
    "plain",
    "public_methods",
]

STARTUP_TIMEOUT = 60.0
"""Seconds the worker may take to start and build the adapter, whatever the per-case limit."""
Kind = Literal["output", "raised", "missing", "timeout", "died"]


@dataclass(frozen=True)
class Opaque:
    """A returned value that is not plain data (or could not be sent back), shown by its ``repr``."""

    text: str

    def __repr__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Outcome:
    """What one call did: ``output`` (``value``), ``raised`` (``types``, ``message``), or no outcome.

    ``types`` are the names of the raised exception's class and its bases, most derived first;
    ``missing``, ``timeout`` and ``died`` say in ``message`` why the call has no outcome.
    """

    kind: Kind
    value: Any = None
    types: tuple[str, ...] = ()
    message: str = ""

    @property
    def exception(self) -> str:
        """``"Type: message"`` of a raised exception."""
        return f"{self.types[0]}: {self.message}" if self.types else self.message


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


def raised(exc: BaseException) -> Outcome:
    """The outcome of a call that raised ``exc``."""
    names = tuple(cls.__name__ for cls in type(exc).__mro__ if cls is not object)
    return Outcome("raised", types=names, message=one_line(str(exc)))


def call(adapter: object, function: str, inputs: Mapping[str, Any], *, catch_interrupt: bool) -> Outcome:
    """Call ``adapter.function(**inputs)`` on a copy of the inputs and describe what happened.

    Every exception is the call's outcome; ``KeyboardInterrupt`` too when ``catch_interrupt`` (in a
    worker process, which ignores Ctrl-C, it can only come from the adapter), else it stops the run.
    """
    try:
        method = getattr(adapter, function, None)
    except Exception as exc:  # a property that raises
        return raised(exc)
    if not callable(method):
        return Outcome("missing", message=f"the adapter has no method {function!r}")
    try:
        value = method(**copy.deepcopy(dict(inputs)))
    except KeyboardInterrupt as exc:
        if not catch_interrupt:
            raise
        return raised(exc)
    except BaseException as exc:  # SystemExit, GeneratorExit, ...: the case fails naming it
        return raised(exc)
    try:
        return Outcome("output", plain(value))
    except BaseException as exc:  # a self-referential or hostile container
        return Outcome(
            "output", Opaque(f"<a {type(value).__name__} that is not plain data: {one_line(repr(exc))}>")
        )


def public_methods(adapter: object) -> tuple[str, ...]:
    """The adapter's public callable attributes, sorted."""
    names = []
    for name in dir(adapter):
        if name.startswith("_"):
            continue
        with contextlib.suppress(Exception):
            if callable(getattr(adapter, name)):
                names.append(name)
    return tuple(sorted(names))


class FactoryError(RuntimeError):
    """The adapter could not be built: its module, its factory, or the factory's call failed."""


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:  # the run ended without closing us (killed): leave too
            os._exit(3)


def _serve(spec: str, connection: Any, parent: int) -> None:
    """The worker process: build the adapter, report its methods, then answer one call at a time."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the run, which then ends this process
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    try:
        factory = adapter_factory(spec)
    except BaseException as exc:
        connection.send(("failed", one_line(str(exc))))
        return
    try:
        adapter = factory()
    except BaseException as exc:
        connection.send(("failed", f"the adapter factory {spec!r} raised {raised(exc).exception}"))
        return
    connection.send(("ready", public_methods(adapter)))
    while True:
        try:
            request = connection.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        outcome = call(adapter, *request, catch_interrupt=True)
        try:
            connection.send(outcome)
        except Exception as exc:  # an output that cannot be pickled
            text = f"<a {type(outcome.value).__name__} that cannot be sent back: {one_line(str(exc))}>"
            connection.send(Outcome("output", Opaque(text)))


class AdapterProcess:
    """An adapter built by its factory in a worker process (spawned), called with a time limit.

    ``timeout`` (seconds, ``None`` for none) bounds each call, and starting the worker with its factory
    gets at least ``STARTUP_TIMEOUT`` (a new interpreter importing numpy can take seconds on a busy
    machine). A call that runs over kills the process; the next call starts a new one. Use as a context
    manager, or call :meth:`close`.
    """

    def __init__(self, spec: str, timeout: float | None) -> None:
        self.spec, self.timeout = spec, timeout
        self.methods: tuple[str, ...] = ()
        self._process: Any = None
        self._connection: Any = None

    def __enter__(self) -> AdapterProcess:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the worker and build the adapter; :class:`FactoryError` if that fails."""
        context = multiprocessing.get_context("spawn")
        here, there = context.Pipe()
        process = context.Process(
            target=_serve, args=(self.spec, there, os.getpid()), name="refimpl-adapter", daemon=True
        )
        process.start()
        there.close()
        self._process, self._connection = process, here
        limit = None if self.timeout is None else max(self.timeout, STARTUP_TIMEOUT)
        answer = self._receive(limit)
        if isinstance(answer, Outcome):
            self.kill()
            if answer.kind == "timeout":
                raise FactoryError(f"the adapter factory {self.spec!r} did not return within {limit:g} s")
            raise FactoryError(f"the adapter factory {self.spec!r} failed: {answer.message}")
        kind, payload = answer
        if kind != "ready":
            self.kill()
            raise FactoryError(payload)
        self.methods = payload

    def call(self, function: str, inputs: Mapping[str, Any]) -> Outcome:
        """The outcome of ``adapter.function(**inputs)`` in the worker (``timeout`` or ``died`` if so)."""
        if self._process is None:
            try:
                self.start()
            except FactoryError as exc:
                return Outcome("died", message=f"the adapter could not be built again: {exc}")
        try:
            self._connection.send((function, dict(inputs)))
        except (OSError, ValueError) as exc:
            self.kill()
            return Outcome("died", message=f"the adapter's process could not be reached ({exc})")
        answer = self._receive(self.timeout)
        if isinstance(answer, Outcome) and answer.kind in ("timeout", "died"):
            self.kill()
            return answer
        return answer

    def _receive(self, limit: float | None) -> Any:
        if not self._connection.poll(limit):
            return Outcome("timeout", message=f"timed out after {limit:g} s (the worker was stopped)")
        try:
            return self._connection.recv()
        except (EOFError, OSError):
            self._process.join(5)
            code = self._process.exitcode
            return Outcome("died", message=f"the adapter's process ended (exit code {code})")

    def kill(self) -> None:
        """Stop the worker at once (the next :meth:`call` starts another)."""
        if self._process is not None:
            self._process.kill()
            self._process.join(5)
            self._connection.close()
        self._process = self._connection = None

    def close(self) -> None:
        """Ask the worker to leave, and stop it if it does not."""
        if self._process is None:
            return
        with contextlib.suppress(OSError, ValueError):
            self._connection.send(None)
        self._process.join(2)
        self.kill()
