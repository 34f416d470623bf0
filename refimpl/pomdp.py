"""§II-A: the tabular POMDP of Eq. (1), the absolute transition model, and the Bayes belief filter.

Array layout (A-020): ``T[a, s, s'] = P(s' | s, a)`` and ``O[a, s', o] = P(o | s', a)``, where ``s'``
is the state reached by action ``a``. Indices follow the order of the ``states``, ``actions`` and
``observations`` name tuples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from refimpl._validation import check_int, check_probability_vector, check_real_array, fail
from refimpl.products import weighted_sums

__all__ = [
    "POMDP",
    "PROBABILITY_ATOL",
    "absolute_transition_pomdp",
    "belief_update",
    "is_absolute",
    "predict",
]

PROBABILITY_ATOL: float = 1e-9
"""Tolerance on the sum of a probability vector (T rows, O rows, beliefs); A-024."""


def _check_names(name: str, value: Any) -> tuple[str, ...]:
    """Return ``value`` as a tuple of unique non-empty strings (at least one)."""
    if isinstance(value, str) or not isinstance(value, Sequence):
        fail(name, value, "must be a sequence of strings", TypeError)
    names = tuple(value)
    if not names:
        fail(name, value, "must not be empty")
    for label in names:
        if not isinstance(label, str):
            fail(name, value, f"every name must be a str, got {type(label).__name__}", TypeError)
        if not label:
            fail(name, value, "names must be non-empty strings")
    if len(set(names)) != len(names):
        fail(name, value, "names must be unique")
    return names


def _check_stochastic(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return a read-only float64 copy of ``value``: given shape, >= 0, last axis sums to 1."""
    array = check_real_array(name, value, ndim=len(shape))
    if array.shape != shape:
        fail(name, value, f"must have shape {shape}, got {array.shape}")
    if np.any(array < 0):
        fail(name, value, "entries must be >= 0")
    error = np.abs(array.sum(axis=-1) - 1.0)
    if np.any(error > PROBABILITY_ATOL):
        where = tuple(int(i) for i in np.argwhere(error > PROBABILITY_ATOL)[0])
        row = f"{name}[{', '.join(map(str, where))}, :]"
        fail(
            name,
            value,
            f"every row along the last axis must sum to 1 within {PROBABILITY_ATOL:g}; "
            f"{row} sums to {float(array[where].sum())!r}",
        )
    return _frozen_copy(array)


def _frozen_copy(array: np.ndarray) -> np.ndarray:
    copy = np.array(array, dtype=np.float64)
    copy.setflags(write=False)
    return copy


def _check_index(name: str, value: Any, size: int, size_name: str) -> int:
    index = check_int(name, value, minimum=0)
    if index >= size:
        fail(name, index, f"must be < {size_name}={size}")
    return index


def _check_pomdp(pomdp: Any) -> None:
    if not isinstance(pomdp, POMDP):
        fail("pomdp", pomdp, "must be a refimpl.pomdp.POMDP", TypeError)


@dataclass(frozen=True, eq=False)
class POMDP:
    """The tabular POMDP M = (S, A, O, T, R, γ) of Eq. (1), §II-A.

    ``T[a, s, s'] = P(s' | s, a)`` and ``O[a, s', o] = P(o | s', a)`` (A-020). ``R[s, a]`` is the
    tabular reward R(s, a) of Eq. (1), or ``None`` for a model whose reward is defined on beliefs
    elsewhere: the case study of §IV scores a belief and the agent's location (the reward of [1]),
    which no (S, A) table can express, and the belief filter never needs R (A-022). ``gamma`` is the
    discount factor in [0, 1] (A-024).

    Validated on construction; the arrays are stored as read-only float64 copies. T and O rows must
    sum to 1 within ``PROBABILITY_ATOL``. Instances compare by identity.
    """

    states: tuple[str, ...]
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    T: np.ndarray
    O: np.ndarray
    R: np.ndarray | None
    gamma: float

    def __post_init__(self) -> None:
        states = _check_names("states", self.states)
        actions = _check_names("actions", self.actions)
        observations = _check_names("observations", self.observations)
        n_s, n_a, n_o = len(states), len(actions), len(observations)
        fields = {
            "states": states,
            "actions": actions,
            "observations": observations,
            "T": _check_stochastic("T", self.T, (n_a, n_s, n_s)),
            "O": _check_stochastic("O", self.O, (n_a, n_s, n_o)),
            "R": None if self.R is None else _check_reward(self.R, (n_s, n_a)),
            "gamma": _check_gamma(self.gamma),
        }
        for key, value in fields.items():
            object.__setattr__(self, key, value)

    @property
    def n_states(self) -> int:
        """|S|."""
        return len(self.states)

    @property
    def n_actions(self) -> int:
        """|A|."""
        return len(self.actions)

    @property
    def n_observations(self) -> int:
        """|O|."""
        return len(self.observations)


