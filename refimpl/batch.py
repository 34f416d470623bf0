"""The vectorised twin of the fire-search model and of the mission loop (§III over §IV).

Every function here computes, for a batch of B independent rows, exactly what a reference function of
:mod:`refimpl.firesearch`, :mod:`refimpl.consensus` or :mod:`refimpl.mission` computes for one row. The
results are bitwise equal to the reference, not merely close: each batched expression performs the same
floating-point operations in the same order as the reference does per row (A-090). Where numpy's own
reductions would sum in another order, the batch is laid out so that numpy calls the same kernel
(row sums over contiguous rows, strided dot products for weighted columns, stacked vector-matrix
products for the Q-network). ``tests/test_batch.py`` checks the identity on random inputs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validation import check_int, check_probability_vector, check_real_array, fail
from .firesearch import (
    DETECTION,
    END,
    END_OBSERVATION,
    LOW_CONFIDENCE,
    NEARLY_SURE,
    NO_FIRE,
    OWN_ROOM_PENALTY,
    RANK_TOLERANCE,
    SEARCH,
    SURE,
    TOUR_MISS,
    TOUR_SCORES,
    TOUR_WEIGHT,
    U_LEADS,
    U_SPREAD,
    U_STAY,
    UNKNOWN,
    FireSearch,
    K,
)
from .pomdp import PROBABILITY_ATOL

__all__ = [
    "batch_belief_update",
    "batch_greedy",
    "batch_input_vectors",
    "batch_novelty_biased",
    "batch_reward",
    "batch_sample_observations",
]

# Observation distributions as rows: 0 = the scouted room holds the fire, 1 = it does not, 2 = after end.
_LIKELIHOODS = np.array([DETECTION, NO_FIRE, END_OBSERVATION])
_CUMULATIVE = np.cumsum(_LIKELIHOODS, axis=1)  # the same cumsum the reference takes per draw
# Reward cases in the order U_LEADS, SEARCH, NEARLY_SURE, SURE: end value and value by rank 0 (other), 1 … K.
_CASES = (U_LEADS, SEARCH, NEARLY_SURE, SURE)
_END_VALUES = np.array([case.end for case in _CASES])
_RANK_VALUES = np.array([[case.other, *case.ranks, *[case.other] * (K - len(case.ranks))] for case in _CASES])


# --- argument checks -----------------------------------------------------------------------------------


def _check_model(model: Any) -> FireSearch:
    if not isinstance(model, FireSearch):
        fail("model", model, "must be a refimpl.firesearch.FireSearch", TypeError)
    return model


def _check_beliefs(name: str, beliefs: Any, ndim: int, n_states: int | None = None) -> np.ndarray:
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


def _check_indices(name: str, value: Any, length: int, upper: int, meaning: str) -> np.ndarray:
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


def _check_team(agent: Any, n_agents: Any, length: int) -> tuple[np.ndarray, np.ndarray]:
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
        return np.array(check_int(name, value), dtype=np.int64)
    return _check_indices(name, value, length, np.iinfo(np.int64).max, "an index")


# --- the model, row by row -----------------------------------------------------------------------------


def batch_belief_update(model: FireSearch, beliefs: Any, actions: Any, observations: Any) -> np.ndarray:
    """:meth:`FireSearch.belief_update` for each row: B beliefs (B, S), actions and observations (B,).

    Bayes filter of §II-A with the note's drift (A-030, A-032); ``end`` (action 0) keeps the belief
    (A-033). A row whose observation has probability 0 raises ``ValueError`` naming the row (A-023).
    Bitwise equal to the reference row by row (A-090).
    """
    model = _check_model(model)
    b = _check_beliefs("beliefs", beliefs, 2, model.n_states)
    actions = _check_indices("actions", actions, len(b), model.n_rooms, "0 = end, 1+k = scout room k")
    observations = _check_indices("observations", observations, len(b), UNKNOWN, "0 video … 3 unknown")
    updated, totals = _belief_update(model.n_rooms, b, actions, observations)
    for i in np.flatnonzero(totals == 0.0)[:1]:
        fail(
            f"observations[{int(i)}]",
            int(observations[i]),
            f"has probability 0 after actions[{int(i)}]={int(actions[i])} (A-033)",
        )
    return updated


def _belief_update(
    n_rooms: int, b: np.ndarray, actions: np.ndarray, observations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Unchecked batch Bayes filter; returns the new beliefs and the normalisers (0 = impossible)."""
    rows = np.arange(len(b))
    scout = actions != END
    predicted = b + (U_SPREAD / n_rooms) * b[:, :1]
    predicted[:, 0] = U_STAY * b[:, 0]
    prior = np.where(scout[:, None], predicted, b)
    background = np.where(scout, _LIKELIHOODS[1, observations], _LIKELIHOODS[2, observations])
    likelihood = np.repeat(background[:, None], b.shape[1], axis=1)
    likelihood[rows[scout], actions[scout]] = _LIKELIHOODS[0, observations[scout]]
    joint = likelihood * prior
    totals = joint.sum(axis=1)  # contiguous rows: the same pairwise sum as the 1-D reference
    with np.errstate(invalid="ignore", divide="ignore"):
        return joint / totals[:, None], totals


