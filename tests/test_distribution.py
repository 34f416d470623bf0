"""Eqs. (8)–(10), §III-B: agent distribution."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from vector_rejections import assert_rejects, cases

from refimpl.distribution import agent_counts, counts_from_matrix, distribution_matrix


@st.composite
def teams(draw, max_agents=10**4, max_eta=10**4):
    eta = draw(st.integers(min_value=1, max_value=max_eta))
    r = draw(st.integers(min_value=eta, max_value=max(eta, max_agents)))
    return r, eta


@given(teams())
def test_eq8_counts_are_balanced_and_non_increasing(team):
    r, eta = team
    counts = agent_counts(r, eta)
    assert counts.shape == (eta,) and counts.dtype == np.int64
    assert counts.sum() == r
    assert counts.max() - counts.min() <= 1
    assert np.all(np.diff(counts) <= 0)
    assert np.all(counts >= 1)


@given(teams(max_agents=3000, max_eta=300))
def test_eq10_of_eq9_equals_eq8(team):
    r, eta = team
    D = distribution_matrix(r, eta)
    assert D.shape == (r, eta)
    assert np.all(D.sum(axis=1) == 1)  # exactly one 1 per agent before any end
    assert np.array_equal(counts_from_matrix(D), agent_counts(r, eta))
    assert np.array_equal(np.argmax(D, axis=1), np.arange(r) % eta)  # agent i in i mod eta


def test_large_team_matrix():
    r, eta = 10**4, 7
    D = distribution_matrix(r, eta)
    assert np.array_equal(counts_from_matrix(D), agent_counts(r, eta))


@pytest.mark.parametrize(
    ("r", "eta", "expected"),
    [(3, 1, [3]), (5, 2, [3, 2]), (6, 2, [3, 3]), (8, 3, [3, 3, 2]), (3, 3, [1, 1, 1])],
)
def test_paper_scenarios(r, eta, expected):
    assert agent_counts(r, eta).tolist() == expected


def test_distribution_matrix_worked_example():
    # 25 rooms x 8 agents: agents 0, 3, 6 -> w0; 1, 4, 7 -> w1; 2, 5 -> w2.
    D = distribution_matrix(8, 3)
    assert D.tolist() == [
        [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0],
        [0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0],
    ]  # fmt: skip


@pytest.mark.parametrize("case", cases("agent_counts", "distribution_matrix"))
def test_distribution_rejects_the_vectors_invalid_teams(case):
    assert_rejects(agent_counts, case)
    assert_rejects(distribution_matrix, case)


# Inputs no vector can hold (JSON cannot tell 3.0 from 3; a (2, 0) array has no JSON form).
@pytest.mark.parametrize(
    ("r", "eta", "exc", "match"),
    [
        (3.0, 1, TypeError, r"r=3.0: must be an integer"),
    ],
)
def test_distribution_rejects_bad_team(r, eta, exc, match):
    with pytest.raises(exc, match=match):
        agent_counts(r, eta)
    with pytest.raises(exc, match=match):
        distribution_matrix(r, eta)


@pytest.mark.parametrize("case", cases("counts_from_matrix"))
def test_counts_reject_the_vectors_invalid_matrices(case):
    assert_rejects(counts_from_matrix, case)


@pytest.mark.parametrize(
    ("D", "exc", "match"),
    [
        (np.zeros((2, 0)), ValueError, r"at least one column"),
        (np.array([[1 + 0j, 0], [0, 1]]), TypeError, r"got dtype complex128"),  # was a ComplexWarning only
        (np.array([[1, 0]], dtype=object), TypeError, r"got dtype object"),
    ],
)
def test_counts_rejects_bad_matrix(D, exc, match):
    with pytest.raises(exc, match=match):
        counts_from_matrix(D)


def test_counts_accept_rows_of_ended_agents():
    assert counts_from_matrix([[0, 0], [0, 1], [1, 0]]).tolist() == [1, 1]
