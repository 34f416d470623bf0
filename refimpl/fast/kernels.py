"""The unchecked kernels of the fast twin (package-internal: callers check their inputs first).

Each kernel computes, for B independent rows, exactly what one reference function computes for one row,
bitwise (A-090): every batched expression performs the same floating-point operations in the same order
as the reference does per row. Where numpy's own reductions would sum in another order, the batch is laid
out so that numpy calls the reference's kernel: row sums run along rows of unit stride (the 1-D
reference's pairwise sum) in :func:`belief_update_rows` (its normaliser, and the room sum of
``drift="per-room"``) and :func:`novelty_biased_rows`. Matrix products (the NB rule's weighted columns,
the Q-network) are :func:`refimpl.products.matmul`, whose entries depend only on their own row and column
and not on the BLAS kernel (A-263), so a batch needs no special layout for them.

The model kernels take the :class:`~refimpl.firesearch.FireSearch` itself and follow its readings
(A-181 … A-186) as its methods do: the drift in :func:`belief_update_rows`, the rank ties, home tours, the
tour term on ``end`` and the 20-room model in :func:`reward_rows` (the 20-room model's tour rows tabled
once from the reference's own :func:`~refimpl.firesearch20.tour_row_20`), the BM ties in
:func:`greedy_rows`.

A numpy upgrade could change the order of its pairwise sums and so break the equality without a bug in
this code; ``tests/test_fast.py`` and ``tests/test_fast_model_readings.py`` check it on random inputs.
"""

from __future__ import annotations

import numpy as np

from ..firesearch import FireSearch
from ..firesearch20 import CASES_20, HOME_TOURS_20, N_ROOMS_20, tour_row_20
from ..firesearch_values import (
    COMPANION_HOME_STARTS,
    DETECTION,
    END,
    END_OBSERVATION,
    END_TOUR_HOME,
    FIRE_LEAK,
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
    U_TO_ROOM,
    K,
    RewardCase,
)
from ..qnet import QNetwork

__all__ = [
    "belief_update_rows",
    "confidence_rows",
    "forward_rows",
    "greedy_rows",
    "input_vector_rows",
    "novelty_biased_rows",
    "reward_rows",
    "sample_observation_rows",
]

# Observation distributions as rows: 0 = the scouted room holds the fire, 1 = it does not, 2 = after end.
_LIKELIHOODS = np.array([DETECTION, NO_FIRE, END_OBSERVATION])
_CUMULATIVE = np.cumsum(_LIKELIHOODS, axis=1)  # the same cumsum the reference takes per draw


def _case_table(cases: tuple[RewardCase, ...]) -> tuple[np.ndarray, np.ndarray, int]:
    """A model's reward cases (U_LEADS, SEARCH, NEARLY_SURE, SURE order) as tables: the ``end`` values
    (4,), the room values by rank 0 (below the case's ranks: "other") … depth (4, depth+1), and the depth.

    A rank beyond a case's own ranks takes its "other" value, as the reference's rank 0 does; a case
    without ranks gives every room 0.0, as the reference does (the 20-room model's ``u``-leads case).
    """
    depth = max(len(case.ranks) for case in cases)
    by_rank = [
        [case.other, *case.ranks, *[case.other] * (depth - len(case.ranks))]
        if case.ranks
        else [0.0] * (depth + 1)
        for case in cases
    ]
    return np.array([case.end for case in cases]), np.array(by_rank), depth


_CASES = _case_table((U_LEADS, SEARCH, NEARLY_SURE, SURE))
_CASES_20 = _case_table(CASES_20)  # the companion's 20-room model
# The 20-room model's tour rows depend only on the location and the agent's table (agent % 6): the
# reference's own rows, tabled once, shape (6, 21, 20).
_TOURS_20 = np.array(
    [
        [tour_row_20(location, agent) for location in range(N_ROOMS_20 + 1)]
        for agent in range(len(HOME_TOURS_20))
    ]
)


# --- the model -----------------------------------------------------------------------------------------


