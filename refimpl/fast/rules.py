"""The decision rules the mission twin evaluates in a batch (§IV-A's BM, and a QNetwork-backed QPolicy:
the PSE input, the Q forward and ASRP, Eq. (7)), said once in :data:`BATCHED`; every other rule is asked
agent by agent, as the reference loop asks it (A-090)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np

from ..baselines import Greedy
from ..firesearch import FireSearch
from ..policies import QPolicy
from ..qnet import QNetwork
from .kernels import forward_rows, greedy_rows, input_vector_rows, reward_rows

__all__ = ["BATCHED"]

Rows = tuple[np.ndarray, np.ndarray]  # the chosen actions, and the rows to ask the rule itself
BatchedRule = Callable[[Any, FireSearch, np.ndarray, np.ndarray, np.ndarray, np.ndarray], Rows | None]


def _greedy_rows(
    rule: Greedy,
    model: FireSearch,
    beliefs: np.ndarray,
    locations: np.ndarray,
    local: np.ndarray,
    n_local: np.ndarray,
) -> Rows:
    """BM (§IV-A) per row: the argmax of the reward under the model's readings, ties by ``bm_ties``
    (A-041, A-185)."""
    rewards = reward_rows(model, beliefs, locations, local, n_local)
    return greedy_rows(model, rewards), np.zeros(0, dtype=np.int64)


def _qpolicy_rows(
    rule: QPolicy,
    model: FireSearch,
    beliefs: np.ndarray,
    locations: np.ndarray,
    local: np.ndarray,
    n_local: np.ndarray,
) -> Rows | None:
    """A QNetwork-backed QPolicy per row: the PSE input (A-008), the Q forward and ASRP (Eq. (7)). Rows
    with a non-finite action value are left to the policy, which reports them; None when the policy's
    q_function is not a plain QNetwork forward."""
    network = _network(rule)
    if network is None:
        return None
    q = forward_rows(network, input_vector_rows(model.n_rooms, locations, beliefs, rule.pse_rooms))
    return np.argmax(q[:, : model.n_actions], axis=1), np.flatnonzero(~np.all(np.isfinite(q), axis=1))


def _network(rule: QPolicy) -> QNetwork | None:
    """The QNetwork behind a QPolicy, when the batch can evaluate it exactly as the policy would."""
    q = rule.q_function  # the network itself or its bound forward; subclasses may compute otherwise
    network = q if type(q) is QNetwork else getattr(q, "__self__", None)
    if type(network) is not QNetwork or (q is not network and cast(Any, q).__func__ is not QNetwork.forward):
        return None
    size = rule.pse_rooms + 1
    return network if network.layer_sizes[0] == 2 * size and network.n_outputs == size else None


BATCHED: dict[type, BatchedRule] = {Greedy: _greedy_rows, QPolicy: _qpolicy_rows}
"""The decision rules the twin evaluates in a batch, by exact type: a subclass may act otherwise, so it is
asked agent by agent like any other rule."""
