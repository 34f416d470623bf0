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
from .firesearch_reward import RewardOf1
from .firesearch_values import (
    BM_TIES,
    DETECTION,
    DRIFTS,
    END,
    END_OBSERVATION,
    END_TOURS,
    FIRE_LEAK,
    GAMMA,
    HOME_TOURS,
    INITIAL_ROOMS,
    INITIAL_U,
    MODELS_20,
    NO_FIRE,
    OBSERVATIONS,
    RANK_TIES,
    U_SPREAD,
    U_STAY,
    U_TO_ROOM,
    UNKNOWN,
    BMTies,
    Drift,
    EndTour,
    HomeTours,
    Model20,
    RankTies,
)
from .pomdp import POMDP, PROBABILITY_ATOL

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
class FireSearch(RewardOf1):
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
        b = check_probability_vector("belief", belief, atol=PROBABILITY_ATOL)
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
