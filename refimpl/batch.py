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

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ._validation import check_int, check_probability_vector, check_real_array, fail
from .baselines import Greedy
from .completion import fixed_outcome
from .consensus import average_consensus
from .evaluation import Evaluation, mission_generators, summarise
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
from .layout import Layout
from .options import MissionOptions
from .policies import DecisionRule, PolicyError, QPolicy, assign_team, decide
from .pomdp import PROBABILITY_ATOL
from .qnet import QNetwork
from .records import NOT_ACTING, MissionRecord, StepRecord

__all__ = [
    "batch_belief_update",
    "batch_greedy",
    "batch_input_vectors",
    "batch_novelty_biased",
    "batch_reward",
    "batch_sample_observations",
    "evaluate_many",
    "run_missions",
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
        return np.array(check_int(name, value, minimum=-(2**63)), dtype=np.int64)
    return _check_indices(name, value, length, np.iinfo(np.int64).max, "an index")


# --- the model, row by row -----------------------------------------------------------------------------


def batch_belief_update(model: FireSearch, beliefs: Any, actions: Any, observations: Any) -> np.ndarray:
    """:meth:`FireSearch.belief_update` for each row: B beliefs (B, S), actions and observations (B,).

    Bayes filter of §II-A with the drift of docs/case-study-model.md (A-030, A-032); ``end`` (action 0)
    keeps the belief (A-033). A row whose observation has probability 0 raises ``ValueError`` naming the row
    (A-023). Bitwise equal to the reference row by row (A-090).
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
    """Unchecked batch Bayes filter; returns the new beliefs and the normalisers (0 = impossible).

    Per entry the products are the reference's ``likelihood * prior`` (one multiplication each, so
    the order of the factors does not matter); no (B, S) likelihood array is built.
    """
    scouts, ends = np.flatnonzero(actions != END), np.flatnonzero(actions == END)
    joint = b + (U_SPREAD / n_rooms) * b[:, :1]  # the prediction for scouts …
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


def batch_sample_observations(model: FireSearch, true_states: Any, actions: Any, uniforms: Any) -> np.ndarray:
    """:meth:`FireSearch.sample_observation` for each row: inverse-CDF draws from uniforms in [0, 1).

    docs/case-study-model.md, "Sensor" (A-033, A-042): the count of cumulative probabilities <= u, which
    is what ``searchsorted(..., side="right")`` returns.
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
    """:meth:`FireSearch.input_vector` for each row, shape (B, 2(size+1)); docs/case-study-model.md,
    "Q-network" (A-008)."""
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

    docs/case-study-model.md, "Reward", with K = 3: dense ranks with the 1e-4 tolerance (A-034), the case by
    ``u`` leading and by the largest / second largest ratio (A-035 … A-037), the own-room penalty (A-040)
    and the tour term (A-038, A-039). ``agent`` and ``n_agents`` are ints or (B,) arrays. Bitwise equal
    (A-090).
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


# --- the mission loop, many missions at once ---------------------------------------------------------------

_FOCUS_WEIGHT = 0.8  # the default of novelty_biased_consensus, which the reference loop uses


@dataclass(frozen=True)
class _Group:
    """The agents whose sub-environments have one size: their model and layouts (fixed per scenario).

    ``agents`` are global agent indices (ascending); ``slots[k]`` lists, in agent order, the positions
    (within ``agents``) of sub-environment ``subenvs[k]``'s agents, padded where ``filled`` is False.
    """

    model: FireSearch
    agents: np.ndarray
    subenvs: np.ndarray
    slots: np.ndarray
    filled: np.ndarray


@dataclass(frozen=True)
class _Scenario:
    """What every mission of a run shares: the checked options, the layout (eqs. (5), (8)-(9)) and each
    agent's decision rule (A-060). D itself is not stored: an agent's row is its sub-environment plus an
    active flag (A-094)."""

    options: MissionOptions
    layout: Layout
    rules: tuple[DecisionRule, ...]
    starts: np.ndarray
    sizes: np.ndarray


