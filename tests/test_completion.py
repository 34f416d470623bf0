"""Eqs. (11)–(12), §III-C: recording ends and the coordinated end."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from vector_rejections import assert_rejects, cases

from refimpl.completion import EQ12_READINGS, coordinated_action, mission_complete, record_end
from refimpl.distribution import agent_counts, counts_from_matrix, distribution_matrix


@st.composite
def matrix_and_mask(draw):
    eta = draw(st.integers(min_value=1, max_value=20))
    r = draw(st.integers(min_value=eta, max_value=200))
    mask = np.array(draw(st.lists(st.booleans(), min_size=r, max_size=r)))
    return distribution_matrix(r, eta), mask


@given(matrix_and_mask())
def test_eq11_never_increases_a_count_and_is_idempotent(case):
    D, mask = case
    after = record_end(D, mask)
    assert np.all(counts_from_matrix(after) <= counts_from_matrix(D))
    assert np.array_equal(record_end(after, mask), after)
    assert np.all(after[mask] == 0) and np.array_equal(after[~mask], D[~mask])
    dropped = counts_from_matrix(D) - counts_from_matrix(after)
    assert dropped.sum() == mask.sum()


def test_eq11_with_an_index_leaves_the_input_alone():
    D = distribution_matrix(5, 2)
    after = record_end(D, 3)
    assert counts_from_matrix(after).tolist() == [3, 1]
    assert counts_from_matrix(D).tolist() == [3, 2]
    assert after[3].tolist() == [0, 0]


@st.composite
def end_sequences(draw):
    initial = np.array(draw(st.lists(st.integers(1, 6), min_size=1, max_size=6)))
    l = draw(st.integers(1, 7))
    order = draw(st.permutations([w for w, n in enumerate(initial) for _ in range(n)]))
    return initial, l, order


@pytest.mark.parametrize("reading", EQ12_READINGS)
@given(case=end_sequences())
def test_eq12_every_reading_is_monotone(reading, case):
    initial, l, order = case
    counts = initial.copy()
    complete = mission_complete(counts, l, reading=reading, initial_counts=initial)
    for w in order:
        counts[w] -= 1
        now = mission_complete(counts, l, reading=reading, initial_counts=initial)
        assert now or not complete
        complete = now


def run_until_complete(initial, ends, reading, l=2):
    """Apply ends (sub-environment indices) one by one; return how many it took to complete."""
    counts = np.array(initial)
    for k, w in enumerate(ends, start=1):
        counts[w] -= 1
        if mission_complete(counts, l, reading=reading, initial_counts=np.array(initial)):
            return k
    return None


@pytest.mark.parametrize("reading", EQ12_READINGS)
def test_worked_example_of_section_3c(reading):
    # l = 2, two sub-environments with three agents each: complete when two agents of one end.
    assert run_until_complete([3, 3], [0, 1], reading) is None
    assert run_until_complete([3, 3], [0, 1, 1], reading) == 3
    assert run_until_complete([3, 3], [0, 0], reading) == 2


def test_readings_differ_when_a_subenvironment_starts_with_two():
    # 18 rooms x 5 agents: counts [3, 2]; one end in the second sub-environment.
    initial = agent_counts(5, 2).tolist()
    assert initial == [3, 2]
    assert run_until_complete(initial, [1], "equation") == 1
    assert run_until_complete(initial, [1], "example") is None
    assert run_until_complete(initial, [1], "half") is None
    assert run_until_complete(initial, [1, 1], "example") == 2
    assert run_until_complete(initial, [1, 1], "half") == 2


def test_coordinated_action():
    assert coordinated_action(4, [3, 2], 2, 0) == 4
    assert coordinated_action(4, [3, 1], 2, 0) == 0
    assert coordinated_action("scout", [3, 1], 2, "end", reading="example", initial_counts=[3, 2]) == "scout"


def _coordinated(counts, l, reading, initial_counts):
    return coordinated_action(1, counts, l, 0, reading=reading, initial_counts=initial_counts)


@pytest.mark.parametrize("case", cases("mission_complete"))
def test_eq12_rejects_the_vectors_invalid_input(case):
    assert_rejects(mission_complete, case)
    assert_rejects(_coordinated, case)


# Inputs no vector can hold (JSON cannot tell 2.0 from 2, nor hold a numpy array).
@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"counts": [3, 2], "l": 2.0}, TypeError, r"l=2.0: must be an integer"),
        ({"counts": [3.0, 2.0], "l": 2}, TypeError, r"counts=.*integers"),
        ({"counts": np.array([], dtype=int), "l": 2}, ValueError, r"counts=.*non-empty"),
    ],
)
def test_eq12_rejects_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        mission_complete(**kwargs)
    args = dict(kwargs)
    with pytest.raises(exc, match=match):
        coordinated_action(1, args.pop("counts"), args.pop("l"), 0, **args)


def _record_end(D, ended):
    return record_end(D, ended if isinstance(ended, int) else np.asarray(ended))


@pytest.mark.parametrize("case", cases("record_end"))
def test_eq11_rejects_the_vectors_invalid_ends(case):
    assert_rejects(_record_end, case)


@pytest.mark.parametrize(
    ("ended", "exc", "match"),
    [
        (np.array([1, 0, 0, 0, 0]), TypeError, r"boolean mask"),
    ],
)
def test_eq11_rejects_bad_ended(ended, exc, match):
    with pytest.raises(exc, match=match):
        record_end(distribution_matrix(5, 2), ended)


def test_equation_reading_fires_at_once_when_a_subenvironment_starts_below_l():
    # 25 rooms and 4 agents give counts [2, 1, 1]; with l = 2, N_3 = 1 < l before any end.
    initial = agent_counts(4, 3)
    assert initial.tolist() == [2, 1, 1]
    assert mission_complete(initial, 2)
    assert not mission_complete(initial, 2, reading="example", initial_counts=initial)
