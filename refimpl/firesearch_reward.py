"""§IV: the reward of [1] over one fire-search sub-environment, and the greedy baseline BM it defines
(§IV-A): the tour term, the ranks of the rooms' beliefs, the four cases and R(b, a); each number from
docs/case-study-model.md, "Reward" and "Tour term", with its register entry.

:class:`RewardOf1` is the reward half of :class:`refimpl.firesearch.FireSearch`, which inherits it: the
model (drift, sensor, filter, policy input) and its reward are two concerns of one object.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .firesearch20 import CASES_20, tour_row_20
from .firesearch_values import (
    COMPANION_HOME_STARTS,
    END,
    END_TOUR_HOME,
    LOW_CONFIDENCE,
    NEARLY_SURE,
    OWN_ROOM_PENALTY,
    RANK_TOLERANCE,
    SEARCH,
    SURE,
    TOUR_MISS,
    TOUR_SCORES,
    TOUR_WEIGHT,
    U_LEADS,
    K,
    RewardCase,
)

__all__ = ["RewardOf1"]


class RewardOf1:
    """The reward of [1] and BM for a model of ``n_rooms`` rooms with its reward readings (A-034 …
    A-041, A-181, A-182, A-184 … A-186); mixed into :class:`refimpl.firesearch.FireSearch`."""

    n_rooms: int
    rank_ties: str
    home_tours: str
    end_tour: str
    bm_ties: str

    if TYPE_CHECKING:  # provided by FireSearch

        @property
        def home(self) -> int: ...
        @property
        def n_actions(self) -> int: ...
        @property
        def companion_20(self) -> bool: ...
        def _belief(self, belief: ArrayLike) -> np.ndarray: ...
        def _location(self, location: int) -> int: ...
        @staticmethod
        def _team(agent: int, n_agents: int) -> tuple[int, int]: ...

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
