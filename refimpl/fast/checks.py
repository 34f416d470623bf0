"""Argument checks of the fast twin's public functions: the reference's rules, with a batch axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import check_int, check_probability_vector, check_real_array, fail
from ..pomdp import PROBABILITY_ATOL

__all__ = ["check_agents", "check_beliefs", "check_indices"]


def check_beliefs(name: str, beliefs: Any, ndim: int, n_states: int | None = None) -> np.ndarray:
    """float64 array of rank ``ndim`` whose last axis holds probability vectors (of length ``n_states``)."""
    array = check_real_array(name, beliefs, ndim=ndim)
    if n_states is not None and array.shape[-1] != n_states:
        fail(name, beliefs, f"rows must have length n_rooms + 1 = {n_states}, got shape {array.shape}")
    rows = array.reshape(-1, array.shape[-1])
    if rows.shape[1] == 0:
        fail(name, beliefs, f"rows must not be empty, got shape {array.shape}")
    broken = np.any(rows < 0, axis=1) | (np.abs(rows.sum(axis=1) - 1.0) > PROBABILITY_ATOL)
    for flat in np.flatnonzero(broken)[:1]:  # the shared check words the message for the first bad row
        index = ", ".join(str(int(i)) for i in np.unravel_index(flat, array.shape[:-1]))
        check_probability_vector(f"{name}[{index}]", rows[flat], atol=PROBABILITY_ATOL)
    return array


def check_indices(name: str, value: Any, length: int, upper: int, meaning: str) -> np.ndarray:
    """(length,) int64 array with entries in 0 … ``upper``; bools and floats are rejected."""
    array = np.asarray(value)
    if array.dtype == bool or not np.issubdtype(array.dtype, np.integer):
        fail(name, value, f"must be an array of integers, got dtype {array.dtype}", TypeError)
    if array.shape != (length,):
        fail(name, value, f"must have shape ({length},) (one entry per row), got {array.shape}")
    outside = np.flatnonzero((array < 0) | (array > upper))
    if outside.size:
        i = int(outside[0])
        fail(f"{name}[{i}]", int(array[i]), f"must lie in 0 … {upper} ({meaning})")
    return array.astype(np.int64, copy=False)


def check_agents(agent: Any, n_agents: Any, length: int) -> tuple[np.ndarray, np.ndarray]:
    """Agent indices and team sizes, each an int or a (length,) array, broadcast to (length,)."""
    n = np.broadcast_to(_int_or_array("n_agents", n_agents, length), (length,))
    if np.any(n < 1):
        fail("n_agents", n_agents, "must be >= 1")
    a = np.broadcast_to(_int_or_array("agent", agent, length), (length,))
    if np.any((a < 0) | (a >= n)):
        fail("agent", agent, f"must lie in 0 … n_agents - 1 (n_agents={n_agents!r})")
    return a, n


def _int_or_array(name: str, value: Any, length: int) -> np.ndarray:
    if np.ndim(value) == 0:
        return np.array(check_int(name, value, minimum=int(np.iinfo(np.int64).min)), dtype=np.int64)
    return check_indices(name, value, length, np.iinfo(np.int64).max, "an index")
