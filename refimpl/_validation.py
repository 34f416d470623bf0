"""Argument checks shared by the reference functions.

Every check raises ``TypeError`` (wrong kind of value) or ``ValueError`` (right kind, broken rule)
with a message of the form ``"<name>=<value!r>: <rule>"``, so the caller sees the argument, the
value and the rule it breaks. Nothing here clips or repairs a value.
"""

from __future__ import annotations

import numbers
from typing import Any, NoReturn

import numpy as np

__all__ = [
    "check_int",
    "check_probability_vector",
    "check_real_array",
    "fail",
]


def _show(value: Any) -> str:
    text = " ".join(repr(value).split())  # one line, whatever the repr
    return text if len(text) <= 200 else text[:197] + "..."


def fail(name: str, value: Any, rule: str, kind: type[Exception] = ValueError) -> NoReturn:
    """Raise ``kind`` with the project's message format: ``name=value: rule``."""
    raise kind(f"{name}={_show(value)}: {rule}")


INT64_MAX = 2**63 - 1


def check_int(name: str, value: Any, *, minimum: int | None = None, maximum: int = INT64_MAX) -> int:
    """Return ``value`` as a Python int; reject bools, floats and values outside [minimum, maximum]
    (by default the int64 range, so every count fits a numpy integer array)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        fail(name, value, "must be an integer", TypeError)
    value = int(value)
    if minimum is not None and value < minimum:
        fail(name, value, f"must be >= {minimum}")
    if value > maximum:
        fail(name, value, f"must be <= {maximum}")
    return value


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


def check_probability_vector(name: str, value: Any, *, atol: float = 1e-9) -> np.ndarray:
    """Return ``value`` as a 1-D float64 probability vector: finite, >= 0, summing to 1 within ``atol``."""
    array = check_real_array(name, value, ndim=1)
    if array.size == 0:
        fail(name, value, "must not be empty")
    if np.any(array < 0):
        fail(name, value, "entries must be >= 0")
    total = float(array.sum())
    if abs(total - 1.0) > atol:
        fail(name, value, f"must sum to 1 within {atol:g}, sums to {total!r}")
    return array
