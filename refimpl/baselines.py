"""§IV-A: the greedy baseline BM.

BM picks, for its own location and the common belief, the action of highest immediate reward R(b, a)
(the reward of [1], :meth:`refimpl.firesearch.FireSearch.reward`). It needs no training, but it works on
the whole building (one environment of n rooms), so each decision costs O(n) (O(n log n) for ranking).
"""

from __future__ import annotations

from dataclasses import dataclass

from numpy.typing import ArrayLike

from .firesearch import FireSearch
from .policies import check_model

__all__ = ["Greedy"]


@dataclass(frozen=True)
class Greedy:
    """BM of §IV-A: a = argmax_a R(b, a) over every action of the agent's environment; ties to the lowest
    action index (A-041)."""

    def act(self, model: FireSearch, location: int, belief: ArrayLike, agent: int, n_agents: int) -> int:
        return check_model(model).greedy_action(belief, location, agent, n_agents)