def batch_sample_observations(model: FireSearch, true_states: Any, actions: Any, uniforms: Any) -> np.ndarray:
    """:meth:`FireSearch.sample_observation` for each row: inverse-CDF draws from uniforms in [0, 1).

    Note, "Observations" (A-033, A-042): the count of cumulative probabilities <= u, which is what
    ``searchsorted(..., side="right")`` returns.
    """
    model = _check_model(model)
    u = check_real_array("uniforms", uniforms, ndim=1)
    states = _check_indices("true_states", true_states, len(u), model.n_rooms, "0 = u, 1+k = fire in room k")
    actions = _check_indices("actions", actions, len(u), model.n_rooms, "0 = end, 1+k = scout room k")
    outside = np.flatnonzero((u < 0.0) | (u >= 1.0))
    if outside.size:
        fail(f"uniforms[{int(outside[0])}]", float(u[outside[0]]), "must lie in [0, 1)")
    return _sample_observations(states, actions, u)


def _sample_observations(states: np.ndarray, actions: np.ndarray, u: np.ndarray) -> np.ndarray:
    kind = np.where(actions == END, 2, np.where(states == actions, 0, 1))
    return (_CUMULATIVE[kind] <= u[:, None]).sum(axis=1).astype(np.int64)


def batch_input_vectors(model: FireSearch, locations: Any, beliefs: Any, size: int) -> np.ndarray:
    """:meth:`FireSearch.input_vector` for each row, shape (B, 2(size+1)); note, "Input" (A-008)."""
    model = _check_model(model)
    b = _check_beliefs("beliefs", beliefs, 2, model.n_states)
    locations = _check_indices("locations", locations, len(b), model.home, "rooms 0 … Δ−1, home Δ")
    size = check_int("size", size, minimum=model.n_rooms)
    return _input_vectors(model.n_rooms, locations, b, size)


def _input_vectors(n_rooms: int, locations: np.ndarray, b: np.ndarray, size: int) -> np.ndarray:
    vectors = np.zeros((len(b), 2 * (size + 1)))
    vectors[np.arange(len(b)), np.where(locations < n_rooms, locations, size)] = 1.0
    vectors[:, size + 1 : size + 1 + b.shape[1]] = b
    return vectors


# --- the reward of [1] and BM ----------------------------------------------------------------------------


def batch_reward(model: FireSearch, beliefs: Any, locations: Any, agent: Any, n_agents: Any) -> np.ndarray:
    """:meth:`FireSearch.reward` for each row, shape (B, Δ+1): ``end`` first, then scout room k at 1+k.

    Note, "Reward" with K = 3: dense ranks with the 1e-4 tolerance (A-034), the case by ``u`` leading
    and by the largest / second largest ratio (A-035 … A-037), the own-room penalty (A-040) and the
    tour term (A-038, A-039). ``agent`` and ``n_agents`` are ints or (B,) arrays. Bitwise equal (A-090).
    """
    model = _check_model(model)
    b = _check_beliefs("beliefs", beliefs, 2, model.n_states)
    locations = _check_indices("locations", locations, len(b), model.home, "rooms 0 … Δ−1, home Δ")
    agents, team = _check_team(agent, n_agents, len(b))
    return _reward(model.n_rooms, b, locations, agents, team)


def batch_greedy(model: FireSearch, beliefs: Any, locations: Any, agent: Any, n_agents: Any) -> np.ndarray:
    """BM (§IV-A) for each row: argmax of :func:`batch_reward`, ties to the lowest index (A-041)."""
    return np.argmax(batch_reward(model, beliefs, locations, agent, n_agents), axis=1)


def _reward(
    n_rooms: int, b: np.ndarray, locations: np.ndarray, agents: np.ndarray, team: np.ndarray
) -> np.ndarray:
    case = _reward_case(b)
    rewards = np.empty(b.shape)
    rewards[:, 0] = _END_VALUES[case]
    rewards[:, 1:] = _RANK_VALUES[case[:, None], _room_ranks(b[:, 1:])]
    rows = np.flatnonzero(locations < n_rooms)
    rewards[rows, 1 + locations[rows]] += OWN_ROOM_PENALTY
    leading = np.flatnonzero(case == 0)
    tour = _tour_rows(n_rooms, locations[leading], agents[leading], team[leading])
    rewards[leading, 1:] += np.where(tour > 0, TOUR_WEIGHT * tour, TOUR_MISS)
    return rewards