def _scenario(n_rooms: Any, n_agents: Any, team: Any, options: dict[str, Any]) -> _Scenario:
    """Check the arguments as :class:`refimpl.mission.Mission` does and lay out the scenario."""
    n_rooms, n_agents = Layout.check_sizes(n_rooms, n_agents)
    chosen = MissionOptions.of(options.pop("options", None), **options)
    if chosen.message_loss != 0.0:
        rule = "must be 0 in the twin: message loss runs in the reference loop (refimpl.mission.run_mission)"
        fail("message_loss", chosen.message_loss, rule)
    for name, value in chosen.changed_readings().items():
        if name != "reading" and value not in _TWIN_READINGS.get(name, ()):
            fail(name, value, "is a reading the vectorised twin does not run: use refimpl.mission (A-090)")
    layout = Layout.of(n_rooms, n_agents, chosen.pse_rooms)
    rules = assign_team(team, chosen.pse_rooms, layout.local.tolist())
    fixed = fixed_outcome(layout.initial_counts, chosen.l, reading=chosen.reading)
    if fixed is not None and not chosen.allow_fixed_outcome:
        raise ValueError(fixed)  # as the reference loop
    return _Scenario(chosen, layout, rules, layout.starts, layout.sizes)


_TWIN_READINGS: dict[str, tuple[str, ...]] = {}  # readings the twin runs beyond the paper profile


def twin_runs(options: MissionOptions) -> bool:
    """Whether :func:`run_missions` runs these options' readings (A-180); otherwise it refuses, naming one."""
    return all(
        name == "reading" or value in _TWIN_READINGS.get(name, ())
        for name, value in options.changed_readings().items()
    )


def _groups(scenario: _Scenario) -> list[_Group]:
    """One group per sub-environment size (at most two: Δ_S and the remainder of eq. (5))."""
    groups = []
    for size in np.unique(scenario.sizes):
        agents = np.flatnonzero(scenario.sizes[scenario.layout.subenv] == size)
        subenvs = np.flatnonzero(scenario.sizes == size)
        of_agent = np.searchsorted(subenvs, scenario.layout.subenv[agents])  # index into subenvs
        order = np.argsort(of_agent, kind="stable")  # positions grouped by sub-environment, agent order
        counts = np.bincount(of_agent, minlength=len(subenvs))
        width = int(counts.max())
        rank = np.arange(len(agents)) - np.repeat(np.cumsum(counts) - counts, counts)
        slots = np.zeros((len(subenvs), width), dtype=np.int64)
        filled = np.zeros((len(subenvs), width), dtype=bool)
        slots[of_agent[order], rank], filled[of_agent[order], rank] = order, True
        groups.append(_Group(FireSearch(int(size)), agents, subenvs, slots, filled))
    return groups


