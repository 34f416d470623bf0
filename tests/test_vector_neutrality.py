"""The vectors mean the same in every language (refimpl.conformance.neutral): the shipped files pass
the generator's check, and each way a file could depend on Python's JSON reader is caught."""

import json

import pytest

from refimpl.conformance.neutral import check_language_neutral, neutral
from refimpl.conformance.vectors import vector_paths

PATHS = vector_paths()


@pytest.mark.parametrize("path", PATHS, ids=[path.name for path in PATHS])
def test_every_shipped_file_means_the_same_in_every_language(path):
    check_language_neutral(path.name, path.read_text(encoding="utf-8"))


def _file(case: dict) -> str:
    return json.dumps({"cases": [case]})


COUNTS = {"id": "mission_complete/x", "function": "mission_complete"}
INPUTS = {"l": 2, "reading": "equation", "initial_counts": None}


def test_an_integral_float_rejected_as_a_float_is_caught():
    case = COUNTS | {"inputs": {"counts": [3.0, 1.0]} | INPUTS}
    case["error"] = {"type": "TypeError", "argument": "counts", "match": "must hold integers"}
    with pytest.raises(RuntimeError, match=r"case mission_complete/x depends on how its numbers are written"):
        check_language_neutral("completion.json", _file(case))


def test_a_non_integral_float_says_not_an_integer_everywhere():
    case = COUNTS | {"inputs": {"counts": [3.5, 1.0]} | INPUTS}
    case["error"] = {"type": "TypeError", "argument": "counts", "match": "must hold integers"}
    check_language_neutral("completion.json", _file(case))


def test_a_wrong_recorded_output_is_caught():
    case = COUNTS | {"inputs": {"counts": [3, 1]} | INPUTS, "output": False}
    with pytest.raises(RuntimeError, match="expects False"):
        check_language_neutral("completion.json", _file(case))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('{"cases": [], "a": 1, "a": 2}', r"duplicate keys \['a'\]"),
        ('{"cases": [], "a": NaN}', "NaN is not JSON"),
        ('{"cases": [], "a": -Infinity}', "-Infinity is not JSON"),
        ('{"cases": [], "a": 1152921504606846976}', "beyond 2\\^53"),
        (
            '{"cases": [], "a": 1.0000000000000000001}',
            "reads differently as a double and as an exact decimal",
        ),
    ],
)
def test_texts_readers_disagree_on_are_refused(text, match):
    with pytest.raises(RuntimeError, match=match):
        check_language_neutral("f.json", text)


def test_the_neutral_reading_decides_integers_by_value():
    assert neutral({"a": [3.0, 3.5, True, None, "3"]}) == {"a": [3, 3.5, True, None, "3"]}
    assert type(neutral(3.0)) is int and type(neutral(3.5)) is float
    assert list(neutral({"a": 1, "b": 2}, reverse=True)) == ["b", "a"]
