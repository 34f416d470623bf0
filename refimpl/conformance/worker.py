"""Calling an adapter: one method, whatever it does, as an :class:`.outcome.Outcome`.

:func:`call` runs one method and turns whatever happens into an :class:`.outcome.Outcome`: a return value (as
JSON data: it is written as JSON text and read back, so only builtins remain), a raised exception (any
``BaseException``: ``SystemExit`` and ``KeyboardInterrupt`` too), or a missing method. A Python adapter
named ``"module:factory"`` runs it in a process of its own (:mod:`.serve`), which the harness drives over
the stdio protocol (:mod:`.stdio`) and can kill at a case's time limit: a thread could only be
abandoned, never stopped (A-131), and nothing but text crosses back.
"""

from __future__ import annotations

import contextlib
import copy
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from .outcome import Opaque, Outcome
from .vector_schema import one_line

__all__ = ["call", "data", "plain", "public_methods", "raised"]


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
    names = tuple(one_line(cls.__name__, 100) for cls in type(exc).__mro__ if cls is not object)
    trace = getattr(exc, "trace", None)
    partial = data(trace) if isinstance(trace, list) else None
    return Outcome("raised", types=names, message=one_line(str(exc)), partial=partial)


def data(value: Any) -> Any:
    """``value`` (see :func:`plain`) written as JSON and read back: builtins only, whatever it was.

    An int subclass whose ``__eq__`` lies becomes the int it holds; what JSON cannot hold raises.
    """
    return json.loads(json.dumps(plain(value), allow_nan=True))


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
        return Outcome("output", data(value))
    except BaseException as exc:  # a self-referential, hostile or non-JSON value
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