def _reward_case(b: np.ndarray) -> np.ndarray:
    """Index into ``_CASES`` per row: u leads (A-036), else by c = top / second (A-035, A-037)."""
    u_leads = b[:, 0] >= b[:, 1:].max(axis=1)
    top_two = -np.partition(-b, 1, axis=1)[:, :2]  # largest, second largest
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(top_two[:, 1] == 0.0, np.inf, top_two[:, 0] / top_two[:, 1])
    by_ratio = np.where(ratio < LOW_CONFIDENCE, 1, np.where(ratio < K, 2, 3))
    return np.where(u_leads, 0, by_ratio)


def _room_ranks(rooms: np.ndarray) -> np.ndarray:
    """Dense ranks 1 … K with the tolerance rule of A-034, 0 below rank K.

    A rank holds every remaining room within 1e-4 of the largest remaining value: the same
    differences ``first − value`` the reference compares after sorting.
    """
    ranks = np.zeros(rooms.shape, dtype=np.int64)
    remaining = np.ones(rooms.shape, dtype=bool)
    for rank in range(1, K + 1):
        first = np.where(remaining, rooms, -np.inf).max(axis=1, keepdims=True)
        joins = remaining & (first - rooms <= RANK_TOLERANCE)
        ranks[joins] = rank
        remaining &= ~joins
    return ranks


def _tour_rows(n_rooms: int, locations: np.ndarray, agents: np.ndarray, team: np.ndarray) -> np.ndarray:
    """:meth:`FireSearch.tour_row` for each row (A-039); higher scores overwrite coinciding lower ones."""
    rows = np.arange(len(locations))
    step = np.where(agents % 2 == 0, 1, -1)
    at_home = locations == n_rooms
    start = np.where(at_home, (agents * n_rooms) // team, locations)
    first = np.where(at_home, 0, 1)
    tour = np.zeros((len(locations), n_rooms), dtype=np.int64)
    for offset in reversed(range(len(TOUR_SCORES))):
        tour[rows, (start + step * (first + offset)) % n_rooms] = TOUR_SCORES[offset]
    away = np.flatnonzero(~at_home)
    tour[away, locations[away]] = 0
    return tour


# --- consensus -------------------------------------------------------------------------------------------


def batch_novelty_biased(
    beliefs: Any, components: Any, members: Any, *, focus_weight: float = 0.8
) -> np.ndarray:
    """:func:`refimpl.consensus.novelty_biased_consensus` of each row's member agents, shape (B, S).

    §II-C, A-029: ``beliefs`` (B, N, S), ``components`` (B, N) with -1 for none, ``members`` (B, N) bool
    selects the agents that take part (in agent order). A row with one member returns that member's
    belief; a row with no member returns its first agent's belief unchanged (A-091). Bitwise (A-090).
    """
    b = _check_beliefs("beliefs", beliefs, 3)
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
    return _novelty_biased(b, on.astype(np.int64), taking_part, w)


def _novelty_biased(b: np.ndarray, on: np.ndarray, members: np.ndarray, w: float) -> np.ndarray:
    """Unchecked NB rule; rows are grouped by their number of members m, so each group is an (m, S)
    stack per row, laid out as the reference's ``np.stack`` of the members."""
    common = b[:, 0].copy()
    sizes = members.sum(axis=1)
    for m in np.unique(sizes[sizes >= 2]):
        rows = np.flatnonzero(sizes == m)
        picked = np.nonzero(members[rows])[1].reshape(len(rows), m)  # member columns, agent order
        stacks = b[rows[:, None], picked]  # (R, m, S), C-contiguous like np.stack
        common[rows] = _nb_common(stacks, on[rows[:, None], picked], w)
    single = np.flatnonzero(sizes == 1)
    common[single] = b[single, np.argmax(members[single], axis=1)]
    return common


def _nb_common(stacks: np.ndarray, on: np.ndarray, w: float) -> np.ndarray:
    """NB common beliefs of R stacks of m ≥ 2 agents each, (R, m, S) → (R, S)."""
    n_rows, m, n_states = stacks.shape
    common = np.ascontiguousarray(stacks.transpose(0, 2, 1)).mean(axis=2)  # = b[:, c].mean() per column
    counts = np.zeros((n_rows, n_states), dtype=np.int64)
    placed = on >= 0
    np.add.at(counts, (np.nonzero(placed)[0], on[placed]), 1)
    row, c = np.nonzero((counts >= 1) & (counts < m))
    if row.size:
        n_c = counts[row, c][:, None]
        standing = on[row] == c[:, None]
        weights = np.where(standing, w / n_c, (1.0 - w) / (m - n_c))  # (P, m), as the reference builds them
        # The reference takes ``weights @ b[:, c]``: a dot product with a strided column. Copying the
        # columns into a stride-2 scratch keeps BLAS on that same (non-unit-stride) kernel.
        columns = np.zeros((row.size, m, 2))
        columns[:, :, 0] = stacks[row, :, c]
        common[row, c] = np.matmul(weights[:, None, :], columns[:, :, :1])[:, 0, 0]
    return common / common.sum(axis=1, keepdims=True)
