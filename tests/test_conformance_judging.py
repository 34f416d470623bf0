"""Judging a case (refimpl.conformance.judging): outputs compared within the tolerances, errors by type,
argument and message, the adapter's outputs as plain data and its inputs copied."""

import json
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.conformance.adapter import ReferenceAdapter
from refimpl.conformance.harness import run_case
from refimpl.conformance.judging import compare
from refimpl.conformance.vectors import dumps, load_vectors
from refimpl.conformance.worker import plain

BY_ID = {case.id: case for case in load_vectors()}


@pytest.mark.parametrize(
    ("expected", "actual", "match"),
    [
        (1, 1.0, "output: expected the integer 1, got 1.0"),
        (1, True, "expected the integer 1"),
        (True, 1, "expected True, got 1"),
        (None, 0, "expected None"),
        ("equation", "example", "expected 'equation'"),
        (0.5, True, "expected the number 0.5"),
        (1.0, 1.0 + 1e-6, "rtol 1e-09"),
        (1.0, float("nan"), "got nan"),
        ([1, 2], [1], "expected a list of length 2"),
        ([[1.0], [2.0]], [[1.0], [2.5]], r"output\[1\]\[0\]: expected 2.0, got 2.5"),
        ({"a": 1}, {"b": 1}, r"expected the keys \['a'\]"),
        ({"a": [1]}, {"a": [2]}, r"output\.a\[0\]"),
        ({"a": 1}, [1], "expected a mapping"),
    ],
)
def test_compare_reports_the_first_mismatch_and_where(expected, actual, match):
    problem = compare(expected, actual, 1e-9, 1e-12)
    assert problem is not None
    assert re.search(match, problem), problem


@pytest.mark.parametrize(
    ("expected", "actual"),
    [(1.0, 1), (1.0, 1.0 + 1e-13), (0.0, 1e-13), ({"a": [True, None, "x"]}, {"a": [True, None, "x"]})],
)
def test_compare_accepts_matches_within_tolerance(expected, actual):
    assert compare(expected, actual, 1e-9, 1e-12) is None


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False) | st.text(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4),
    max_leaves=20,
)


@settings(max_examples=60, deadline=None)
@given(JSON)
def test_json_values_round_trip_and_match_themselves(value):
    assert json.loads(dumps(value)) == value
    assert compare(value, value, 0.0, 0.0) is None


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=1e-300, max_value=1e300), st.floats(min_value=1e-8, max_value=1.0))
def test_compare_rejects_a_relative_error_above_rtol(x, excess):
    assert compare(x, x * (1.0 + 1e-9 + excess), 1e-9, 0.0) is not None


def test_plain_converts_numpy_and_sequences():
    value = {"a": np.arange(3), "b": (np.float64(0.5), range(2)), "c": np.bool_(True), "d": np.int64(4)}
    assert plain(value) == {"a": [0, 1, 2], "b": [0.5, [0, 1]], "c": True, "d": 4}
    assert type(plain(np.bool_(True))) is bool


class _Raising:
    def __init__(self, error):
        self.error = error

    def num_subenvironments(self, dim_s_env, delta_s):
        if self.error is None:
            return 3
        raise self.error


@pytest.mark.parametrize(
    ("error", "strict", "status", "match"),
    [
        (ValueError("delta_s=0: must be >= 1"), True, "pass", ""),
        (ValueError("delta_s=0: too small"), False, "pass", ""),
        (ValueError("delta_s=0: too small"), True, "fail", "matching 'must be >= 1'"),
        (
            TypeError("delta_s=0: must be >= 1"),
            False,
            "fail",
            "expected ValueError naming 'delta_s', got TypeError",
        ),
        (ValueError("bad value: must be >= 1"), False, "fail", "does not name it"),
        (ValueError("delta_sx=0: must be >= 1"), False, "fail", "does not name it"),
        (None, False, "fail", "got the output 3"),
    ],
)
def test_expected_errors_are_judged_by_type_argument_and_message(error, strict, status, match):
    result = run_case(_Raising(error), BY_ID["num_subenvironments/delta-zero"], strict_messages=strict)
    assert result.status == status and match in result.message


def test_an_error_where_an_output_is_expected_fails():
    result = run_case(_Raising(RuntimeError("boom")), BY_ID["num_subenvironments/25-rooms"])
    assert result.status == "fail"
    assert result.message == "expected an output, the adapter raised RuntimeError: boom"


def test_inputs_are_copied_before_the_adapter_sees_them():
    class Mutating(ReferenceAdapter):
        def asrp_action(self, q, e):
            q.clear()
            return 1

    case = BY_ID["asrp_action/first-e-outputs-only"]
    assert run_case(Mutating(), case).status == "pass"
    assert case.inputs["q"] == [0.1, 0.3, 0.2, 0.9, 0.4]