def belief_update_rows(
    model: FireSearch, b: np.ndarray, actions: np.ndarray, observations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Unchecked batch Bayes filter (§II-A) with the model's drift; returns the new beliefs and the
    normalisers (0 = impossible).

    The prediction is :meth:`FireSearch.predict`'s per row: ``drift="fraction"`` (A-030) or
    ``"per-room"`` (A-183, whose room sum is the reference's pairwise sum of each row's rooms). Per entry
    the products are the reference's ``likelihood * prior`` (one multiplication each, so the order of the
    factors does not matter); no (B, S) likelihood array is built.
    """
    scouts, ends = np.flatnonzero(actions != END), np.flatnonzero(actions == END)
    if model.drift == "per-room":  # the prediction for scouts …
        rooms = b[:, 1:]
        total = rooms.sum(axis=1, keepdims=True)  # rooms.sum() = b[1:].sum() of the reference, per row
        joint = np.empty_like(b)
        joint[:, 0] = U_STAY * b[:, 0] + FIRE_LEAK * total[:, 0]
        joint[:, 1:] = U_TO_ROOM * b[:, :1] + (1.0 - FIRE_LEAK) * rooms + FIRE_LEAK * (total - rooms)
    else:
        joint = b + (U_SPREAD / model.n_rooms) * b[:, :1]
        joint[scouts, 0] = U_STAY * b[scouts, 0]
    joint[ends] = b[ends]  # … while `end` keeps the belief
    looked_at = joint[scouts, actions[scouts]]
    background = _LIKELIHOODS[2, observations]
    background[scouts] = _LIKELIHOODS[1, observations[scouts]]
    joint *= background[:, None]
    joint[scouts, actions[scouts]] = _LIKELIHOODS[0, observations[scouts]] * looked_at
    totals = joint.sum(axis=1)  # contiguous rows: the same pairwise sum as the 1-D reference
    with np.errstate(invalid="ignore", divide="ignore"):
        joint /= totals[:, None]
    return joint, totals


def sample_observation_rows(states: np.ndarray, actions: np.ndarray, u: np.ndarray) -> np.ndarray:
    kind = np.where(actions == END, 2, np.where(states == actions, 0, 1))
    return (_CUMULATIVE[kind] <= u[:, None]).sum(axis=1).astype(np.int64)


def input_vector_rows(n_rooms: int, locations: np.ndarray, b: np.ndarray, size: int) -> np.ndarray:
    vectors = np.zeros((len(b), 2 * (size + 1)))
    vectors[np.arange(len(b)), np.where(locations < n_rooms, locations, size)] = 1.0
    vectors[:, size + 1 : size + 1 + b.shape[1]] = b
    return vectors


def reward_rows(
    model: FireSearch, b: np.ndarray, locations: np.ndarray, agents: np.ndarray, team: np.ndarray
) -> np.ndarray:
    """Unchecked :meth:`FireSearch.reward` per row (docs/case-study-model.md, "Reward"), with the model's
    readings: rank ties (A-034, A-184), home tours (A-039, A-181), the tour term on ``end`` (A-182) and the
    20-room model (A-186). The additions come in the reference's order: rank values, own room, tours."""
    companion_20 = model.companion_20
    end_values, rank_values, depth = _CASES_20 if companion_20 else _CASES
    case = _reward_case(b)
    rewards = np.empty(b.shape)
    rewards[:, 0] = end_values[case]
    rewards[:, 1:] = rank_values[case[:, None], _room_ranks(b[:, 1:], depth, model.rank_ties)]
    rows = np.flatnonzero(locations < model.n_rooms)
    rewards[rows, 1 + locations[rows]] += OWN_ROOM_PENALTY
    leading = np.flatnonzero(case == 0)
    tour = _tour_rows(model, locations[leading], agents[leading], team[leading])
    rewards[leading, 1:] += np.where(tour > 0, TOUR_WEIGHT * tour, TOUR_MISS)
    if model.end_tour == "added" and not companion_20:
        at_home = locations[leading] == model.home
        rewards[leading, END] += np.where(at_home, TOUR_WEIGHT * END_TOUR_HOME, TOUR_MISS)
    return rewards


def greedy_rows(model: FireSearch, rewards: np.ndarray) -> np.ndarray:
    """:meth:`FireSearch.greedy_action` per row of rewards (§IV-A): ties to the lowest index (A-041) or,
    under ``bm_ties="last"``, to the last maximal action (A-185)."""
    if model.bm_ties == "last":
        return model.n_actions - 1 - np.argmax(rewards[:, ::-1], axis=1)
    return np.argmax(rewards, axis=1)


def _reward_case(b: np.ndarray) -> np.ndarray:
    """Index into the model's cases per row: u leads (A-036), else by c = top / second (A-035, A-037)."""
    u_leads = b[:, 0] >= b[:, 1:].max(axis=1)
    top_two = -np.partition(-b, 1, axis=1)[:, :2]  # largest, second largest
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(top_two[:, 1] == 0.0, np.inf, top_two[:, 0] / top_two[:, 1])
    by_ratio = np.where(ratio < LOW_CONFIDENCE, 1, np.where(ratio < K, 2, 3))
    return np.where(u_leads, 0, by_ratio)


def _room_ranks(rooms: np.ndarray, depth: int, ties: str) -> np.ndarray:
    """:meth:`FireSearch.room_ranks` per row: dense ranks 1 … ``depth``, 0 below.

    ``ties="anchored"`` (A-034): a rank holds every remaining room within 1e-4 of the largest remaining
    value — the same differences ``first − value`` the reference compares after sorting. ``"chained"``
    (A-184): the reference's stable sort per row and its differences of neighbours in that order.
    """
    if ties == "chained":
        order = np.argsort(-rooms, axis=1, kind="stable")
        ordered = np.take_along_axis(rooms, order, axis=1)
        sorted_ranks = np.ones(rooms.shape, dtype=np.int64)
        sorted_ranks[:, 1:] += np.cumsum(ordered[:, :-1] - ordered[:, 1:] >= RANK_TOLERANCE, axis=1)
        sorted_ranks[sorted_ranks > depth] = 0
        ranks = np.empty_like(sorted_ranks)
        np.put_along_axis(ranks, order, sorted_ranks, axis=1)
        return ranks
    ranks = np.zeros(rooms.shape, dtype=np.int64)
    remaining = np.ones(rooms.shape, dtype=bool)
    for rank in range(1, depth + 1):
        first = np.where(remaining, rooms, -np.inf).max(axis=1, keepdims=True)
        joins = remaining & (first - rooms <= RANK_TOLERANCE)
        ranks[joins] = rank
        remaining &= ~joins
    return ranks


