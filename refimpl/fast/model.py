"""The fire-search model of §IV, row by row: the checked twins of :class:`refimpl.firesearch.FireSearch`.

Each function takes B rows and returns, row by row, bitwise what the reference method returns for one
(A-090, see :mod:`refimpl.fast.kernels`), under the model's readings (A-180 …: ``drift``, ``rank_ties``,
``home_tours``, ``end_tour``, ``bm_ties``, ``model_20``). No function here has a reference that refuses a
reading (only :meth:`FireSearch.to_pomdp` does, A-183), so none refuses one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import check_int, check_real_array, fail
from ..firesearch import FireSearch
from ..firesearch_values import UNKNOWN
from ..policies import check_model
from .checks import check_agents, check_beliefs, check_indices
from .kernels import (
    belief_update_rows,
    greedy_rows,
    input_vector_rows,
    reward_rows,
    sample_observation_rows,
)

__all__ = [
    "belief_update_batched",
    "greedy_action_batched",
    "input_vector_batched",
    "reward_batched",
    "sample_observation_batched",
]


def belief_update_batched(model: FireSearch, beliefs: Any, actions: Any, observations: Any) -> np.ndarray:
    """:meth:`FireSearch.belief_update` for each row: B beliefs (B, S), actions and observations (B,).

    Bayes filter of §II-A with the model's drift (A-030, A-032; ``drift="per-room"``, A-183); ``end``
    (action 0) keeps the belief (A-033). A row whose observation has probability 0 raises ``ValueError``
    naming the row (A-023).
    """
    model = check_model(model)
    b = check_beliefs("beliefs", beliefs, 2, model.n_states)
    actions = check_indices("actions", actions, len(b), model.n_rooms, "0 = end, 1+k = scout room k")
    observations = check_indices("observations", observations, len(b), UNKNOWN, "0 video … 3 unknown")
    updated, totals = belief_update_rows(model, b, actions, observations)
    for i in np.flatnonzero(totals == 0.0)[:1]:
        fail(
            f"observations[{int(i)}]",
            int(observations[i]),
            f"has probability 0 after actions[{int(i)}]={int(actions[i])} (A-033)",
        )
    return updated


def sample_observation_batched(
    model: FireSearch, true_states: Any, actions: Any, uniforms: Any
) -> np.ndarray:
    """:meth:`FireSearch.sample_observation` for each row: inverse-CDF draws from uniforms in [0, 1).

    The sensor (A-033, A-042): the count of cumulative probabilities <= u, which is what
    ``searchsorted(..., side="right")`` returns.
    """
    model = check_model(model)
    u = check_real_array("uniforms", uniforms, ndim=1)
    states = check_indices("true_states", true_states, len(u), model.n_rooms, "0 = u, 1+k = fire in room k")
    actions = check_indices("actions", actions, len(u), model.n_rooms, "0 = end, 1+k = scout room k")
    outside = np.flatnonzero((u < 0.0) | (u >= 1.0))
    if outside.size:
        fail(f"uniforms[{int(outside[0])}]", float(u[outside[0]]), "must lie in [0, 1)")
    return sample_observation_rows(states, actions, u)


def input_vector_batched(model: FireSearch, locations: Any, beliefs: Any, size: int) -> np.ndarray:
    """:meth:`FireSearch.input_vector` for each row, shape (B, 2(size+1)); the input of A-008."""
    model = check_model(model)
    b = check_beliefs("beliefs", beliefs, 2, model.n_states)
    locations = check_indices("locations", locations, len(b), model.home, "rooms 0 … Δ−1, home Δ")
    size = check_int("size", size, minimum=model.n_rooms)
    return input_vector_rows(model.n_rooms, locations, b, size)


def reward_batched(model: FireSearch, beliefs: Any, locations: Any, agent: Any, n_agents: Any) -> np.ndarray:
    """:meth:`FireSearch.reward` for each row, shape (B, Δ+1): ``end`` first, then scout room k at 1+k.

    The reward, K = 3: dense ranks with the 1e-4 tolerance (A-034; chained, A-184), the case by ``u``
    leading and by the largest / second largest ratio (A-035 … A-037), the own-room penalty (A-040), the
    tour term (A-038, A-039; home rows, A-181) and on ``end`` (A-182), or the 20-room model (A-186).
    ``agent`` and ``n_agents`` are ints or (B,) arrays.
    """
    model = check_model(model)
    b = check_beliefs("beliefs", beliefs, 2, model.n_states)
    locations = check_indices("locations", locations, len(b), model.home, "rooms 0 … Δ−1, home Δ")
    agents, team = check_agents(agent, n_agents, len(b))
    return reward_rows(model, b, locations, agents, team)


def greedy_action_batched(
    model: FireSearch, beliefs: Any, locations: Any, agent: Any, n_agents: Any
) -> np.ndarray:
    """BM (§IV-A) for each row: argmax of :func:`reward_batched`, ties to the lowest index (A-041) or to
    the last maximal action under ``bm_ties="last"`` (A-185)."""
    return greedy_rows(model, reward_batched(model, beliefs, locations, agent, n_agents))