class _Missions:
    """The state of M missions of one scenario, advanced one global step at a time (the twin of
    :class:`refimpl.mission.Mission`, same order of operations: decide, observe and update, record the
    ends, agree, cap)."""

    def __init__(self, scenario: _Scenario, rngs: Sequence[np.random.Generator]) -> None:
        self.scenario, self.groups = scenario, _groups(scenario)
        self.order = np.argsort(np.concatenate([g.agents for g in self.groups])).tolist()
        self.fires, self.uniforms = _draw(scenario, rngs)
        starts = scenario.starts
        fire_subenv = np.searchsorted(starts, self.fires, side="right") - 1
        self.true_states = np.zeros((len(rngs), len(starts)), dtype=np.int64)
        self.true_states[np.arange(len(rngs)), fire_subenv] = 1 + self.fires - starts[fire_subenv]
        shape = (len(rngs), scenario.layout.n_agents)
        self.active = np.ones(shape, dtype=bool)
        self.steps_taken = np.zeros(shape, dtype=np.int64)
        self.locations = np.tile(scenario.sizes[scenario.layout.subenv], (len(rngs), 1))  # home h = Δ of each
        self.beliefs = [np.tile(g.model.initial_belief(), (len(rngs), len(g.agents), 1)) for g in self.groups]
        self.t = np.zeros(len(rngs), dtype=np.int64)
        self.traces: list[list[StepRecord]] = [[] for _ in rngs]

    # -- one step ------------------------------------------------------------------------------------------
    def step(self) -> None:
        running = self.active.any(axis=1)
        actions = np.where(self.active, END, NOT_ACTING)
        deciding = self.active & ~self._complete()[:, None]
        self._decide(deciding, actions)
        observations = np.full(actions.shape, NOT_ACTING, dtype=np.int64)
        scouting = self.active & (actions != END)
        for g, group in enumerate(self.groups):
            self._observe_and_update(g, group, scouting, actions, observations)
        acted = self.active.copy()
        self.active &= actions != END  # eq. (11)
        self._agree(scouting)
        self.steps_taken[acted] += 1
        self.active &= self.steps_taken < self.scenario.options.max_steps  # the step cap
        self.t[running] += 1
        self._record(np.flatnonzero(running), actions, observations)

    def _complete(self) -> np.ndarray:
        """Eq. (12) per mission on the counts N_w of the active agents (A-005, A-061)."""
        scenario = self.scenario
        eta = len(scenario.starts)
        cells = (np.arange(len(self.active))[:, None] * eta + scenario.layout.subenv)[self.active]
        counts = np.bincount(cells, minlength=len(self.active) * eta).reshape(-1, eta)  # eq. (10)
        initial = scenario.layout.initial_counts
        if scenario.options.reading == "equation":
            return np.any(counts < scenario.options.l, axis=1)
        if scenario.options.reading == "example":
            return np.any(initial - counts >= scenario.options.l, axis=1)
        return np.any(2 * counts < initial, axis=1)

    def _decide(self, deciding: np.ndarray, actions: np.ndarray) -> None:
        """π_i of eq. (2) for every deciding agent, batched per (group, team member); the earliest
        failing (mission, agent) raises as the reference loop would."""
        failures: list[tuple[int, int, PolicyError]] = []
        for g, group in enumerate(self.groups):
            rules = self.scenario.rules
            for rule_agents in _by_rule(group.agents, rules):
                positions = np.searchsorted(group.agents, rule_agents)
                missions, k = np.nonzero(deciding[:, rule_agents])
                if missions.size == 0:
                    continue
                agents = rule_agents[k]
                chosen, failed = self._act(rules[agents[0]], group, g, missions, positions[k], agents)
                actions[missions, agents] = chosen
                failures.extend(failed)
        if failures:
            m, _, error = min(failures, key=lambda f: (f[0], f[1]))
            raise PolicyError(f"mission {m}: {error}") from error

    def _act(
        self,
        rule: DecisionRule,
        group: _Group,
        g: int,
        missions: np.ndarray,
        positions: np.ndarray,
        agents: np.ndarray,
    ) -> tuple[np.ndarray, list[tuple[int, int, PolicyError]]]:
        scenario, model = self.scenario, group.model
        beliefs = self.beliefs[g][missions, positions]
        locations = self.locations[missions, agents]
        local = scenario.layout.local[agents]
        n_local = scenario.layout.initial_counts[scenario.layout.subenv[agents]]
        if type(rule) is Greedy:
            return np.argmax(_reward(model.n_rooms, beliefs, locations, local, n_local), axis=1), []
        network = _network(rule, model)
        if network is not None:
            size = cast(QPolicy, rule).pse_rooms  # _network finds a network only behind a QPolicy
            q = network.forward_rows(_input_vectors(model.n_rooms, locations, beliefs, size))  # bitwise rows
            chosen = np.argmax(q[:, : model.n_actions], axis=1)  # ASRP, eq. (7)
            suspect = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
        else:
            chosen, suspect = np.zeros(len(agents), dtype=np.int64), np.arange(len(agents))
        failures = []
        for row in suspect:  # rules without a batched form, and rows the batch cannot vouch for
            try:
                chosen[row] = decide(
                    rule,
                    model,
                    int(locations[row]),
                    beliefs[row],
                    int(local[row]),
                    int(n_local[row]),
                    agent=int(agents[row]),
                    step=int(self.t[missions[row]]) + 1,
                )
            except PolicyError as error:
                failures.append((int(missions[row]), int(agents[row]), error))
        return chosen, failures

    def _observe_and_update(
        self, g: int, group: _Group, scouting: np.ndarray, actions: np.ndarray, observations: np.ndarray
    ) -> None:
        missions, k = np.nonzero(scouting[:, group.agents])
        agents = group.agents[k]
        chosen = actions[missions, agents]
        states = self.true_states[missions, self.scenario.layout.subenv[agents]]
        u = self.uniforms[missions, self.t[missions], agents]
        observed = _sample_observations(states, chosen, u)
        observations[missions, agents] = observed
        self.locations[missions, agents] = chosen - 1
        # Sampled observations always have positive probability (every scout likelihood is > 0).
        self.beliefs[g][missions, k], _ = _belief_update(
            group.model.n_rooms, self.beliefs[g][missions, k], chosen, observed
        )

    def _agree(self, observed: np.ndarray) -> None:
        """Consensus of each sub-environment's observing agents (§II-C, A-063), all missions at once."""
        if self.scenario.options.consensus == "none":
            return
        for g, group in enumerate(self.groups):
            members = observed[:, group.agents][:, group.slots] & group.filled  # (M, W, width)
            missions, k = np.nonzero(members.sum(axis=2) >= 2)
            if missions.size == 0:
                continue
            slots, taking_part = group.slots[k], members[missions, k]
            stacks = self.beliefs[g][missions[:, None], slots]
            if self.scenario.options.consensus == "nb":
                components = 1 + self.locations[missions[:, None], group.agents[slots]]
                common = _novelty_biased(stacks, components, taking_part, _FOCUS_WEIGHT)
                row, column = np.nonzero(taking_part)
                self.beliefs[g][missions[row], slots[row, column]] = common[row]
            else:
                for p in range(len(missions)):
                    chosen = slots[p, taking_part[p]]
                    stacked = self.beliefs[g][missions[p], chosen]
                    adjacency = ~np.eye(len(chosen), dtype=bool)
                    self.beliefs[g][missions[p], chosen] = average_consensus(stacked, adjacency).beliefs

    def _record(self, missions: np.ndarray, actions: np.ndarray, observations: np.ndarray) -> None:
        beliefs = self._agent_beliefs(missions) if self.scenario.options.keep_beliefs else None
        rows = zip(actions[missions].tolist(), observations[missions].tolist(), strict=True)
        for p, (m, (acted, observed)) in enumerate(zip(missions.tolist(), rows, strict=True)):
            held = None if beliefs is None else beliefs[p]
            self.traces[m].append(StepRecord(tuple(acted), tuple(observed), held))

    def _agent_beliefs(self, missions: np.ndarray) -> list[tuple[tuple[float, ...], ...]]:
        """Every agent's belief as tuples, in agent order, for each given mission (one ``tolist`` per
        group; the groups' rows are put in agent order by ``self.order``)."""
        per_group = [self.beliefs[g][missions].tolist() for g in range(len(self.groups))]
        out = []
        for p in range(len(missions)):
            rows = [row for group_rows in per_group for row in group_rows[p]]
            out.append(tuple(tuple(rows[k]) for k in self.order))
        return out

    # -- outcome -------------------------------------------------------------------------------------------
    def records(self) -> list[MissionRecord]:
        """Each finished mission's record; the claim as in the reference (A-062)."""
        confidence = np.zeros(self.active.shape)
        rooms = np.zeros(self.active.shape, dtype=np.int64)
        for g, group in enumerate(self.groups):
            beliefs = self.beliefs[g]
            confidence[:, group.agents] = _confidence(beliefs)
            rooms[:, group.agents] = np.argmax(beliefs[:, :, 1:], axis=2)
        scenario = self.scenario
        out = []
        for m, fire in enumerate(self.fires.tolist()):
            best = int(np.argmax(confidence[m]))
            claimant = best if confidence[m, best] > 0.0 else None
            claimed = (
                None
                if claimant is None
                else int(scenario.starts[scenario.layout.subenv[best]] + rooms[m, best])
            )
            trace = self.traces[m]
            out.append(MissionRecord.of(scenario.layout, scenario.options, fire, (claimant, claimed), trace))
        return out