def _tour_rows(model: FireSearch, locations: np.ndarray, agents: np.ndarray, team: np.ndarray) -> np.ndarray:
    """:meth:`FireSearch.tour_row` for each row (A-039; home rows A-181; the 20-room model's table,
    A-186); higher scores overwrite coinciding lower ones."""
    if model.companion_20:
        return _TOURS_20[agents % len(HOME_TOURS_20), locations]
    n_rooms = model.n_rooms
    rows = np.arange(len(locations))
    step = np.where(agents % 2 == 0, 1, -1)
    at_home = locations == n_rooms
    start = np.where(at_home, (agents * n_rooms) // team, locations)
    if model.home_tours == "companion" and n_rooms == 10:
        listed = np.flatnonzero(at_home & (agents < len(COMPANION_HOME_STARTS)))
        start[listed] = np.array(COMPANION_HOME_STARTS)[agents[listed]]
    first = np.where(at_home, 0, 1)
    tour = np.zeros((len(locations), n_rooms), dtype=np.int64)
    for offset in reversed(range(len(TOUR_SCORES))):
        tour[rows, (start + step * (first + offset)) % n_rooms] = TOUR_SCORES[offset]
    away = np.flatnonzero(~at_home)
    tour[away, locations[away]] = 0
    return tour


# --- consensus and the claim ---------------------------------------------------------------------------


def novelty_biased_rows(
    b: np.ndarray, on: np.ndarray, members: np.ndarray, w: float, all_on_one: str = "mean"
) -> np.ndarray:
    """Unchecked NB rule (§II-C, A-029; ``all_on_one`` as in the reference, A-189); rows are grouped by
    their number of members m, so each group is an (m, S) stack per row, laid out as the reference's
    ``np.stack`` of the members."""
    common = b[:, 0].copy()
    sizes = members.sum(axis=1)
    for m in np.unique(sizes[sizes >= 2]):
        rows = np.flatnonzero(sizes == m)
        picked = np.nonzero(members[rows])[1].reshape(len(rows), m)  # member columns, agent order
        stacks = b[rows[:, None], picked]  # (R, m, S), C-contiguous like np.stack
        common[rows] = _nb_common(stacks, on[rows[:, None], picked], w, all_on_one)
    single = np.flatnonzero(sizes == 1)
    common[single] = b[single, np.argmax(members[single], axis=1)]
    return common


def _nb_common(stacks: np.ndarray, on: np.ndarray, w: float, all_on_one: str = "mean") -> np.ndarray:
    """NB common beliefs of R stacks of m ≥ 2 agents each, (R, m, S) → (R, S)."""
    n_rows, m, n_states = stacks.shape
    columns_of = np.ascontiguousarray(stacks.transpose(0, 2, 1))  # contiguous b[:, c] per row and column
    common = columns_of.mean(axis=2)  # = b[:, c].mean() per column
    counts = np.zeros((n_rows, n_states), dtype=np.int64)
    placed = on >= 0
    np.add.at(counts, (np.nonzero(placed)[0], on[placed]), 1)
    if all_on_one == "scaled":  # every member on c: (w / n_c) · b[:, c].sum(), as the reference
        row, c = np.nonzero(counts == m)
        common[row, c] = (w / m) * columns_of[row, c].sum(axis=1)
    row, c = np.nonzero((counts >= 1) & (counts < m))
    if row.size:
        n_c = counts[row, c][:, None]
        standing = on[row] == c[:, None]
        weights = np.where(standing, w / n_c, (1.0 - w) / (m - n_c))  # (P, m), as the reference builds them
        # The reference's ``np.sum(weights * b[:, c])``: a pairwise sum along each contiguous row.
        common[row, c] = (weights * stacks[row, :, c]).sum(axis=1)
    return common / common.sum(axis=1, keepdims=True)


def confidence_rows(b: np.ndarray) -> np.ndarray:
    """:meth:`refimpl.firesearch.FireSearch.confidence` over the last axis: top / second, +inf if the
    second is 0, 0 when ``u`` leads (A-043)."""
    u_leads = b[..., 0] >= b[..., 1:].max(axis=-1)
    top_two = -np.partition(-b, 1, axis=-1)[..., :2]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(top_two[..., 1] == 0.0, np.inf, top_two[..., 0] / top_two[..., 1])
    return np.where(u_leads, 0.0, ratio)


# --- the Q-network -------------------------------------------------------------------------------------


def forward_rows(network: QNetwork, x: np.ndarray) -> np.ndarray:
    """:meth:`QNetwork.forward` of every row of a (B, n_inputs) float64 batch, bitwise equal to B single
    forwards: the network's products do not depend on the other rows of the batch (A-263)."""
    return network._forward_unchecked(x)
