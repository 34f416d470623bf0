"""§III-B: distributing agents over sub-environments.

Eqs. (8)–(10). Agents are dealt out like cards: first one agent to every sub-environment, then the rest
round-robin. With 0-based indices agent i lands in sub-environment i mod η (A-010). The distribution
matrix D has one row per agent and one column per sub-environment (A-002).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, fail

__all__ = ["agent_counts", "counts_from_matrix", "distribution_matrix"]


def _check_team(r: Any, eta: Any) -> tuple[int, int]:
    r = check_int("r", r, minimum=1)
    eta = check_int("eta", eta, minimum=1)
    if r < eta:
        fail("r", r, f"must be >= eta = {eta}: every sub-environment needs an agent (A-004)")
    return r, eta


def agent_counts(r: int, eta: int) -> np.ndarray:
    """Number of agents N_w^A assigned to each sub-environment.

    Eq. (8), §III-B: N_w = floor(r / η) + 1 if w ≤ (r mod η), else floor(r / η), for w = 1 … η.
    Returns an int64 array of length η (index w − 1). Requires integers r ≥ η ≥ 1; the paper states
    r > η, and r = η (one agent each) is accepted (A-004).
    """
    r, eta = _check_team(r, eta)
    counts = np.full(eta, r // eta, dtype=np.int64)
    counts[: r % eta] += 1
    return counts


def distribution_matrix(r: int, eta: int) -> np.ndarray:
    """Agent distribution matrix D of §III-B.

    Eq. (9), §III-B: d_iw = 1 if agent i is assigned to sub-environment w, else 0. Built by the two steps
    of §III-B: the initial allocation gives agent w to sub-environment w (w < η), the sequential assignment
    deals the remaining r − η agents round-robin, so agent i sits in sub-environment i mod η.
    Returns an r × η int8 array with exactly one 1 per row (A-002). Requires r ≥ η ≥ 1 (A-004).
    """
    r, eta = _check_team(r, eta)
    matrix = np.zeros((r, eta), dtype=np.int8)
    matrix[np.arange(eta), np.arange(eta)] = 1  # initial allocation
    for i in range(eta, r):  # sequential, round-robin assignment
        matrix[i, (i - eta) % eta] = 1
    return matrix


def check_distribution_matrix(D: Any, name: str = "D") -> np.ndarray:
    """Validate a distribution matrix: 2-D, at least one column, entries 0/1, at most one 1 per row.

    All-zero rows are allowed: they are agents that have ended (Eq. (11), A-011). Returns an int8 copy.
    """
    if isinstance(D, (str, bytes)):
        fail(name, D, "must be a 2-D array of 0/1", TypeError)
    array = np.asarray(D)
    if array.dtype != bool and array.dtype.kind not in "iuf":  # complex too: a cast drops its imaginary part
        fail(name, D, f"must be a 2-D array of 0/1, got dtype {array.dtype}", TypeError)
    if array.ndim != 2 or array.shape[1] == 0:
        fail(name, D, f"must be 2-D with at least one column, got shape {array.shape}")
    if not np.all((array == 0) | (array == 1)):
        fail(name, D, "entries must be 0 or 1")
    matrix = array.astype(np.int8)
    rows = np.flatnonzero(matrix.sum(axis=1) > 1)
    if rows.size:
        fail(name, D, f"row {int(rows[0])} has more than one 1: an agent sits in one sub-environment")
    return matrix


def counts_from_matrix(D: ArrayLike) -> np.ndarray:
    """Number of (active) agents in each sub-environment, from D.

    Eq. (10), §III-B: N_w = Σ_i d_iw, the column sums of D. The paper sums i = 1 … n; the rows are the r
    agents (A-003). Accepts all-zero rows of ended agents (A-011). Returns int64 of length η.
    """
    return check_distribution_matrix(D).sum(axis=0, dtype=np.int64)
