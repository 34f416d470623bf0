"""Tests for refimpl.consensus: Eq. (3) of §II-C and the novelty-biased rule."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from vector_rejections import assert_rejects, cases

from refimpl.consensus import (
    ConsensusResult,
    average_consensus,
    consensus_step,
    novelty_biased_consensus,
)

SEEDS = st.integers(0, 2**32 - 1)


def _beliefs(rng: np.random.Generator, n: int, s: int) -> np.ndarray:
    raw = rng.random((n, s)) * (rng.random((n, s)) < 0.8)
    raw[raw.sum(axis=1) == 0, 0] = 1.0
    return raw / raw.sum(axis=1, keepdims=True)


def _random_graph(rng: np.random.Generator, n: int, connected: bool = True) -> np.ndarray:
    """Symmetric adjacency; when ``connected``, a random spanning tree plus random extra edges."""
    adjacency = np.triu(rng.random((n, n)) < 0.3, k=1)
    if connected:
        order = rng.permutation(n)
        for k in range(1, n):
            i, j = order[k], order[rng.integers(0, k)]
            adjacency[min(i, j), max(i, j)] = True
    return adjacency | adjacency.T


def _complete(n: int) -> np.ndarray:
    return ~np.eye(n, dtype=bool)


def _spread(beliefs: np.ndarray) -> float:
    return float(np.max(beliefs.max(axis=0) - beliefs.min(axis=0)))


# --- consensus_step, Eq. (3) -----------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(SEEDS, st.integers(1, 7), st.integers(1, 5))
def test_step_matches_eq3_with_own_term_and_stays_on_simplex(seed: int, n: int, s: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _beliefs(rng, n, s)
    adjacency = rng.random((n, n)) < 0.5  # directed graphs are allowed
    np.fill_diagonal(adjacency, False)
    alpha = rng.random((n, n))
    alpha /= np.maximum((alpha * adjacency).sum(axis=1, keepdims=True), 1.0) * rng.uniform(1.0, 2.0)
    new = consensus_step(beliefs, alpha, adjacency)
    for i in range(n):
        expected = beliefs[i] + sum(
            alpha[i, j] * (beliefs[j] - beliefs[i]) for j in range(n) if adjacency[i, j]
        )
        np.testing.assert_allclose(new[i], expected, rtol=0, atol=1e-14)
    assert np.all(new >= 0)  # exactly, not just within rounding
    np.testing.assert_allclose(new.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.all(new <= beliefs.max(axis=0) + 1e-15)  # convex combination of old beliefs
    assert np.all(new >= beliefs.min(axis=0) - 1e-15)


def test_step_keeps_own_term_worked_example() -> None:
    # b_0 = [1, 0], b_1 = [0, 1], α_01 = 0.25: b_0 → [0.75, 0.25];
    # Eq. (3) as printed (no own term) would give [-0.25, 0.25].
    new = consensus_step([[1.0, 0.0], [0.0, 1.0]], [[0.0, 0.25], [0.5, 0.0]], _complete(2))
    np.testing.assert_array_equal(new, [[0.75, 0.25], [0.5, 0.5]])


def test_step_with_weights_summing_to_one_up_to_rounding() -> None:
    n = 21  # twenty weights of 1/20 add up to slightly more than 1 in float64
    assert np.full(n - 1, 1 / (n - 1)).sum() > 1.0
    beliefs = _beliefs(np.random.default_rng(0), n, 3)
    new = consensus_step(beliefs, np.full((n, n), 1 / (n - 1)), _complete(n))
    others_mean = (beliefs.sum(axis=0) - beliefs) / (n - 1)
    np.testing.assert_allclose(new, others_mean, rtol=0, atol=1e-15)
    assert np.all(new >= 0)


def test_step_ignores_alpha_off_the_edges() -> None:
    beliefs = [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]]
    adjacency = np.array([[False, True, False], [False, False, False], [False, False, False]])
    alpha = [[5.0, 0.5, 9.0], [7.0, 3.0, 7.0], [1.0, 1.0, 1.0]]
    np.testing.assert_array_equal(
        consensus_step(beliefs, alpha, adjacency), [[0.5, 0.5], [0.0, 1.0], [0.5, 0.5]]
    )


@settings(max_examples=50, deadline=None)
@given(SEEDS, st.integers(1, 6), st.integers(1, 5))
def test_agreement_is_a_fixed_point_of_every_rule(seed: int, n: int, s: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = np.tile(_beliefs(rng, 1, s), (n, 1))
    adjacency = _random_graph(rng, n, connected=False)
    alpha = rng.random((n, n)) / n
    np.testing.assert_allclose(consensus_step(beliefs, alpha, adjacency), beliefs, rtol=0, atol=1e-15)
    result = average_consensus(beliefs, adjacency, gain=0.5 / n)
    assert result.converged and result.iterations == 1
    np.testing.assert_allclose(result.beliefs, beliefs, rtol=0, atol=1e-15)
    components = rng.integers(-1, s, size=n)
    np.testing.assert_allclose(novelty_biased_consensus(beliefs, components), beliefs[0], rtol=0, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(SEEDS, st.integers(2, 6), st.integers(1, 4))
def test_relabelling_agents_permutes_step_and_average(seed: int, n: int, s: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _beliefs(rng, n, s)
    adjacency = _random_graph(rng, n)
    alpha = rng.random((n, n)) / n
    perm = rng.permutation(n)
    relabel = np.ix_(perm, perm)
    np.testing.assert_allclose(
        consensus_step(beliefs[perm], alpha[relabel], adjacency[relabel]),
        consensus_step(beliefs, alpha, adjacency)[perm],
        rtol=0,
        atol=1e-14,
    )
    gain = 0.5 / n
    original = average_consensus(beliefs, adjacency, gain=gain)
    relabelled = average_consensus(beliefs[perm], adjacency[relabel], gain=gain)
    assert relabelled.iterations == original.iterations
    np.testing.assert_allclose(relabelled.beliefs, original.beliefs[perm], rtol=0, atol=1e-12)


# --- average_consensus -----------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(SEEDS, st.integers(2, 8), st.integers(1, 5))
def test_average_consensus_reaches_the_mean_on_connected_graphs(seed: int, n: int, s: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _beliefs(rng, n, s)
    adjacency = _random_graph(rng, n)
    gain = 0.5 / adjacency.sum(axis=1).max()
    result = average_consensus(beliefs, adjacency, gain=gain, tol=1e-13, max_iter=100_000)
    assert result.converged
    np.testing.assert_allclose(result.beliefs, np.tile(beliefs.mean(axis=0), (n, 1)), rtol=0, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(SEEDS, st.integers(2, 8))
def test_average_consensus_defaults_preserve_the_mean(seed: int, n: int) -> None:
    """The setting of [22]: gain 0.05, tol 3e-5, complete graph, no renormalisation."""
    beliefs = _beliefs(np.random.default_rng(seed), n, 4)
    result = average_consensus(beliefs, _complete(n))
    assert isinstance(result, ConsensusResult)
    assert result.converged and 1 <= result.iterations < 10_000
    np.testing.assert_allclose(result.beliefs.mean(axis=0), beliefs.mean(axis=0), rtol=0, atol=1e-12)
    assert _spread(result.beliefs) < 1e-3
    np.testing.assert_allclose(result.beliefs.sum(axis=1), 1.0, rtol=0, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(SEEDS, st.integers(2, 7), st.sampled_from([0.3, 0.7]))
def test_average_consensus_agrees_despite_message_drops(seed: int, n: int, p: float) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _beliefs(rng, n, 3)
    adjacency = _random_graph(rng, n)
    gain = 0.5 / adjacency.sum(axis=1).max()
    result = average_consensus(
        beliefs, adjacency, gain=gain, tol=1e-12, max_iter=200_000, drop_probability=p, rng=rng
    )
    assert result.converged
    assert _spread(result.beliefs) < 1e-8
    assert np.all(result.beliefs >= beliefs.min(axis=0) - 1e-15)  # inside the convex hull
    assert np.all(result.beliefs <= beliefs.max(axis=0) + 1e-15)
    np.testing.assert_allclose(result.beliefs.sum(axis=1), 1.0, rtol=0, atol=1e-12)


def test_message_drops_really_change_the_trajectory_and_are_reproducible() -> None:
    beliefs = _beliefs(np.random.default_rng(3), 5, 3)
    adjacency = _complete(5)
    clean = average_consensus(beliefs, adjacency, max_iter=3)
    runs = [
        average_consensus(beliefs, adjacency, max_iter=3, drop_probability=0.5, rng=np.random.default_rng(11))
        for _ in range(2)
    ]
    assert runs[0].beliefs.tobytes() == runs[1].beliefs.tobytes()
    assert not np.allclose(runs[0].beliefs, clean.beliefs)
    other = average_consensus(
        beliefs, adjacency, max_iter=3, drop_probability=0.5, rng=np.random.default_rng(12)
    )
    assert other.beliefs.tobytes() != runs[0].beliefs.tobytes()


def test_a_round_with_every_message_lost_does_not_count_as_settled() -> None:
    """p close to 1: most rounds deliver nothing, yet the run only stops once the beliefs agree."""
    beliefs = np.array([[1.0, 0.0], [0.0, 1.0]])
    result = average_consensus(
        beliefs, _complete(2), gain=0.4, tol=1e-6, drop_probability=0.9, rng=np.random.default_rng(5)
    )
    assert result.converged and result.iterations > 10
    assert _spread(result.beliefs) < 1e-5


def test_disconnected_graph_does_not_reach_global_agreement() -> None:
    beliefs = np.array([[1.0, 0.0], [0.8, 0.2], [0.0, 1.0], [0.2, 0.8]])
    adjacency = np.zeros((4, 4), dtype=bool)
    adjacency[0, 1] = adjacency[1, 0] = adjacency[2, 3] = adjacency[3, 2] = True
    result = average_consensus(beliefs, adjacency, gain=0.25, tol=1e-12)
    assert result.converged
    np.testing.assert_allclose(result.beliefs, [[0.9, 0.1], [0.9, 0.1], [0.1, 0.9], [0.1, 0.9]], atol=1e-10)
    assert _spread(result.beliefs) > 0.7


def test_average_consensus_reports_non_convergence() -> None:
    beliefs = np.array([[1.0, 0.0], [0.0, 1.0]])
    result = average_consensus(beliefs, _complete(2), gain=0.01, tol=1e-12, max_iter=5)
    assert result == (result.beliefs, 5, False)
    step = consensus_step(beliefs, np.full((2, 2), 0.01), _complete(2))
    for _ in range(4):
        step = consensus_step(step, np.full((2, 2), 0.01), _complete(2))
    np.testing.assert_allclose(result.beliefs, step, rtol=0, atol=1e-15)


def test_average_consensus_counts_the_settling_step() -> None:
    # gain 0.5 on two agents: the first step agrees exactly, the second changes nothing.
    result = average_consensus([[1.0, 0.0], [0.0, 1.0]], _complete(2), gain=0.5, tol=0.0)
    assert (result.iterations, result.converged) == (2, True)
    np.testing.assert_array_equal(result.beliefs, [[0.5, 0.5], [0.5, 0.5]])
    exact = average_consensus([[0.5, 0.5], [0.5, 0.5]], _complete(2), tol=0.0)
    assert exact.iterations == 1 and exact.converged


# --- novelty_biased_consensus ----------------------------------------------------------------


def test_nb_worked_example() -> None:
    """N = 3, S = 3; agents 0 and 1 stand on component 1, agent 2 on component 2.

    c = 0: nobody → mean (0.5 + 0.2 + 0.1) / 3 = 0.8/3.
    c = 1: n = 2 → 0.4·0.3 + 0.4·0.6 + 0.2·0.1 = 0.38.
    c = 2: n = 1 → 0.8·0.8 + 0.1·0.2 + 0.1·0.2 = 0.68.
    Sum 398/300, so the common belief is [80, 114, 204] / 398 = [40, 57, 102] / 199.
    """
    beliefs = [[0.5, 0.3, 0.2], [0.2, 0.6, 0.2], [0.1, 0.1, 0.8]]
    common = novelty_biased_consensus(beliefs, [1, 1, 2])
    np.testing.assert_allclose(common, np.array([40, 57, 102]) / 199, rtol=0, atol=1e-15)


def test_nb_all_agents_on_one_component_uses_the_plain_mean_there() -> None:
    beliefs = np.array([[0.5, 0.3, 0.2], [0.2, 0.6, 0.2]])
    common = novelty_biased_consensus(beliefs, [2, 2], focus_weight=0.9)
    np.testing.assert_allclose(common, beliefs.mean(axis=0), rtol=0, atol=1e-15)


def test_nb_nobody_standing_anywhere_gives_the_mean() -> None:
    beliefs = np.array([[0.5, 0.5], [0.1, 0.9], [0.3, 0.7]])
    common = novelty_biased_consensus(beliefs, [-1, -1, -1])
    np.testing.assert_allclose(common, beliefs.mean(axis=0), rtol=0, atol=1e-15)


def test_nb_single_agent_keeps_its_belief() -> None:
    belief = np.array([[0.2, 0.3, 0.5 + 1e-10]])  # within tolerance; kept as given, not renormalised
    np.testing.assert_array_equal(novelty_biased_consensus(belief, [1]), belief[0])


def test_nb_focus_weight_is_used() -> None:
    beliefs = [[0.0, 1.0], [1.0, 0.0]]
    # c = 0: agent 1 alone on it → 0.6·1 + 0.4·0 = 0.6; c = 1: nobody → 0.5; normalised [6, 5] / 11.
    common = novelty_biased_consensus(beliefs, [-1, 0], focus_weight=0.6)
    np.testing.assert_allclose(common, [6 / 11, 5 / 11], rtol=0, atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(SEEDS, st.integers(1, 7), st.integers(1, 6), st.floats(0.01, 0.99))
def test_nb_is_on_the_simplex_and_ignores_agent_order(seed: int, n: int, s: int, focus: float) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _beliefs(rng, n, s)
    components = rng.integers(-1, s, size=n)
    common = novelty_biased_consensus(beliefs, components, focus_weight=focus)
    assert common.shape == (s,)
    assert np.all(common >= 0)
    assert abs(common.sum() - 1.0) <= 1e-12
    perm = rng.permutation(n)
    np.testing.assert_allclose(
        novelty_biased_consensus(beliefs[perm], components[perm], focus_weight=focus),
        common,
        rtol=0,
        atol=1e-14,
    )


# --- validation ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("function", "case"),
    [
        pytest.param(function, case.values[0], id=case.id)
        for function in (consensus_step, average_consensus, novelty_biased_consensus)
        for case in cases(function.__name__)
    ],
)
def test_consensus_rejects_the_vectors_invalid_input(function, case) -> None:
    assert_rejects(function, case)


GOOD = np.array([[0.5, 0.5], [0.2, 0.8]])


def _raises(error: type[Exception], pattern: str):
    return pytest.raises(error, match=re.compile(pattern, re.DOTALL))


BELIEF_CASES = [
    ([0.5, 0.5], ValueError, r"beliefs=\[0\.5, 0\.5\]: must be 2-dimensional"),
    (np.zeros((0, 2)), ValueError, r"beliefs=.*must hold at least one agent"),
    (np.zeros((2, 0)), ValueError, r"beliefs\[0\]=.*must not be empty"),
    ([[0.5, 0.5], [0.5, 0.6]], ValueError, r"beliefs\[1\]=.*must sum to 1"),
    ([[1.5, -0.5], [0.5, 0.5]], ValueError, r"beliefs\[0\]=.*entries must be >= 0"),
    ([[np.nan, 1.0], [0.5, 0.5]], ValueError, r"beliefs=.*finite"),
]


@pytest.mark.parametrize(("beliefs", "error", "pattern"), BELIEF_CASES)
def test_all_rules_reject_invalid_beliefs(beliefs, error, pattern) -> None:
    with _raises(error, pattern):
        consensus_step(beliefs, np.zeros((2, 2)), _complete(2))
    with _raises(error, pattern):
        average_consensus(beliefs, _complete(2))
    with _raises(error, pattern):
        novelty_biased_consensus(beliefs, [0, 0])


def test_string_beliefs_are_rejected() -> None:
    with _raises(TypeError, r"beliefs='ab': must be an array of real numbers"):
        consensus_step("ab", np.zeros((2, 2)), _complete(2))


@pytest.mark.parametrize(
    ("adjacency", "error", "pattern"),
    [
        (
            np.ones((2, 2), dtype=int) - np.eye(2, dtype=int),
            TypeError,
            r"adjacency=.*bool array, got dtype int",
        ),
        ([[0.0, 1.0], [1.0, 0.0]], TypeError, r"adjacency=.*bool array, got dtype float64"),
        (_complete(3), ValueError, r"adjacency=.*shape \(N, N\)=\(2, 2\), got \(3, 3\)"),
    ],
)
def test_consensus_rejects_invalid_adjacency(adjacency, error, pattern) -> None:
    with _raises(error, pattern):
        consensus_step(GOOD, np.zeros((2, 2)), adjacency)
    with _raises(error, pattern):
        average_consensus(GOOD, adjacency)


@pytest.mark.parametrize(
    ("alpha", "error", "pattern"),
    [
        ([[0.0, -0.1], [0.0, 0.0]], ValueError, r"alpha=.*entries must be >= 0"),
        (np.zeros((3, 3)), ValueError, r"alpha=.*shape of adjacency \(2, 2\), got \(3, 3\)"),
        ([0.1, 0.1], ValueError, r"alpha=.*must be 2-dimensional"),
        ([[0.0, 1.5], [0.0, 0.0]], ValueError, r"alpha=.*sum to <= 1 .*agent 0 has 1\.5"),
        ([[0.0, np.inf], [0.0, 0.0]], ValueError, r"alpha=.*finite"),
        ([["a", "b"], ["c", "d"]], TypeError, r"alpha=.*real numbers"),
    ],
)
def test_consensus_step_rejects_invalid_alpha(alpha, error, pattern) -> None:
    with _raises(error, pattern):
        consensus_step(GOOD, alpha, _complete(2))


def test_alpha_sum_just_above_tolerance_is_rejected() -> None:
    with _raises(ValueError, r"alpha=.*agent 1 has 1\.00000001"):
        consensus_step(GOOD, [[0.0, 0.5], [1.00000001, 0.0]], _complete(2))


@pytest.mark.parametrize(
    ("kwargs", "error", "pattern"),
    [
        ({"gain": -0.1}, ValueError, r"gain=-0\.1: must be > 0"),
        ({"gain": 1.0}, ValueError, r"gain=1\.0: gain \* max_degree must be < 1; max_degree=1"),
        ({"gain": "0.1"}, TypeError, r"gain='0\.1': must be an array of real numbers"),
        ({"gain": np.nan}, ValueError, r"gain=nan: must contain only finite"),
        ({"tol": [1e-3]}, ValueError, r"tol=\[0\.001\]: must be 0-dimensional"),
        ({"max_iter": 10.0}, TypeError, r"max_iter=10\.0: must be an integer"),
        ({"max_iter": True}, TypeError, r"max_iter=True: must be an integer"),
        (
            {"drop_probability": 1.0, "rng": np.random.default_rng(0)},
            ValueError,
            r"drop_probability=1\.0: must lie in \[0, 1\)",
        ),
        ({"drop_probability": -0.1}, ValueError, r"drop_probability=-0\.1: must lie in \[0, 1\)"),
        (
            {"drop_probability": 0.5},
            TypeError,
            r"rng=None: is required when drop_probability > 0 \(got 0\.5\)",
        ),
        (
            {"drop_probability": 0.5, "rng": 7},
            TypeError,
            r"rng=7: must be a numpy\.random\.Generator or None",
        ),
        ({"rng": np.random.RandomState(0)}, TypeError, r"rng=.*must be a numpy\.random\.Generator or None"),
    ],
)
def test_average_consensus_rejects_invalid_parameters(kwargs, error, pattern) -> None:
    with _raises(error, pattern):
        average_consensus(GOOD, _complete(2), **kwargs)


def test_gain_limit_uses_the_largest_degree() -> None:
    with _raises(ValueError, r"gain=0\.25: gain \* max_degree must be < 1; max_degree=4"):
        average_consensus(_beliefs(np.random.default_rng(0), 5, 2), _complete(5), gain=0.25)
    assert average_consensus(_beliefs(np.random.default_rng(0), 5, 2), _complete(5), gain=0.24).converged


@pytest.mark.parametrize(
    ("kwargs", "error", "pattern"),
    [
        (
            {"components": [True, False]},
            TypeError,
            r"components=.*must be an array of integers, got dtype bool",
        ),
        (
            {"components": [0, 1, 1]},
            ValueError,
            r"components=\[0, 1, 1\]: must have shape \(N,\)=\(2,\), got \(3,\)",
        ),
        ({"components": [[0, 1]]}, ValueError, r"components=.*must have shape \(N,\)=\(2,\), got \(1, 2\)"),
        (
            {"components": [0, 1], "focus_weight": "0.8"},
            TypeError,
            r"focus_weight='0\.8': must be an array of real",
        ),
    ],
)
def test_novelty_biased_consensus_rejects_invalid_arguments(kwargs, error, pattern) -> None:
    with _raises(error, pattern):
        novelty_biased_consensus(GOOD, **kwargs)
