"""The fast twin of the reference: the same results, bitwise, for many rows, missions or episodes at once.

One naming convention: the twin of the reference function ``f`` is ``f_batched`` (the twin of
:meth:`FireSearch.belief_update` is :func:`belief_update_batched`, of :func:`refimpl.mission.run_mission`
:func:`run_mission_batched`, of :func:`refimpl.learning.train` :func:`train_batched`). Its results equal
the reference's bit for bit (A-090); the reference never imports this package.

- :mod:`refimpl.fast.model` — the fire-search model of §IV, row by row;
- :mod:`refimpl.fast.consensus` — the novelty-biased rule of §II-C, row by row;
- :mod:`refimpl.fast.mission` — the mission loop (§III over §IV), many missions at once, and
  :mod:`refimpl.fast.rules` the decision rules it batches;
- :mod:`refimpl.fast.learning` — training (§II-B), the episodes between two replays at once;
- :mod:`refimpl.fast.kernels` — the unchecked kernels they share, and the layouts that keep numpy on the
  reference's floating-point kernels.
"""

from .consensus import novelty_biased_consensus_batched
from .learning import train_batched, twin_trains
from .mission import evaluate_batched, run_mission_batched, twin_runs
from .model import (
    belief_update_batched,
    greedy_action_batched,
    input_vector_batched,
    reward_batched,
    sample_observation_batched,
)

__all__ = [
    "belief_update_batched",
    "evaluate_batched",
    "greedy_action_batched",
    "input_vector_batched",
    "novelty_biased_consensus_batched",
    "reward_batched",
    "run_mission_batched",
    "sample_observation_batched",
    "train_batched",
    "twin_runs",
    "twin_trains",
]
