"""§IV: the fire-search case study — one sub-environment's model and the reward of [1].

The seed paper says only that the sensing, transition and reward models are "same as in [1] and [22]";
the numbers here are those of docs/case-study-model.md, which gives each one's source (the authors'
companion code of [1] or refimpl's own choice). Every open passage is an ambiguity-register entry
(A-030 … A-046, A-180 …) named where the code depends on it. Where the companion code does something else,
the model takes a named reading (the fields of :class:`FireSearch`, listed in :mod:`refimpl.readings`);
the defaults are the ``paper`` profile.

Conventions for one (sub-)environment of Δ = ``n_rooms`` ≥ 1 rooms (Python room k = the paper's room k+1):

- Hidden fire variable, belief and true state: index 0 = ``u`` (no fire in this sub-environment),
  index 1+k = fire in room k. The belief has Δ+1 entries.
- Agent location (fully observable, not part of the belief): 0 … Δ−1 = rooms, Δ = home ``h`` (start).
- Actions: 0 = ``end``, 1+k = scout room k (``end`` first, so Eq. (7)'s truncation keeps it: A-007).
- Observations: 0 video, 1 thermal, 2 none, 3 unknown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, check_probability_vector, check_real_array, fail
from .firesearch20 import CASES_20, tour_row_20
from .firesearch_values import (
    BM_TIES,
    COMPANION_HOME_STARTS,
    DETECTION,
    DRIFTS,
    END,
    END_OBSERVATION,
    END_TOUR_HOME,
    END_TOURS,
    FIRE_LEAK,
    GAMMA,
    HOME_TOURS,
    INITIAL_ROOMS,
    INITIAL_U,
    LOW_CONFIDENCE,
    MODELS_20,
    NEARLY_SURE,
    NO_FIRE,
    OBSERVATIONS,
    OWN_ROOM_PENALTY,
    RANK_TIES,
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
    UNKNOWN,
    BMTies,
    Drift,
    EndTour,
    HomeTours,
    K,
    Model20,
    RankTies,
    RewardCase,
)
from .pomdp import POMDP

__all__ = [
    "BM_TIES",
    "DRIFTS",
    "END",
    "END_TOURS",
    "HOME_TOURS",
    "MODELS_20",
    "OBSERVATIONS",
    "RANK_TIES",
    "FireSearch",
]

_MODEL_READINGS = {
    "drift": DRIFTS,
    "rank_ties": RANK_TIES,
    "home_tours": HOME_TOURS,
    "end_tour": END_TOURS,
    "bm_ties": BM_TIES,
    "model_20": MODELS_20,
}


@dataclass(frozen=True)
class FireSearch:
    """One fire-search (sub-)environment of ``n_rooms`` = Δ ≥ 1 rooms (§IV; docs/case-study-model.md).

    The other fields are the model's readings (defaults: the ``paper`` profile): ``drift`` (A-183),
    ``rank_ties`` (A-184), ``home_tours`` (A-181), ``end_tour`` (A-182), ``bm_ties`` (A-185) and
    ``model_20`` (A-186: the companion's own 20-room model when Δ = 20, :mod:`refimpl.firesearch20`).
    """

    n_rooms: int
    drift: Drift | str = "fraction"  # each checked against its tuple of values
    rank_ties: RankTies | str = "anchored"
    home_tours: HomeTours | str = "spread"
    end_tour: EndTour | str = "none"
    bm_ties: BMTies | str = "lowest"
    model_20: Model20 | str = "general"

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_rooms", check_int("n_rooms", self.n_rooms, minimum=1))
        for name, allowed in _MODEL_READINGS.items():
            if getattr(self, name) not in allowed:
                fail(name, getattr(self, name), f"must be one of {allowed}")

    @property
    def readings(self) -> dict[str, str]:
        """This model's readings, by name."""
        return {name: getattr(self, name) for name in _MODEL_READINGS}

    @property
    def companion_20(self) -> bool:
        """Whether the companion code's own 20-room model applies (``model_20="companion"``, Δ = 20)."""
        return self.model_20 == "companion" and self.n_rooms == 20

    @property
    def n_states(self) -> int:
        """Number of values of the fire variable, Δ+1 (``u`` and one per room)."""
        return self.n_rooms + 1

    @property
    def n_actions(self) -> int:
        """Number of actions, Δ+1 (``end`` and one scout per room)."""
        return self.n_rooms + 1

    @property
    def home(self) -> int:
        """Location index of home ``h``, Δ."""
        return self.n_rooms

    # --- argument checks -------------------------------------------------------------------------

    def _belief(self, belief: ArrayLike) -> np.ndarray:
        b = check_probability_vector("belief", belief)
        if b.size != self.n_states:
            fail("belief", belief, f"must have length n_rooms + 1 = {self.n_states}, got {b.size}")
        return b

    @staticmethod
    def _index(name: str, value: int, upper: int, meaning: str) -> int:
        value = check_int(name, value, minimum=0)
        if value > upper:
            fail(name, value, f"must be <= {upper} ({meaning})")
        return value

    def _location(self, location: int) -> int:
        return self._index("location", location, self.home, "rooms 0 … Δ−1, home Δ")

    def _action(self, action: int) -> int:
        return self._index("action", action, self.n_rooms, "0 = end, 1+k = scout room k")

    def _state(self, true_state: int) -> int:
        return self._index("true_state", true_state, self.n_rooms, "0 = u, 1+k = fire in room k")

    @staticmethod
    def _team(agent: int, n_agents: int) -> tuple[int, int]:
        n_agents = check_int("n_agents", n_agents, minimum=1)
        agent = FireSearch._index("agent", agent, n_agents - 1, f"agents of n_agents={n_agents}")
        return agent, n_agents

    # --- model -----------------------------------------------------------------------------------

    def initial_belief(self) -> np.ndarray:
        """The belief every agent starts with: ``u`` = 0.5, the rooms share 0.5 evenly.

        docs/case-study-model.md, "Initial belief" (0.05 per room at Δ = 10, 0.025 at Δ = 20 in the
        companion code), generalised to every Δ ≥ 1 (A-031).
        """
        belief = np.full(self.n_states, INITIAL_ROOMS / self.n_rooms)
        belief[0] = INITIAL_U
        return belief

    def transition_matrix(self) -> np.ndarray:
        """The fire variable's transition T[s, s'] under every scout action, as an S×S array.

        docs/case-study-model.md, "Transition": ``u`` stays with 0.7 and moves to each room with 0.3/Δ;
        a fire stays (A-030, A-032). Under ``drift="per-room"`` the companion code's table: 0.03 to
        each room at every Δ, and a fire leaks 1e-9 to every other value; its rows need not sum to 1
        (the filter normalises), so that table is not a stochastic matrix (A-183). Small Δ only.
        """
        if self.drift == "per-room":
            matrix = np.full((self.n_states, self.n_states), FIRE_LEAK)
            np.fill_diagonal(matrix, 1.0 - FIRE_LEAK)
            matrix[0, 0] = U_STAY
            matrix[0, 1:] = U_TO_ROOM
            return matrix
        matrix = np.eye(self.n_states)
        matrix[0, 0] = U_STAY
        matrix[0, 1:] = U_SPREAD / self.n_rooms
        return matrix

    def predict(self, belief: ArrayLike) -> np.ndarray:
        """Prediction step Σ_s T(s' | s) b(s) of the Bayes filter for a scout action, in O(Δ).

        docs/case-study-model.md, "Belief update", with the drift of :meth:`transition_matrix`
        (A-030, A-032, A-183); under ``drift="per-room"`` the result is not normalised.
        """
        return self._predict(self._belief(belief))

    def _predict(self, b: np.ndarray) -> np.ndarray:
        if self.drift == "per-room":
            rooms = b[1:]
            predicted = np.empty_like(b)
            predicted[0] = U_STAY * b[0] + FIRE_LEAK * rooms.sum()
            predicted[1:] = U_TO_ROOM * b[0] + (1.0 - FIRE_LEAK) * rooms + FIRE_LEAK * (b[1:].sum() - rooms)
            return predicted
        predicted = b + (U_SPREAD / self.n_rooms) * b[0]
        predicted[0] = U_STAY * b[0]
        return predicted

    def _likelihood(self, action: int, observation: int) -> np.ndarray:
        if action == END:
            return np.full(self.n_states, END_OBSERVATION[observation])
        likelihood = np.full(self.n_states, NO_FIRE[observation])
        likelihood[action] = DETECTION[observation]  # scout 1+k looks at fire value 1+k
        return likelihood

    def observation_probabilities(self, true_state: int, action: int) -> np.ndarray:
        """P(o | true_state, action) over (video, thermal, none, unknown), shape (4,).

        docs/case-study-model.md, "Sensor": after scouting room k, :data:`DETECTION` if the fire is in
        room k, else :data:`NO_FIRE`; after ``end``, :data:`END_OBSERVATION` (A-033). One sensor for
        all agents (A-046).
        """
        true_state, action = self._state(true_state), self._action(action)
        if action == END:
            return np.array(END_OBSERVATION)
        return np.array(DETECTION if true_state == action else NO_FIRE)

    def belief_update(self, belief: ArrayLike, action: int, observation: int) -> np.ndarray:
        """Bayes filter b'(s') ∝ O(o | s', a) Σ_s T(s' | s, a) b(s), normalised, in O(Δ).

        §II-A; docs/case-study-model.md, "Belief update". Scout actions predict with the drift (A-030,
        A-032, A-183); ``end`` leaves the belief as it is and can only be followed by ``unknown``
        (A-033). An observation of probability 0 under the belief raises ``ValueError`` (A-023).
        """
        b = self._belief(belief)
        action = self._action(action)
        observation = self._index("observation", observation, UNKNOWN, "0 video … 3 unknown")
        prior = b if action == END else self._predict(b)
        joint = self._likelihood(action, observation) * prior
        total = float(joint.sum())
        if total == 0.0:
            fail("observation", observation, f"has probability 0 after action={action} (A-033)")
        return joint / total

    def to_pomdp(self) -> POMDP:
        """This model's hidden part as a tabular :class:`refimpl.pomdp.POMDP` (Eq. (1), §II-A).

        States are the fire values, actions ``end`` and the scouts, observations the four sensor
        readings; R is None because the reward of [1] depends on the belief (A-045). The arrays are
        (Δ+1)² per action, so this is only sensible for small Δ; :meth:`belief_update` is the O(Δ) twin.
        Under ``drift="per-room"`` T is not stochastic, so no POMDP exists (A-183): ``ValueError``.
        """
        if self.drift == "per-room":
            fail("drift", self.drift, "gives rows of T that do not sum to 1: no tabular POMDP (A-183)")
        transitions = np.empty((self.n_actions, self.n_states, self.n_states))
        transitions[END] = np.eye(self.n_states)
        transitions[1:] = self.transition_matrix()
        observations = np.empty((self.n_actions, self.n_states, len(OBSERVATIONS)))
        for action in range(self.n_actions):
            for o in range(len(OBSERVATIONS)):
                observations[action, :, o] = self._likelihood(action, o)
        rooms = range(1, self.n_rooms + 1)  # the paper's 1-based names
        return POMDP(
            ("u", *(f"f{k}" for k in rooms)),
            ("end", *(f"scout_{k}" for k in rooms)),
            OBSERVATIONS,
            transitions,
            observations,
            None,
            GAMMA,
        )

    def sample_observation(self, true_state: int, action: int, u: float) -> int:
        """The observation whose cumulative-probability interval holds the uniform draw ``u`` ∈ [0, 1).

        Inverse-CDF sampling of :meth:`observation_probabilities`: o is the first index whose
        cumulative probability exceeds ``u`` (searchsorted, side="right"), so an observation of
        probability 0 is never drawn (A-042). The caller draws ``u`` from its own Generator.
        """
        probabilities = self.observation_probabilities(true_state, action)
        draw = float(check_real_array("u", u, ndim=0))
        if not 0.0 <= draw < 1.0:
            fail("u", u, "must lie in [0, 1)")
        return int(np.searchsorted(np.cumsum(probabilities), draw, side="right"))

    def input_vector(self, location: int, belief: ArrayLike, size: int | None = None) -> np.ndarray:
        """The policy input: one-hot location (``size``+1 slots) then the belief (``size``+1 slots).

        docs/case-study-model.md, "Q-network" (22 values at Δ = 10). ``size`` (default Δ, must be ≥ Δ)
        is the PSE's room count: rooms take slots 0 … Δ−1 and home slot ``size``; the belief (``u``
        then rooms) is padded with zeros for the absent rooms (A-008).
        """
        location = self._location(location)
        b = self._belief(belief)
        size = self.n_rooms if size is None else check_int("size", size, minimum=self.n_rooms)
        vector = np.zeros(2 * (size + 1))
        vector[location if location < self.home else size] = 1.0
        vector[size + 1 : size + 1 + self.n_states] = b
        return vector

    # --- reward of [1] ---------------------------------------------------------------------------

    def tour_row(self, location: int, agent: int, n_agents: int) -> np.ndarray:
        """Tour scores (Δ,) of agent ``agent`` of ``n_agents`` standing at ``location``, in O(Δ).

        docs/case-study-model.md, "Tour term", generalised (A-039): direction d = +1 for even agents,
        −1 for odd ones; from room k the rooms k+d … k+4d (mod Δ) score 6, 3, 2, 1; from home the rooms
        s, s+d, s+2d, s+3d with s = (agent·Δ) // n_agents (``home_tours="spread"``) or, at Δ = 10 for
        agents 0–2, s = room 1, 10, 4 as in the companion tables (``"companion"``, A-181). Where rooms
        coincide the higher score stays; the own room scores 0. The 20-room model has its own (A-186).
        """
        location = self._location(location)
        agent, n_agents = self._team(agent, n_agents)
        if self.companion_20:
            return tour_row_20(location, agent)
        step = 1 if agent % 2 == 0 else -1
        if location == self.home:
            start, first = (agent * self.n_rooms) // n_agents, 0
            if self.home_tours == "companion" and self.n_rooms == 10 and agent < len(COMPANION_HOME_STARTS):
                start = COMPANION_HOME_STARTS[agent]
        else:
            start, first = location, 1
        row = np.zeros(self.n_rooms, dtype=np.int64)
        for offset in reversed(range(len(TOUR_SCORES))):  # higher scores written last, so they stay
            row[(start + step * (first + offset)) % self.n_rooms] = TOUR_SCORES[offset]
        if location != self.home:
            row[location] = 0
        return row

    def tour_table(self, agent: int, n_agents: int) -> np.ndarray:
        """All tour rows of one agent, shape (Δ+1, Δ): rows are locations (rooms, then home).

        docs/case-study-model.md, "Tour term"; see :meth:`tour_row` (A-039). Holds (Δ+1)·Δ entries:
        for small Δ only.
        """
        return np.stack([self.tour_row(location, agent, n_agents) for location in range(self.home + 1)])

    def room_ranks(self, belief: ArrayLike, depth: int = K) -> np.ndarray:
        """Rank (1 … ``depth``) of each room's belief, highest first; 0 below rank ``depth``, shape (Δ,).

        docs/case-study-model.md, "Reward": rooms only (``u`` excluded) are sorted by belief (stable).
        ``rank_ties="anchored"`` (A-034): a rank holds every room within 1e-4 of the rank's first
        (highest) value. ``"chained"`` (the companion code, A-184): a room shares the rank of the room
        sorted just before it when it lies less than 1e-4 below it. Dense ranks either way. O(Δ log Δ).
        """
        rooms = self._belief(belief)[1:]
        order = np.argsort(-rooms, kind="stable")
        ordered = rooms[order]
        if self.rank_ties == "chained":
            sorted_ranks = np.ones(self.n_rooms, dtype=np.int64)
            sorted_ranks[1:] += np.cumsum(ordered[:-1] - ordered[1:] >= RANK_TOLERANCE)
            sorted_ranks[sorted_ranks > depth] = 0
        else:
            sorted_ranks = np.zeros(self.n_rooms, dtype=np.int64)
            start = 0
            for rank in range(1, depth + 1):
                if start == self.n_rooms:
                    break
                gaps = ordered[start] - ordered[start:]  # non-decreasing
                stop = start + int(np.searchsorted(gaps, RANK_TOLERANCE, side="right"))
                sorted_ranks[start:stop] = rank
                start = stop
        ranks = np.empty_like(sorted_ranks)
        ranks[order] = sorted_ranks
        return ranks

    def u_leads(self, belief: ArrayLike) -> bool:
        """Whether ``u`` is the largest belief entry; a room tying with ``u`` does not lead (A-036)."""
        b = self._belief(belief)
        return bool(b[0] >= b[1:].max())

    @staticmethod
    def _ratio(b: np.ndarray) -> float:
        top, second = np.sort(b)[-1:-3:-1]
        return float("inf") if second == 0.0 else float(top / second)

    def reward_case(self, belief: ArrayLike) -> RewardCase:
        """Which of the four cases of the reward of [1] applies to ``belief``.

        docs/case-study-model.md, "Reward": :data:`U_LEADS` if ``u`` leads (A-036); otherwise by
        c = largest / second largest entry of the whole belief (A-035): c < 0.667·K → :data:`SEARCH`,
        c < K → :data:`NEARLY_SURE`, else :data:`SURE` (A-037). The 20-room model has its own values
        for the same four cases (A-186).
        """
        b = self._belief(belief)
        cases = CASES_20 if self.companion_20 else (U_LEADS, SEARCH, NEARLY_SURE, SURE)
        if self.u_leads(b):
            return cases[0]
        c = self._ratio(b)
        if c < LOW_CONFIDENCE:
            return cases[1]
        return cases[2] if c < K else cases[3]

    def reward(self, belief: ArrayLike, location: int, agent: int, n_agents: int) -> np.ndarray:
        """R(b, a) of [1] for every action a, shape (Δ+1,): ``end`` first, then scout room k at 1+k.

        docs/case-study-model.md, "Reward" (latest version), K = 3: the case's value for ``end`` and
        for each room by its rank (:meth:`room_ranks`, A-034/A-184), rooms outside the case's ranks get
        its "other" value; scouting the room the agent stands in adds −500 (A-040); while ``u`` leads
        each room adds 10 × its tour score, or −10 where that score is 0 (A-038, A-039), and under
        ``end_tour="added"`` so does ``end``: −1000 at home, −10 in a room (A-182). O(Δ log Δ).
        """
        b = self._belief(belief)
        location = self._location(location)
        agent, n_agents = self._team(agent, n_agents)
        case = self.reward_case(b)
        depth = max(len(case.ranks), 1)
        by_rank = np.array([case.other, *case.ranks, *[case.other] * (depth - len(case.ranks))])
        rewards = np.empty(self.n_actions)
        rewards[END] = case.end
        rewards[1:] = by_rank[self.room_ranks(b, depth)] if case.ranks else 0.0
        if location != self.home:
            rewards[1 + location] += OWN_ROOM_PENALTY
        if self.u_leads(b):
            tour = self.tour_row(location, agent, n_agents)
            rewards[1:] += np.where(tour > 0, TOUR_WEIGHT * tour, TOUR_MISS)
            if self.end_tour == "added" and not self.companion_20:
                rewards[END] += TOUR_WEIGHT * END_TOUR_HOME if location == self.home else TOUR_MISS
        return rewards

    def greedy_action(self, belief: ArrayLike, location: int, agent: int, n_agents: int) -> int:
        """The BM baseline's action (§IV-A): argmax of :meth:`reward`; ties to the lowest index
        (``bm_ties="lowest"``, A-041) or to the last maximal action, as the companion code's ``>=`` scan
        does (``"last"``, A-185)."""
        rewards = self.reward(belief, location, agent, n_agents)
        if self.bm_ties == "last":
            return int(self.n_actions - 1 - np.argmax(rewards[::-1]))
        return int(np.argmax(rewards))

    # --- mission outcome -------------------------------------------------------------------------

    def confidence(self, belief: ArrayLike) -> float:
        """Largest / second largest belief entry (+inf when the second is 0); 0.0 when ``u`` leads.

        docs/case-study-model.md, "Success" (A-043: a ``u``-led belief claims no room; the companion's
        extension script divides its ratio by 10 instead, selectable as a success rule, A-187).
        """
        b = self._belief(belief)
        return 0.0 if self.u_leads(b) else self._ratio(b)

    def claimed_room(self, belief: ArrayLike) -> int | None:
        """The room with the largest belief (lowest index on ties), or None when ``u`` leads (A-044)."""
        b = self._belief(belief)
        return None if self.u_leads(b) else int(np.argmax(b[1:]))
