"""Inputs that used to give a wrong answer without an error (issue 12): each now raises or answers right."""

import numpy as np
import pytest

from refimpl.completion import coordinated_action, mission_complete
from refimpl.subenvironments import asrp_action


@pytest.mark.parametrize(
    "counts",
    [np.array([2**63, 5], dtype=np.uint64), [2**63, 5], [2**64, 1], np.array([2**64 - 1], dtype=np.uint64)],
)
def test_counts_beyond_int64_are_refused_not_wrapped(counts):
    with pytest.raises(ValueError, match=r"counts=.*: entries must lie in the int64 range"):
        mission_complete(counts, 2)
    with pytest.raises(ValueError, match=r"counts=.*int64 range"):
        coordinated_action(3, counts, 2, 0)


def test_uint64_counts_inside_int64_answer_as_int64():
    assert mission_complete(np.array([3, 1], dtype=np.uint64), 2) is True
    assert mission_complete(np.array([3, 2], dtype=np.uint64), 2) is False
    with pytest.raises(ValueError, match=r"initial_counts=.*int64 range"):
        mission_complete([1, 1], 2, reading="half", initial_counts=[2**63, 1])


@pytest.mark.parametrize("dtype", [np.int64, np.uint64, None])
def test_asrp_compares_integer_action_values_exactly(dtype):
    q = [2**53, 2**53 + 1] if dtype is None else np.array([2**53, 2**53 + 1], dtype=dtype)
    assert asrp_action(q, 2) == 1
    assert asrp_action(q, 1) == 0
    assert asrp_action(np.array([2**62 + 1, 2**62, 2**62 + 1]), 3) == 0  # ties still go to the lowest
