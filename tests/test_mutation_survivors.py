"""mutation/survivors.py sorts every surviving mutant of a run (A-142): the table of docs/conformance.md."""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "mutation" / "survivors.py"

SOURCE = """def check(x):
    if x < 0:
        fail("x", x, "must be >= 0")
    return x + 1
"""


def _mutant(line: int, old: str, new: str) -> str:
    return f"--- refimpl/demo.py\n+++ refimpl/demo.py\n@@ -{line},3 +{line},3 @@\n-{old}\n+{new}\n \n"


@pytest.fixture
def survivors():
    spec = importlib.util.spec_from_file_location("refimpl_survivors_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(
    ("old", "new", "kind"),
    [
        ('    fail("x", x, "must be >= 0")', '    fail("x", x, "XXmust be >= 0XX")', "message"),
        ('    fail("x", x, "must be >= 0")', '    fail("XXxXX", x, "must be >= 0")', "logic"),
        ('    if rule == "scaled":', '    if rule == "XXscaledXX":', "logic"),
        ('Reading = Literal["a", "b"]', 'Reading = Literal["XXaXX", "b"]', "annotation"),
        ("    rules: tuple[int, ...] | None = (", "    rules: tuple[int, ...] & None = (", "annotation"),
        ("    return x + 1", "    return x - 1", "logic"),
    ],
)
def test_the_shape_of_a_change(survivors, old, new, kind):
    assert survivors.shape([old], [new]) == kind


def test_survivors_are_sorted_by_shape_then_by_rule(survivors):
    text = "refimpl/demo.py: 3 mutants, 0 killed, 3 survived\n\n" + "\n".join(
        [
            _mutant(3, '        fail("x", x, "must be >= 0")', '        fail("x", x, "XXmust be >= 0XX")'),
            _mutant(4, "    return x + 1", "    return x - 1"),
        ]
    )
    sorted_ = survivors.sort_module(text, SOURCE, "demo")
    assert [(w, line) for w, line, *_ in sorted_["equivalent"]] == [("check", 3)]
    assert [(w, line, old, new) for w, line, _, old, new in sorted_["not killed"]] == [
        ("check", 4, "return x + 1", "return x - 1")
    ]
