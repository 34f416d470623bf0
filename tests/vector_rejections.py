"""The invalid cases of the conformance vectors, for the unit tests' reject tables.

A unit test parametrises over ``cases(function)`` and checks with ``assert_rejects`` that the module
function raises the declared error (type, argument named, message fragment) on the case's inputs; the
rules an input must break are then written once, in refimpl/conformance/cases/, and the unit tests keep
only the inputs no vector file can hold (NaN, numpy arrays, integral floats such as ``3.0``).
"""

import copy
from collections.abc import Callable
from typing import Any

import pytest

from refimpl.conformance.cases import Rejection, rejections


def cases(*functions: str) -> Any:
    """``pytest.param`` per invalid vector case of the functions, named by the case id."""
    return [pytest.param(case, id=case.id) for name in functions for case in rejections(name)]


def assert_rejects(call: Callable[..., Any], case: Rejection) -> None:
    """``call(**inputs)`` raises the case's error, naming its argument, with refimpl's message fragment."""
    with pytest.raises(case.raises.type) as info:
        call(**copy.deepcopy(case.inputs))
    assert case.raises.matches(info.value), f"{case.id}: {info.value}"
