"""The claimant at confidences that tie in real numbers (A-300): a tolerance decides, not rounding."""

from __future__ import annotations

import numpy as np
import pytest

from refimpl.firesearch import FireSearch
from refimpl.success import CLAIM_RTOL, claim, claim_is_clear, first_of_largest


def _belief(confidence: float) -> np.ndarray:
    """A belief over 2 rooms with u at 0.05 and top / second = ``confidence``."""
    second = 0.95 / (1.0 + confidence)
    return np.array([0.05, 0.95 - second, second])


def _claim(rule: str, confidences: list[float]) -> tuple[int | None, int | None]:
    """Agent i alone in sub-environment i (2 rooms each), ending with confidence ``confidences[i]``."""
    n = len(confidences)
    models = [FireSearch(2)] * n
    beliefs = [_belief(c) for c in confidences]
    return claim(rule, models, [2 * w for w in range(n)], list(range(n)), [0] * n, beliefs, 0)


@pytest.mark.parametrize("rule", ["confident", "scaled"])
def test_a_rounding_difference_does_not_move_the_claimant(rule):
    # agent 1's confidence exceeds agent 0's by a few ulps only: equal in real numbers, so agent 0 claims
    ten = _belief(10.0)
    ratio = (ten[1] / ten[2]) * (1.0 + 4e-16)
    assert _claim(rule, [10.0, ratio]) == (0, 0)
    assert _claim(rule, [10.0, 10.0 * (1.0 + CLAIM_RTOL / 2)]) == (0, 0)


@pytest.mark.parametrize("rule", ["confident", "scaled"])
def test_a_real_difference_beyond_the_tolerance_decides(rule):
    assert _claim(rule, [10.0, 10.0 * (1.0 + 10 * CLAIM_RTOL)]) == (1, 2)
    assert _claim(rule, [10.0 * (1.0 + 10 * CLAIM_RTOL), 10.0]) == (0, 0)


def test_first_of_largest():
    assert first_of_largest([1.0, 3.0, 3.0 * (1 + 1e-9), 2.0]) == 1
    assert first_of_largest([1.0, 3.0, 3.0 * (1 + 1e-5)]) == 2
    assert first_of_largest([np.inf, 5.0, np.inf]) == 0
    assert first_of_largest([5.0, 5.0 * (1 + 1e-9), np.inf]) == 2  # only +inf ties with +inf
    assert first_of_largest([0.0, 0.0]) == 0


def test_claim_is_clear():
    assert claim_is_clear([10.0, 10.0 * (1 + 1e-12), 9.0])
    assert claim_is_clear([10.0, 10.0 * (1 - 2e-5)])
    assert not claim_is_clear([10.0, 10.0 * (1 - CLAIM_RTOL)])  # at the boundary: rounding could move it
    assert not claim_is_clear([10.0, 10.0 * (1 - 5e-7)])
    assert claim_is_clear([np.inf, 10.0, np.inf])
    assert claim_is_clear([0.0, 0.0])
