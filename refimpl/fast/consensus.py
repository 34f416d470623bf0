"""Consensus of §II-C, row by row: the checked twin of the novelty-biased rule."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import check_real_array, fail
from ..consensus import ALL_ON_ONE, FOCUS_WEIGHT
from .checks import check_beliefs
from .kernels import novelty_biased_rows

__all__ = ["novelty_biased_consensus_batched"]


def novelty_biased_consensus_batched(
    beliefs: Any,
    components: Any,
    members: Any,
    *,
    focus_weight: float = FOCUS_WEIGHT,
    all_on_one: str = "mean",
) -> np.ndarray:
    """:func:`refimpl.consensus.novelty_biased_consensus` of each row's member agents, shape (B, S).

    §II-C, A-029: ``beliefs`` (B, N, S), ``components`` (B, N) with -1 for none, ``members`` (B, N) bool
    selects the agents that take part (in agent order). A row with one member returns that member's
    belief; a row with no member returns its first agent's belief unchanged (A-091). ``all_on_one`` is
    the reference's reading of a component every member stands on (A-189).
    """
    b = check_beliefs("beliefs", beliefs, 3)
    n_rows, n_agents, n_states = b.shape
    if n_agents == 0:
        fail("beliefs", beliefs, f"must hold at least one agent per row, got shape {b.shape}")
    on = np.asarray(components)
    if on.dtype == bool or not np.issubdtype(on.dtype, np.integer):
        fail("components", components, f"must be an array of integers, got dtype {on.dtype}", TypeError)
    if on.shape != (n_rows, n_agents):
        fail("components", components, f"must have shape (B, N)=({n_rows}, {n_agents}), got {on.shape}")
    if np.any((on < -1) | (on >= n_states)):
        fail("components", components, f"entries must lie in [-1, S - 1] with S={n_states} (-1 = none)")
    taking_part = np.asarray(members)
    if taking_part.dtype != bool:
        fail("members", members, f"must be a bool array, got dtype {taking_part.dtype}", TypeError)
    if taking_part.shape != (n_rows, n_agents):
        fail("members", members, f"must have shape (B, N)=({n_rows}, {n_agents}), got {taking_part.shape}")
    w = float(check_real_array("focus_weight", focus_weight, ndim=0))
    if not 0.0 < w < 1.0:
        fail("focus_weight", focus_weight, "must lie in (0, 1)")
    if all_on_one not in ALL_ON_ONE:
        fail("all_on_one", all_on_one, f"must be one of {ALL_ON_ONE}")
    return novelty_biased_rows(b, on.astype(np.int64), taking_part, w, all_on_one)
