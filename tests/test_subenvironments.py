"""Eqs. (4)–(7), §III-A: sub-environments and ASRP."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from vector_rejections import assert_rejects, cases

from refimpl.subenvironments import asrp_action, num_subenvironments, partition_states

sizes = st.integers(min_value=1, max_value=10**6)


@given(dim=sizes, data=st.data())
def test_partition_covers_every_state_once_in_order(dim, data):
    delta = data.draw(st.integers(min_value=-(-dim // 10**4), max_value=dim + 10), label="delta")
    blocks = partition_states(dim, delta)
    assert len(blocks) == num_subenvironments(dim, delta)
    assert blocks[0].start == 0 and blocks[-1].stop == dim
    for left, right in itertools.pairwise(blocks):
        assert left.stop == right.start
    assert all(len(b) == delta for b in blocks[:-1])
    assert 1 <= len(blocks[-1]) <= delta
    assert len(blocks[-1]) == (dim % delta or delta)


@given(dim=sizes, delta=st.integers(min_value=1, max_value=10**6))
def test_eq5_is_the_ceiling(dim, delta):
    eta = num_subenvironments(dim, delta)
    assert (eta - 1) * delta < dim <= eta * delta


@pytest.mark.parametrize(
    ("rooms", "sizes_"),
    [(10, [10]), (18, [10, 8]), (20, [10, 10]), (25, [10, 10, 5]), (7, [7])],
)
def test_paper_scenarios(rooms, sizes_):
    assert [len(b) for b in partition_states(rooms, 10)] == sizes_


q_values = st.lists(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False), min_size=1, max_size=50)


@given(q=q_values, data=st.data())
def test_asrp_is_the_prefix_argmax(q, data):
    e = data.draw(st.integers(min_value=1, max_value=len(q)))
    a = asrp_action(q, e)
    assert 0 <= a < e
    assert q[a] == max(q[:e])
    assert all(q[j] < q[a] for j in range(a))  # ties go to the lowest index


@given(q=q_values)
def test_asrp_with_full_e_is_plain_argmax(q):
    assert asrp_action(q, len(q)) == int(np.argmax(q))


@given(q=q_values, data=st.data())
def test_asrp_ignores_values_beyond_e(q, data):
    e = data.draw(st.integers(min_value=1, max_value=len(q)))
    tail = data.draw(
        st.lists(
            st.floats(allow_nan=False, allow_infinity=False),
            min_size=len(q) - e,
            max_size=len(q) - e,
        )
    )
    assert asrp_action(q[:e] + tail, e) == asrp_action(q, e)


def test_asrp_worked_example():
    # 11 PSE outputs, end first; a 5-room sub-environment keeps e = 6 of them.
    q = [0.1, 2.0, 0.5, 3.0, -1.0, 0.0, 9.0, 9.0, 9.0, 9.0, 9.0]
    assert asrp_action(q, 6) == 3
    assert asrp_action(q, 11) == 6
    assert asrp_action([1.0, 1.0, 1.0], 3) == 0


@pytest.mark.parametrize("case", cases("num_subenvironments", "partition_states"))
def test_partition_rejects_the_vectors_invalid_sizes(case):
    assert_rejects(num_subenvironments, case)
    assert_rejects(partition_states, case)


# Inputs no vector can hold (JSON cannot tell 10.0 from 10).
@pytest.mark.parametrize(
    ("args", "exc", "match"),
    [
        ((10.0, 3), TypeError, r"dim_s_env=10.0: must be an integer"),
    ],
)
def test_partition_rejects_bad_sizes(args, exc, match):
    with pytest.raises(exc, match=match):
        num_subenvironments(*args)
    with pytest.raises(exc, match=match):
        partition_states(*args)


@pytest.mark.parametrize("case", cases("asrp_action"))
def test_asrp_rejects_the_vectors_invalid_input(case):
    assert_rejects(asrp_action, case)


# Inputs no vector can hold (an integral float e; JSON has no NaN or infinity).
@pytest.mark.parametrize(
    ("q", "e", "exc", "match"),
    [
        ([1.0, 2.0], 1.0, TypeError, r"e=1.0: must be an integer"),
        ([1.0, float("nan")], 1, ValueError, r"q=.*finite"),
        ([1.0, float("inf")], 1, ValueError, r"q=.*finite"),
    ],
)
def test_asrp_rejects_bad_input(q, e, exc, match):
    with pytest.raises(exc, match=match):
        asrp_action(q, e)
