"""Argument checks shared by the reference functions.

Every check raises ``TypeError`` (wrong kind of value) or ``ValueError`` (right kind, broken rule)
with a message of the form ``"<name>=<value!r>: <rule>"``, so the caller sees the argument, the
value and the rule it breaks. Nothing here clips or repairs a value.
"""

from __future__ import annotations

import json
import numbers
import os
from collections.abc import Callable
from typing import Any, NoReturn

import numpy as np

__all__ = [
    "check_int",
    "check_int_array",
    "check_probability_vector",
    "check_real_array",
    "fail",
    "read_bounded",
    "read_json",
]


def _show(value: Any) -> str:
    text = " ".join(repr(value).split())  # one line, whatever the repr
    return text if len(text) <= 200 else text[:197] + "..."


def fail(name: str, value: Any, rule: str, kind: type[Exception] = ValueError) -> NoReturn:
    """Raise ``kind`` with the project's message format: ``name=value: rule``."""
    raise kind(f"{name}={_show(value)}: {rule}")


INT64_MAX = 2**63 - 1
INT64_MIN = -(2**63)


def check_int(name: str, value: Any, *, minimum: int | None = None, maximum: int = INT64_MAX) -> int:
    """Return ``value`` as a Python int; reject bools, floats and values outside [minimum, maximum]
    (by default the int64 range, so every count fits a numpy integer array)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        fail(name, value, "must be an integer", TypeError)
    value = int(value)
    lowest = INT64_MIN if minimum is None else minimum
    if value < lowest:
        fail(name, value, f"must be >= {lowest}")
    if value > maximum:
        fail(name, value, f"must be <= {maximum}")
    return value


def check_int_array(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as an int64 array; reject bools, non-integer dtypes and entries outside the int64
    range *before* casting (a uint64 2**63 would otherwise wrap to a negative number)."""
    if isinstance(value, (str, bytes)):
        fail(name, value, "must be an array of integers", TypeError)
    if not isinstance(value, np.ndarray):  # Python ints: each checked, whatever numpy would make of them
        try:
            items = np.asarray(value, dtype=object)
        except (TypeError, ValueError) as exc:  # ragged nested sequences
            raise TypeError(f"{name}={_show(value)}: must be an array of integers ({exc})") from None
        for item in items.flat:
            if isinstance(item, (bool, np.bool_)) or not isinstance(item, numbers.Integral):
                fail(name, value, f"must hold integers, got {item!r}", TypeError)
            if not INT64_MIN <= int(item) <= INT64_MAX:
                fail(name, value, f"entries must lie in the int64 range, got {int(item)}")
        return np.array(items.tolist(), dtype=np.int64)
    if value.dtype == bool or not np.issubdtype(value.dtype, np.integer):
        fail(name, value, f"must hold integers, got dtype {value.dtype}", TypeError)
    if value.dtype == np.uint64 and value.size and int(value.max()) > INT64_MAX:
        fail(name, value, f"entries must lie in the int64 range, got {int(value.max())}")
    return value.astype(np.int64)


def check_real_array(name: str, value: Any, *, ndim: int | None = None, finite: bool = True) -> np.ndarray:
    """Return ``value`` as a float64 array; reject non-numeric input, wrong rank and non-finite entries."""
    if isinstance(value, (str, bytes)):
        fail(name, value, "must be an array of real numbers", TypeError)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise TypeError(f"{name}={_show(value)}: must be an array of real numbers ({exc})") from None
    if array.dtype == bool or not (
        np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
    ):
        fail(name, value, f"must be an array of real numbers, got dtype {array.dtype}", TypeError)
    array = array.astype(np.float64, copy=False)
    if ndim is not None and array.ndim != ndim:
        fail(name, value, f"must be {ndim}-dimensional, got shape {array.shape}")
    if finite and not np.all(np.isfinite(array)):
        fail(name, value, "must contain only finite numbers (no NaN or inf)")
    return array


def check_probability_vector(name: str, value: Any, *, atol: float) -> np.ndarray:
    """Return ``value`` as a 1-D float64 probability vector: finite, >= 0, summing to 1 within ``atol``
    (the callers pass :data:`refimpl.pomdp.PROBABILITY_ATOL`, the one tolerance, A-024)."""
    array = check_real_array(name, value, ndim=1)
    if array.size == 0:
        fail(name, value, "must not be empty")
    if np.any(array < 0):
        fail(name, value, "entries must be >= 0")
    with np.errstate(over="ignore"):  # entries near the float maximum sum to inf: refused below, no warning
        total = float(array.sum())
    if abs(total - 1.0) > atol:
        fail(name, value, f"must sum to 1 within {atol:g}, sums to {total!r}")
    return array


CHUNK = 1 << 16


def read_bounded(
    path: str | os.PathLike[str],
    limit: int,
    *,
    name: str = "path",
    chunk: Callable[[bytes], Any] | None = None,
    dir_fd: int | None = None,
) -> bytes:
    """The bytes of the file at ``path``, refused with ``ValueError`` once they exceed ``limit`` (A-150).

    The size is checked before reading and again while reading in chunks (a file may grow, or lie about its
    size), so no more than ``limit`` bytes are ever held; ``chunk`` sees every chunk as it is read (to hash
    the file in the same pass). Only a regular file is read: a FIFO or a device is a ``ValueError`` at once
    (:func:`refimpl.files.open_regular`, A-260). Missing files and directories stay ``OSError``;
    ``dir_fd`` reads ``path`` relative to an open folder.
    """
    from .files import open_regular

    shown = os.fspath(path)
    with open_regular(path, name=name, dir_fd=dir_fd) as handle:
        if os.fstat(handle.fileno()).st_size > limit:
            fail(name, shown, f"is larger than the limit of {limit:,} bytes for this kind of file (A-150)")
        parts, total = [], 0
        while block := handle.read(CHUNK):
            total += len(block)
            if total > limit:
                fail(
                    name, shown, f"is larger than the limit of {limit:,} bytes for this kind of file (A-150)"
                )
            if chunk is not None:
                chunk(block)
            parts.append(block)
    return b"".join(parts)


MAX_DIGITS = 1000  # an integer longer than this in a JSON file is no count or seed refimpl reads


class HugeInt(str):
    """The text of a JSON integer of more than :data:`MAX_DIGITS` digits, left unparsed (Python refuses
    to parse ints beyond 4,300 digits, with a message that names neither file nor field)."""


def _parse_int(text: str) -> int | HugeInt:
    return int(text) if len(text.lstrip("-")) <= MAX_DIGITS else HugeInt(text)


def read_json(data: bytes, name: str, source: str, *, huge_ints: bool = False) -> Any:
    """Parse JSON text read from ``source``; every problem, deep nesting included, is one ``ValueError``
    naming the file (A-151). ``NaN`` and ``Infinity`` parse as floats here: the caller checks each field;
    so, with ``huge_ints``, does an integer of more than :data:`MAX_DIGITS` digits, left as a
    :class:`HugeInt` (without, it is refused here, naming the file)."""
    try:
        parsed = json.loads(data.decode("utf-8"), parse_int=_parse_int)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        fail(name, source, f"is not valid JSON ({exc})")
    except RecursionError:
        fail(name, source, "is not valid JSON here: it nests deeper than the parser's recursion limit")
    if not huge_ints and _has_huge(parsed):
        fail(name, source, f"holds an integer of more than {MAX_DIGITS} digits")
    return parsed


def _has_huge(value: Any) -> bool:
    if isinstance(value, HugeInt):
        return True
    items = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    return any(_has_huge(item) for item in items)
