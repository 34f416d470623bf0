"""Vectors any language reads the same way: the check the generator runs on every file it writes.

A reader in JavaScript, Go or jq sees one kind of number, a double; a reader with exact decimals sees
the decimal written; Python sees ``3`` and ``3.0`` as different types. A case must mean the same to all
of them, so no case may depend on number formatting (``3`` vs ``3.0``), key order, duplicate keys,
integers beyond 2^53, or NaN and infinities. :func:`check_language_neutral` re-reads a file's text

- as JSON with every number a double, and with every number an exact decimal, and requires that both
  give, number by number, the same value under the one rule every language can apply: a number is an
  integer when its value is integral (``3``, ``3.0`` and ``3e0`` alike), otherwise a real;
- and re-runs refimpl on every case's inputs read under that rule, with every object's keys reversed,
  requiring the outcome the file records (the same output, or the same error).

A case such as ``counts = [3.0, 1.0]`` rejected for "not integers" fails the check, since a reader that
cannot tell ``3.0`` from ``3`` sees valid counts; ``[3.5, 1.0]`` says "not an integer" in every language
(A-140).
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from decimal import Decimal
from typing import Any

from .adapter import ReferenceAdapter
from .judging import names_argument

__all__ = ["MAX_EXACT_INTEGER", "check_language_neutral", "neutral"]

MAX_EXACT_INTEGER = 2**53
"""Integers up to this magnitude are exact doubles; beyond it a double reader loses digits."""


def _refuse_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON: a vector holds finite numbers only")


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [key for key, _ in pairs]
    duplicates = sorted({key for key in keys if keys.count(key) > 1})
    if duplicates:
        raise ValueError(f"duplicate keys {duplicates}: readers disagree on which value counts")
    return dict(pairs)


def _read(text: str, number: Callable[[str], Any]) -> Any:
    return json.loads(
        text,
        parse_int=number,
        parse_float=number,
        parse_constant=_refuse_constant,
        object_pairs_hook=_pairs,
    )


def neutral(value: Any, *, reverse: bool = False) -> Any:
    """``value`` (as any reader decoded it) under the one rule: integral numbers are ints, others floats;
    with ``reverse``, every object's keys in reverse order."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float, Decimal)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{value!r} is not a finite number")
        if value == int(value):
            if abs(int(value)) > MAX_EXACT_INTEGER:
                raise ValueError(f"{value!r} lies beyond 2^53: a double reader loses its digits")
            return int(value)
        return float(value)
    if isinstance(value, list):
        return [neutral(item, reverse=reverse) for item in value]
    items = list(value.items())
    return {key: neutral(item, reverse=reverse) for key, item in (items[::-1] if reverse else items)}


def _same(a: Any, b: Any) -> bool:
    """Equal values of equal kinds (``1`` is not ``1.0``, ``True`` is not ``1``), recursively."""
    if type(a) is not type(b):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    return bool(a == b)


def _outcome(function: str, inputs: dict[str, Any]) -> dict[str, Any]:
    try:
        return {"output": neutral(getattr(ReferenceAdapter(), function)(**copy.deepcopy(inputs)))}
    except (ValueError, TypeError) as exc:
        return {"raised": exc}


def _means_the_same(case: dict[str, Any]) -> str | None:
    """Why refimpl's outcome on the case's inputs read by the one rule differs from the recorded one."""
    got = _outcome(case["function"], neutral(case["inputs"], reverse=True))
    if "error" in case:
        error = case["error"]
        exc = got.get("raised")
        if exc is None:
            return f"expects {error['type']} but, read as any language reads it, returns {got['output']!r}"
        if type(exc).__name__ != error["type"] or not names_argument(str(exc), error["argument"]):
            return f"expects {error['type']} naming {error['argument']!r}, read neutrally raises {exc!r}"
        return None
    if "raised" in got:
        return f"expects an output but, read as any language reads it, raises {got['raised']!r}"
    if not _same(got["output"], neutral(case["output"])):
        return f"expects {case['output']!r} but, read as any language reads it, returns {got['output']!r}"
    return None


def check_language_neutral(name: str, text: str) -> None:
    """Raise ``RuntimeError`` naming the file and case when a vector file's text means something else to
    a reader with only doubles, or only exact decimals, than to Python (see the module doc)."""
    try:
        python, doubles, decimals = (_read(text, kind) for kind in (_python_number, float, Decimal))
        readings = [neutral(python), neutral(doubles), neutral(decimals)]
    except ValueError as exc:
        raise RuntimeError(f"{name}: {exc}") from exc
    if not (_same(readings[0], readings[1]) and _same(readings[0], readings[2])):
        raise RuntimeError(f"{name}: a number reads differently as a double and as an exact decimal")
    problems = [
        f"{name}: case {case['id']} depends on how its numbers are written: {problem}"
        for case in python["cases"]
        if (problem := _means_the_same(case)) is not None
    ]
    if problems:
        raise RuntimeError("\n".join(problems))


def _python_number(text: str) -> int | float:
    """Python's own reading: ``3`` an int, ``3.0`` a float."""
    value: int | float = json.loads(text)
    return value