def _check_reward(value: Any, shape: tuple[int, int]) -> np.ndarray:
    array = check_real_array("R", value, ndim=2)
    if array.shape != shape:
        fail("R", value, f"must have shape (n_states, n_actions)={shape}, got {array.shape}")
    return _frozen_copy(array)


def _check_gamma(value: Any) -> float:
    gamma = float(check_real_array("gamma", value, ndim=0))
    if not 0.0 <= gamma <= 1.0:
        fail("gamma", value, "must lie in [0, 1]")
    return gamma


def absolute_transition_pomdp(
    states: Sequence[str],
    actions: Sequence[str],
    observations: Sequence[str],
    T_abs: Any,
    O: Any,
    R: Any,
    gamma: float,
) -> POMDP:
    """Build a POMDP from an absolute transition model ``T_abs[a, s'] = P(s' | a)``, §II-A.

    The absolute model is the relative one with every row ``T[a, s, :]`` equal to ``T_abs[a, :]``
    (A-021). ``T_abs`` has shape (n_actions, n_states) and rows summing to 1.
    """
    shape = (len(_check_names("actions", actions)), len(_check_names("states", states)))
    rows = _check_stochastic("T_abs", T_abs, shape)
    T = np.broadcast_to(rows[:, None, :], (shape[0], shape[1], shape[1]))
    return POMDP(tuple(states), tuple(actions), tuple(observations), T, O, R, gamma)


def is_absolute(pomdp: POMDP, atol: float = 0.0) -> bool:
    """True iff T[a, s, :] is the same for every s (the absolute model of §II-A; A-021).

    Rows count as the same when, for every (a, s'), max_s T[a, s, s'] - min_s T[a, s, s'] <= atol.
    """
    _check_pomdp(pomdp)
    tolerance = float(check_real_array("atol", atol, ndim=0))
    if tolerance < 0:
        fail("atol", atol, "must be >= 0")
    return bool(np.all(np.ptp(pomdp.T, axis=1) <= tolerance))


def predict(belief: Any, action: int, pomdp: POMDP) -> np.ndarray:
    """Prediction step of the Bayes filter: b̄(s') = Σ_s T(s' | s, a) b(s); §II-A, A-023."""
    _check_pomdp(pomdp)
    b = _check_belief(belief, pomdp)
    a = _check_index("action", action, pomdp.n_actions, "n_actions")
    return _predict(b, a, pomdp)


def _predict(b: np.ndarray, a: int, pomdp: POMDP) -> np.ndarray:
    return weighted_sums(b, pomdp.T[a])


def belief_update(belief: Any, action: int, observation: int, pomdp: POMDP) -> np.ndarray:
    """Bayes filter b'(s') ∝ O(o | s', a) Σ_s T(s' | s, a) b(s), normalised by its sum; §II-A.

    ``action`` and ``observation`` are integer indices. An observation of probability zero under
    the predicted belief raises ``ValueError`` (A-023).
    """
    _check_pomdp(pomdp)
    b = _check_belief(belief, pomdp)
    a = _check_index("action", action, pomdp.n_actions, "n_actions")
    o = _check_index("observation", observation, pomdp.n_observations, "n_observations")
    likelihood = pomdp.O[a, :, o]
    peak = float(likelihood.max())
    # Scaling by the largest likelihood first (it cancels in the normalisation) keeps the posterior
    # exact when the likelihoods are tiny, even subnormal.
    joint = (likelihood / peak if peak > 0.0 else likelihood) * _predict(b, a, pomdp)
    evidence = float(joint.sum())
    if evidence <= 0.0:
        fail(
            "observation",
            o,
            f"has probability 0 after action={a} from this belief; Bayes' rule is undefined",
        )
    return joint / evidence


def _check_belief(belief: Any, pomdp: POMDP) -> np.ndarray:
    b = check_probability_vector("belief", belief, atol=PROBABILITY_ATOL)
    if b.size != pomdp.n_states:
        fail("belief", belief, f"must have length n_states={pomdp.n_states}, got {b.size}")
    return b
