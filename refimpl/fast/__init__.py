"""The fast twin of the reference: the same results, bitwise, for many missions or episodes at once.

One naming convention: the twin of the reference function ``f`` is ``f_batched`` (the twin of
:func:`refimpl.mission.run_mission` is :func:`run_mission_batched`, of :func:`refimpl.learning.train`
:func:`train_batched`). Its results equal the reference's bit for bit (A-090); the reference never imports
this package.

- :mod:`refimpl.fast.mission` — the mission loop (§III over §IV), many missions at once, and
  :mod:`refimpl.fast.rules` the decision rules it batches;
- :mod:`refimpl.fast.learning` — training (§II-B), the episodes between two replays at once;
- :mod:`refimpl.fast.kernels` — the unchecked kernels they share (the model of §IV and the NB rule of
  §II-C, row by row), and the layouts that keep numpy on the reference's floating-point kernels; each is
  held bitwise to its reference method by tests/test_fast.py.
"""

from .learning import train_batched
from .mission import evaluate_batched, run_mission_batched, twin_can_run

__all__ = ["evaluate_batched", "run_mission_batched", "train_batched", "twin_can_run"]