def _draw(scenario: _Scenario, rngs: Sequence[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
    """Per mission, exactly the reference's draws: the fire's room (A-065), then the (max_steps, r)
    uniforms."""
    fires, uniforms = [], []
    for k, rng in enumerate(rngs):
        if not isinstance(rng, np.random.Generator):
            fail(f"rngs[{k}]", rng, "must be a numpy.random.Generator", TypeError)
        fires.append(int(rng.integers(scenario.layout.n_rooms)))
        uniforms.append(rng.random((scenario.options.max_steps, scenario.layout.n_agents)))
    empty = np.zeros((0, scenario.options.max_steps, scenario.layout.n_agents))
    return np.array(fires, dtype=np.int64), np.array(uniforms) if uniforms else empty


def _by_rule(agents: np.ndarray, rules: Sequence[DecisionRule]) -> list[np.ndarray]:
    """The given agents split by the decision-rule object they use, in order of first use."""
    keys = [id(rules[i]) for i in agents.tolist()]
    return [agents[[k == key for k in keys]] for key in dict.fromkeys(keys)]


def _network(rule: DecisionRule, model: FireSearch) -> QNetwork | None:
    """The QNetwork behind a QPolicy, when the batch can evaluate it exactly as the policy would."""
    if type(rule) is not QPolicy or model.n_rooms > rule.pse_rooms:
        return None
    q = rule.q_function  # the network itself or its bound forward; subclasses may compute otherwise
    network = q if type(q) is QNetwork else getattr(q, "__self__", None)
    if type(network) is not QNetwork or (q is not network and cast(Any, q).__func__ is not QNetwork.forward):
        return None
    size = rule.pse_rooms + 1
    return network if network.layer_sizes[0] == 2 * size and network.n_outputs == size else None


def _confidence(b: np.ndarray) -> np.ndarray:
    """:meth:`FireSearch.confidence` over the last axis: top / second, +inf if the second is 0, 0 when
    ``u`` leads (A-043)."""
    u_leads = b[..., 0] >= b[..., 1:].max(axis=-1)
    top_two = -np.partition(-b, 1, axis=-1)[..., :2]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(top_two[..., 1] == 0.0, np.inf, top_two[..., 0] / top_two[..., 1])
    return np.where(u_leads, 0.0, ratio)


def run_missions(
    n_rooms: int, n_agents: int, team: Sequence[Any], rngs: Sequence[np.random.Generator], **options: Any
) -> list[MissionRecord]:
    """The vectorised twin of :func:`refimpl.mission.run_mission`: one mission per generator, all at once.

    ``options`` as for :class:`refimpl.mission.Mission` (not ``rng``/``replay``). Record k equals
    ``run_mission(n_rooms, n_agents, team, rng=rngs[k], **options)`` (A-090): each mission draws from
    its generator as the reference does. Greedy and QNetwork-backed QPolicy members are batched; other
    rules are asked agent by agent. A failing policy raises ``PolicyError`` for the earliest step,
    lowest mission and agent (A-092).
    """
    for name in ("rng", "replay"):
        if name in options:
            rule = "is not an option of run_missions (pass one generator per mission in rngs)"
            fail(name, options[name], rule, TypeError)
    if isinstance(rngs, (str, bytes)) or not isinstance(rngs, Sequence):
        fail("rngs", rngs, "must be a sequence of numpy.random.Generator", TypeError)
    missions = _Missions(_scenario(n_rooms, n_agents, team, options), rngs)
    while missions.active.any():
        missions.step()
    return missions.records()


def evaluate_many(
    n_rooms: int, n_agents: int, team: Sequence[Any], *, missions: int = 100, seed: int = 0, **options: Any
) -> Evaluation:
    """:func:`refimpl.evaluation.evaluate` run by the twin: the same generators, records and summary."""
    return summarise(run_missions(n_rooms, n_agents, team, mission_generators(seed, missions), **options))
