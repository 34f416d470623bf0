"""The stdio protocol: an adapter in any language, run as a command, answering one JSON line per case.

The harness starts the command in a process group of its own, reads one *hello* line from its stdout,
then writes one *request* line per case to its stdin and reads one *answer* line back (the spec is in
docs/conformance.md, "The stdio protocol"):

- hello: ``{"protocol": "refimpl-conformance-stdio/1", "functions": ["asrp_action", ...]}``, or
  ``{"protocol": ..., "error": "why the adapter cannot start"}``;
- request: ``{"id": case id, "function": name, "inputs": {name: value}}``;
- answer: ``{"output": value}``, ``{"error": {"type": "ValueError", "message": "..."}}`` (optionally
  ``"bases"``, the names of the type's base classes, and ``"trace"``, the steps of a replay done before
  the error) or ``{"skip": "reason"}``.

Every line is read as JSON data with duplicate keys refused, an answer within :data:`MAX_LINE` bytes,
and turned into an :class:`.outcome.Outcome`: nothing from the adapter is unpickled or imported, what
crosses the boundary is text. The processes that carry the lines, each read bounded by the case's time
limit, are :mod:`.processes`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .outcome import Outcome
from .vector_schema import one_line

__all__ = [
    "MAX_LINE",
    "PROTOCOL",
    "Command",
    "FactoryError",
    "ProtocolError",
    "answer_outcome",
    "decode",
    "hello_functions",
    "request_line",
]

PROTOCOL = "refimpl-conformance-stdio/1"
MAX_LINE = 16 * 2**20
"""Longest hello or answer line read from an adapter, in bytes (a replayed mission's is about 60 kB)."""


class FactoryError(RuntimeError):
    """The adapter could not be started: its command, its module, its factory or its hello failed."""


class ProtocolError(ValueError):
    """A line from the adapter that is not what the protocol allows there."""


@dataclass(frozen=True)
class Command:
    """An adapter run as a command: ``argv`` (a program and its arguments) and how to name it."""

    argv: tuple[str, ...]
    name: str
    python_path: tuple[str, ...] = ()
    """For :mod:`.serve`: the folders the caller imports from (``sys.path``), searched after the current
    folder (as a ``multiprocessing`` child would inherit them), in ``REFIMPL_ADAPTER_PATH``."""

    def environment(self) -> dict[str, str] | None:
        """The command's environment: the caller's, with ``REFIMPL_ADAPTER_PATH`` if ``python_path``."""
        if not self.python_path:
            return None
        folders = os.pathsep.join(entry for entry in self.python_path if entry and os.pathsep not in entry)
        return dict(os.environ) | {"REFIMPL_ADAPTER_PATH": folders}


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result = dict(pairs)
    if len(result) != len(pairs):
        seen: set[str] = set()
        key = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
        raise ProtocolError(f"the key {key!r} occurs twice in one object")
    return result


def decode(line: bytes) -> Any:
    """The JSON value of one line, as builtins only; :class:`ProtocolError` for anything else."""
    try:
        text = line.decode("utf-8")
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except UnicodeDecodeError as exc:
        raise ProtocolError(f"is not UTF-8 ({exc.reason} at byte {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise ProtocolError(f"is not one JSON value ({exc.msg} at column {exc.colno})") from None
    except ProtocolError:
        raise
    except (RecursionError, ValueError) as exc:  # nesting too deep; an integer of too many digits
        raise ProtocolError(f"cannot be read as JSON data ({type(exc).__name__})") from None


def request_line(function: str, inputs: Mapping[str, Any], case_id: str = "") -> bytes:
    """The request for one case, one line of JSON ending in a newline."""
    request = {"id": case_id, "function": function, "inputs": dict(inputs)}
    return (json.dumps(request, ensure_ascii=True, allow_nan=False) + "\n").encode("ascii")


def _names(value: Any, what: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(item, str) for item in value):
        raise ProtocolError(f"{what} must be a list of strings")
    return tuple(one_line(item, 100) for item in value)


def answer_outcome(answer: Any) -> Any:
    """The :class:`.outcome.Outcome` an answer stands for; :class:`ProtocolError` if it is no answer."""
    if not isinstance(answer, dict) or len(answer) != 1 or next(iter(answer)) not in _ANSWERS:
        keys = sorted(answer) if isinstance(answer, dict) else type(answer).__name__
        raise ProtocolError(f"must be an object with exactly one of output, error, skip (got {keys})")
    kind, value = next(iter(answer.items()))
    if kind == "output":
        return Outcome("output", value)
    if kind == "skip":
        if not isinstance(value, str):
            raise ProtocolError("skip must be a string (the reason)")
        return Outcome("missing", message=one_line(value) or "skipped by the adapter")
    if not isinstance(value, dict) or not {"type", "message"} <= set(value) <= _ERROR_KEYS:
        raise ProtocolError(f"error must be an object with type and message (and optionally {_OPTIONAL})")
    kind_name, message = value["type"], value["message"]
    if not isinstance(kind_name, str) or not kind_name or not isinstance(message, str):
        raise ProtocolError("error's type must be a non-empty string and its message a string")
    bases = _names(value.get("bases", []), "error's bases")
    trace = value.get("trace")
    if trace is not None and not isinstance(trace, list):
        raise ProtocolError("error's trace must be a list of steps")
    return Outcome(
        "raised", types=(one_line(kind_name, 100), *bases), message=one_line(message), partial=trace
    )


_ANSWERS = ("output", "error", "skip")
_OPTIONAL = "bases, trace"
_ERROR_KEYS = {"type", "message", "bases", "trace"}


def hello_functions(hello: Any) -> tuple[str, ...]:
    """The functions a hello line names, sorted; :class:`FactoryError` for a hello that reports an error,
    :class:`ProtocolError` for a line that is no hello."""
    if not isinstance(hello, dict) or hello.get("protocol") != PROTOCOL:
        raise ProtocolError(f'its first line must be the hello {{"protocol": "{PROTOCOL}", ...}}')
    if "error" in hello:
        raise FactoryError(one_line(str(hello["error"])))
    if set(hello) != {"protocol", "functions"}:
        raise ProtocolError("the hello must hold protocol and functions (or error), nothing else")
    return tuple(sorted(set(_names(hello["functions"], "the hello's functions"))))
