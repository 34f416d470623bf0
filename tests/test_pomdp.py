"""Tests for refimpl.pomdp: Eq. (1) and the Bayes filter of §II-A."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.pomdp import (
    POMDP,
    PROBABILITY_ATOL,
    absolute_transition_pomdp,
    belief_update,
    is_absolute,
    predict,
)


def _names(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(n))


def _stochastic(rng: np.random.Generator, shape: tuple[int, ...], sparse: bool) -> np.ndarray:
    """Random rows summing to 1; with ``sparse`` some entries are exactly 0 (never a whole row)."""
    weights = rng.random(shape)
    if sparse:
        weights *= rng.random(shape) < 0.6
        empty = weights.sum(axis=-1) == 0
        weights[empty, 0] = 1.0
    return weights / weights.sum(axis=-1, keepdims=True)


def _random_pomdp(seed: int, sparse: bool = True) -> POMDP:
    rng = np.random.default_rng(seed)
    n_s, n_a, n_o = (int(x) for x in rng.integers(1, 5, size=3))
    return POMDP(
        _names("s", n_s),
        _names("a", n_a),
        _names("o", n_o),
        _stochastic(rng, (n_a, n_s, n_s), sparse),
        _stochastic(rng, (n_a, n_s, n_o), sparse),
        rng.normal(size=(n_s, n_a)),
        float(rng.random()),
    )


def _brute_force_posterior(b, a, o, m: POMDP) -> np.ndarray | None:
    """Bayes by explicit enumeration of P(s, s', o | a); None when P(o | a) = 0."""
    n = m.n_states
    joint = [[b[s] * m.T[a, s, s2] * m.O[a, s2, o] for s2 in range(n)] for s in range(n)]
    marginal = [sum(joint[s][s2] for s in range(n)) for s2 in range(n)]
    evidence = sum(marginal)
    if evidence == 0:
        return None
    return np.array([p / evidence for p in marginal])


def _small_model() -> POMDP:
    return POMDP(
        ("s0", "s1"),
        ("a0",),
        ("o0", "o1"),
        [[[0.9, 0.1], [0.2, 0.8]]],
        [[[0.5, 0.5], [0.1, 0.9]]],
        None,
        0.95,
    )


# --- the Bayes filter ------------------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_belief_update_matches_brute_force_bayes(seed: int, sparse: bool) -> None:
    m = _random_pomdp(seed, sparse)
    rng = np.random.default_rng(seed + 1)
    belief = _stochastic(rng, (m.n_states,), sparse)
    for a in range(m.n_actions):
        for o in range(m.n_observations):
            expected = _brute_force_posterior(belief, a, o, m)
            if expected is None:
                with pytest.raises(ValueError, match=r"observation=.*probability 0"):
                    belief_update(belief, a, o, m)
                continue
            posterior = belief_update(belief, a, o, m)
            np.testing.assert_allclose(posterior, expected, rtol=0, atol=1e-12)
            assert np.all(posterior >= 0)
            assert abs(posterior.sum() - 1.0) <= 1e-12


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_predict_is_the_transition_step(seed: int) -> None:
    m = _random_pomdp(seed)
    belief = _stochastic(np.random.default_rng(seed), (m.n_states,), False)
    for a in range(m.n_actions):
        expected = [sum(belief[s] * m.T[a, s, s2] for s in range(m.n_states)) for s2 in range(m.n_states)]
        np.testing.assert_allclose(predict(belief, a, m), expected, rtol=0, atol=1e-12)


def test_belief_update_worked_example() -> None:
    # predicted = [0.55, 0.45]; likelihood of o1 = [0.5, 0.9]; joint = [0.275, 0.405].
    posterior = belief_update([0.5, 0.5], 0, 1, _small_model())
    np.testing.assert_allclose(posterior, [0.275 / 0.68, 0.405 / 0.68], rtol=0, atol=1e-15)


def test_belief_update_does_not_modify_its_input() -> None:
    belief = np.array([0.5, 0.5])
    belief_update(belief, 0, 0, _small_model())
    assert belief.tolist() == [0.5, 0.5]


def test_hundred_thousand_updates_stay_normalised_and_finite() -> None:
    rng = np.random.default_rng(7)
    m = POMDP(
        ("s0", "s1", "s2"),
        ("a0", "a1"),
        ("o0", "o1", "o2"),
        _stochastic(rng, (2, 3, 3), False),
        _stochastic(rng, (2, 3, 3), False),
        None,
        1.0,
    )
    actions = rng.integers(0, 2, size=100_000)
    observations = rng.integers(0, 3, size=100_000)
    belief = np.full(3, 1 / 3)
    worst = 0.0
    for a, o in zip(actions.tolist(), observations.tolist(), strict=True):
        belief = belief_update(belief, a, o, m)
        worst = max(worst, abs(float(belief.sum()) - 1.0))
    assert worst <= 1e-12
    assert np.all(np.isfinite(belief))
    assert np.all(belief >= 0)


def test_numpy_integer_indices_are_accepted() -> None:
    m = _small_model()
    np.testing.assert_array_equal(
        belief_update([0.5, 0.5], np.int64(0), np.int32(1), m), belief_update([0.5, 0.5], 0, 1, m)
    )


# --- absolute transition model ---------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_absolute_construction_broadcasts_and_is_absolute(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_s, n_a = (int(x) for x in rng.integers(1, 5, size=2))
    t_abs = _stochastic(rng, (n_a, n_s), True)
    m = absolute_transition_pomdp(
        _names("s", n_s), _names("a", n_a), ("o",), t_abs, np.ones((n_a, n_s, 1)), None, 0.5
    )
    for s in range(n_s):
        np.testing.assert_array_equal(m.T[:, s, :], t_abs)
    assert is_absolute(m)
    belief = _stochastic(rng, (n_s,), True)
    for a in range(n_a):  # an absolute model forgets the old belief: b̄ = T_abs[a]
        np.testing.assert_allclose(predict(belief, a, m), t_abs[a], rtol=0, atol=1e-15)


def _grid_move_up() -> POMDP:
    """2x2 grid, cells (row, col) in row-major order; "up" moves to row 0, the top row stays."""
    states = ("(0,0)", "(0,1)", "(1,0)", "(1,1)")
    target = {0: 0, 1: 1, 2: 0, 3: 1}
    T = np.zeros((1, 4, 4))
    for s, s2 in target.items():
        T[0, s, s2] = 1.0
    return POMDP(states, ("up",), ("o",), T, np.ones((1, 4, 1)), None, 0.9)


def test_relative_grid_move_up_is_not_absolute() -> None:
    assert not is_absolute(_grid_move_up())
    assert not is_absolute(_grid_move_up(), atol=0.999)
    assert is_absolute(_grid_move_up(), atol=1.0)


def test_is_absolute_tolerance() -> None:
    T = np.array([[[0.5, 0.5], [0.5 + 1e-6, 0.5 - 1e-6]]])
    m = POMDP(("s0", "s1"), ("a",), ("o",), T, np.ones((1, 2, 1)), None, 0.9)
    assert not is_absolute(m)
    assert is_absolute(m, atol=1e-5)


# --- the model container ---------------------------------------------------------------------


def test_pomdp_stores_read_only_float64_copies_and_sizes() -> None:
    T = np.array([[[1, 0], [0, 1]]])
    O = np.array([[[1.0, 0.0, 0.0], [0.0, 0.5, 0.5]]])
    R = np.array([[1], [2]])
    m = POMDP(["s0", "s1"], ["a0"], ["o0", "o1", "o2"], T, O, R, 1)
    assert (m.n_states, m.n_actions, m.n_observations) == (2, 1, 3)
    assert m.states == ("s0", "s1") and isinstance(m.actions, tuple)
    assert m.gamma == 1.0 and isinstance(m.gamma, float)
    for stored, given_ in ((m.T, T), (m.O, O), (m.R, R)):
        assert stored.dtype == np.float64
        assert not stored.flags.writeable
        np.testing.assert_array_equal(stored, given_)
    O[0, 0, 0] = 0.25
    assert m.O[0, 0, 0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        m.T[0, 0, 0] = 0.5
    with pytest.raises(AttributeError):
        m.gamma = 0.5  # type: ignore[misc]


def test_rows_within_tolerance_are_accepted() -> None:
    eps = PROBABILITY_ATOL / 2
    m = POMDP(("s",), ("a",), ("o0", "o1"), [[[1 + eps]]], [[[0.5, 0.5 - eps]]], None, 0.0)
    assert m.T[0, 0, 0] == 1 + eps  # stored as given, not renormalised


def _kwargs(**changes):
    base = {
        "states": ("s0", "s1"),
        "actions": ("a0",),
        "observations": ("o0", "o1"),
        "T": [[[0.9, 0.1], [0.2, 0.8]]],
        "O": [[[0.5, 0.5], [0.1, 0.9]]],
        "R": None,
        "gamma": 0.9,
    }
    base.update(changes)
    return base


@pytest.mark.parametrize(
    ("changes", "error", "pattern"),
    [
        ({"states": "s0s1"}, TypeError, r"states='s0s1': must be a sequence of strings"),
        ({"states": 3}, TypeError, r"states=3: must be a sequence of strings"),
        ({"states": ()}, ValueError, r"states=\(\): must not be empty"),
        ({"actions": (1,)}, TypeError, r"actions=\(1,\): every name must be a str, got int"),
        ({"observations": ("o0", "")}, ValueError, r"observations=.*non-empty strings"),
        ({"states": ("s", "s")}, ValueError, r"states=\('s', 's'\): names must be unique"),
        ({"T": [[0.9, 0.1], [0.2, 0.8]]}, ValueError, r"T=.*must be 3-dimensional"),
        ({"T": np.full((2, 2, 2), 0.5)}, ValueError, r"T=.*must have shape \(1, 2, 2\), got \(2, 2, 2\)"),
        ({"T": [[[1.1, -0.1], [0.2, 0.8]]]}, ValueError, r"T=.*entries must be >= 0"),
        ({"T": [[[0.9, 0.2], [0.2, 0.8]]]}, ValueError, r"T=.*T\[0, 0, :\] sums to 1\.1"),
        ({"T": [[[np.nan, 0.1], [0.2, 0.8]]]}, ValueError, r"T=.*finite"),
        ({"T": [[["a", "b"], ["c", "d"]]]}, TypeError, r"T=.*real numbers"),
        ({"O": [[[0.5, 0.5], [0.1, 0.8]]]}, ValueError, r"O=.*O\[0, 1, :\] sums to 0\.9"),
        ({"O": np.full((1, 2, 3), 1 / 3)}, ValueError, r"O=.*must have shape \(1, 2, 2\)"),
        ({"R": np.zeros((1, 2))}, ValueError, r"R=.*\(n_states, n_actions\)=\(2, 1\), got \(1, 2\)"),
        ({"R": [[np.inf], [0.0]]}, ValueError, r"R=.*finite"),
        ({"R": [1.0, 2.0]}, ValueError, r"R=.*must be 2-dimensional"),
        ({"gamma": 1.5}, ValueError, r"gamma=1\.5: must lie in \[0, 1\]"),
        ({"gamma": -0.1}, ValueError, r"gamma=-0\.1: must lie in \[0, 1\]"),
        ({"gamma": True}, TypeError, r"gamma=True: must be an array of real numbers"),
        ({"gamma": "0.9"}, TypeError, r"gamma='0\.9': must be an array of real numbers"),
        ({"gamma": [0.9]}, ValueError, r"gamma=\[0\.9\]: must be 0-dimensional"),
        ({"gamma": float("nan")}, ValueError, r"gamma=nan: must contain only finite"),
    ],
)
def test_pomdp_rejects_invalid_fields(changes, error, pattern) -> None:
    with pytest.raises(error, match=re.compile(pattern, re.DOTALL)):
        POMDP(**_kwargs(**changes))


@pytest.mark.parametrize(
    ("t_abs", "error", "pattern"),
    [
        ([0.5, 0.5], ValueError, r"T_abs=.*must be 2-dimensional"),
        ([[0.5, 0.5], [0.5, 0.5]], ValueError, r"T_abs=.*must have shape \(1, 2\), got \(2, 2\)"),
        ([[0.5, 0.6]], ValueError, r"T_abs=.*T_abs\[0, :\] sums to 1\.1"),
        ([[1.5, -0.5]], ValueError, r"T_abs=.*entries must be >= 0"),
    ],
)
def test_absolute_transition_pomdp_rejects_invalid_t_abs(t_abs, error, pattern) -> None:
    args = _kwargs()
    del args["T"]
    with pytest.raises(error, match=pattern):
        absolute_transition_pomdp(T_abs=t_abs, **args)


def test_absolute_transition_pomdp_checks_names_before_shapes() -> None:
    with pytest.raises(TypeError, match=r"states='ab': must be a sequence of strings"):
        absolute_transition_pomdp("ab", ("a",), ("o",), [[0.5, 0.5]], np.ones((1, 2, 1)), None, 0.9)


@pytest.mark.parametrize(
    ("atol", "error", "pattern"),
    [
        (-1e-3, ValueError, r"atol=-0\.001: must be >= 0"),
        ("0", TypeError, r"atol='0': must be an array of real numbers"),
        (float("inf"), ValueError, r"atol=inf: must contain only finite"),
    ],
)
def test_is_absolute_rejects_invalid_atol(atol, error, pattern) -> None:
    with pytest.raises(error, match=pattern):
        is_absolute(_small_model(), atol=atol)


@pytest.mark.parametrize(
    ("args", "error", "pattern"),
    [
        (([0.5, 0.5], 1, 0), ValueError, r"action=1: must be < n_actions=1"),
        (([0.5, 0.5], -1, 0), ValueError, r"action=-1: must be >= 0"),
        (([0.5, 0.5], 0.0, 0), TypeError, r"action=0\.0: must be an integer"),
        (([0.5, 0.5], True, 0), TypeError, r"action=True: must be an integer"),
        (([0.5, 0.5], 0, 2), ValueError, r"observation=2: must be < n_observations=2"),
        (([0.5, 0.5], 0, 1.0), TypeError, r"observation=1\.0: must be an integer"),
        (([0.5, 0.5], 0, False), TypeError, r"observation=False: must be an integer"),
        (([0.5, 0.6], 0, 0), ValueError, r"belief=\[0\.5, 0\.6\]: must sum to 1"),
        (([1.5, -0.5], 0, 0), ValueError, r"belief=.*entries must be >= 0"),
        (([1.0], 0, 0), ValueError, r"belief=\[1\.0\]: must have length n_states=2, got 1"),
        (([[0.5, 0.5]], 0, 0), ValueError, r"belief=.*must be 1-dimensional"),
        (([np.nan, 1.0], 0, 0), ValueError, r"belief=.*finite"),
    ],
)
def test_belief_update_rejects_invalid_arguments(args, error, pattern) -> None:
    with pytest.raises(error, match=pattern):
        belief_update(*args, _small_model())


def test_belief_update_and_predict_reject_a_non_pomdp() -> None:
    with pytest.raises(TypeError, match=r"pomdp=.*must be a refimpl\.pomdp\.POMDP"):
        belief_update([1.0], 0, 0, {"T": 1})
    with pytest.raises(TypeError, match=r"pomdp=None: must be a refimpl\.pomdp\.POMDP"):
        predict([1.0], 0, None)
    with pytest.raises(TypeError, match=r"pomdp=.*must be a refimpl\.pomdp\.POMDP"):
        is_absolute("model")


def test_predict_rejects_invalid_action() -> None:
    with pytest.raises(ValueError, match=r"action=5: must be < n_actions=1"):
        predict([0.5, 0.5], 5, _small_model())


def test_zero_probability_observation_names_observation_and_action() -> None:
    m = POMDP(
        ("s0", "s1"),
        ("a0", "a1"),
        ("o0", "o1"),
        np.tile(np.eye(2), (2, 1, 1)),
        [[[1, 0], [1, 0]], [[0.5, 0.5], [0.5, 0.5]]],
        None,
        0.9,
    )
    with pytest.raises(ValueError, match=r"observation=1: has probability 0 after action=0"):
        belief_update([0.5, 0.5], 0, 1, m)
    np.testing.assert_array_equal(belief_update([0.5, 0.5], 1, 1, m), [0.5, 0.5])
