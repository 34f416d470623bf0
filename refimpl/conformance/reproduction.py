"""What a failure prints: the case, the mismatch, and a one-line shell command that reproduces it
(a Python call, or the case's request piped into an adapter command), every line of it kept to one line
so that a vector file cannot forge output."""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any

from .results import Result
from .stdio import Command, request_line
from .vector_schema import one_line
from .vectors import VECTORS_DIR, Case

__all__ = ["failure_text", "reproduction"]

_SHORT_CALL = 300  # longest inputs printed inline in a reproduction; longer ones are loaded from the file


def _literal(value: Any) -> str:
    """Python source for a JSON value; strings and keys as JSON literals (valid Python escapes)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_literal(item) for item in value) + "]"
    return repr(value)


def _is_name(text: str) -> bool:
    return text.isidentifier() and text.isascii()


def _load_case_source(case: Case, directory: str | None) -> str:
    where = (
        "" if directory is None or Path(directory) == VECTORS_DIR else f", directory={json.dumps(directory)}"
    )
    return (
        "from refimpl.conformance.vectors import load_case"
        f"; case = load_case({json.dumps(case.file)}, {json.dumps(case.id)}{where})"
    )


def _command_reproduction(case: Case, command: Command, directory: str | None) -> str:
    """Pipe the case's request into the command (its answer follows its hello line)."""
    line = request_line(case.function, case.inputs, case.id).decode("ascii").rstrip("\n")
    if len(line) <= _SHORT_CALL:
        feed = f"printf '%s\\n' {shlex.quote(line)}"
    else:
        source = (
            f"{_load_case_source(case, directory)}; from refimpl.conformance.stdio import request_line"
            "; import sys; sys.stdout.buffer.write(request_line(case.function, case.inputs, case.id))"
        )
        feed = f"python -c {shlex.quote(source)}"
    return f"{feed} | {one_line(command.name)}"


def reproduction(
    case: Case, adapter_name: str, directory: str | None = None, *, command: Command | None = None
) -> str:
    """A shell command (one line, safe to paste) that calls the adapter on the case's inputs and prints it.

    For a Python adapter, short inputs are written into the command; long ones, and any whose names are
    not plain identifiers, are loaded from the vector file with :func:`.vectors.load_case`. The Python
    source is quoted with ``shlex.quote``, and every string in it is a JSON-escaped literal. For an
    adapter ``command``, the case's request line is piped into it.
    """
    if command is not None and command.argv[1:3] != ("-m", "refimpl.conformance.serve"):
        return _command_reproduction(case, command, directory)
    arguments = ", ".join(f"{key}={_literal(value)}" for key, value in case.inputs.items())
    load = "from refimpl.conformance.adapter import load_adapter"
    load += f"; adapter = load_adapter({json.dumps(adapter_name)})"
    inline = _is_name(case.function) and all(_is_name(key) for key in case.inputs)
    if inline and len(arguments) <= _SHORT_CALL:
        call_text = f"adapter.{case.function}({arguments})"
    else:
        load += "; " + _load_case_source(case, directory)
        call_text = "getattr(adapter, case.function)(**case.inputs)"
    return f"python -c {shlex.quote(f'{load}; print({call_text})')}"


def failure_text(result: Result, adapter_name: str, directory: str | None = None) -> str:
    """The report of a failed case: id, equation, file, flags, comment, the mismatch and a reproduction.

    Every line comes from the case or the adapter; each is kept to one line (newlines and control
    characters escaped), so a vector file cannot forge output lines.
    """
    case = result.case
    flags = f" [flags: {', '.join(case.flags)}]" if case.flags else ""
    reproduce = result.reproduce or reproduction(case, adapter_name, directory)
    return (
        f"FAIL {one_line(case.id)} [{one_line(case.equation)}] ({one_line(case.file)}){one_line(flags)}\n"
        f"  case: {one_line(case.comment)}\n"
        f"  {one_line(result.message)}\n"
        f"  reproduce: {reproduce}"
    )
