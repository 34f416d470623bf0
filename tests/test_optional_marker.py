"""The ``optional`` marker (tests/conftest.py): every test of an opt-in feature carries it, so that
``python -m pytest -m optional`` after ``pip install -e ".[all]"`` runs all of them and only them."""

import ast
import re
from pathlib import Path

import conftest
import pytest

tomllib = pytest.importorskip("tomllib", reason="reading pyproject.toml needs Python >= 3.11")

TESTS = Path(__file__).resolve().parent
OPT_IN_MODULES = {m.split(".")[0] for modules in conftest.OPTIONAL.values() for m in modules}


def test_the_marker_names_the_opt_in_extras_and_the_browser():
    pyproject = tomllib.loads((TESTS.parent / "pyproject.toml").read_text(encoding="utf-8"))
    extras = set(pyproject["project"]["optional-dependencies"])
    assert set(conftest.OPTIONAL) - {"browser"} <= extras
    assert "optional(" in " ".join(pyproject["tool"]["pytest"]["ini_options"]["markers"])
    rule = r"optional\('gpu'\): must be one of pettingzoo, dask, docs, browser"
    with pytest.raises(ValueError, match=rule):
        conftest.missing("gpu")


def test_a_missing_feature_is_named_with_how_to_install_it(monkeypatch):
    monkeypatch.setenv("PATH", "")
    assert conftest.missing("browser") == "no chromium on PATH"
    monkeypatch.setitem(conftest.OPTIONAL, "dask", ("refimpl_no_such_module.sub",))
    assert conftest.missing("dask") == "refimpl_no_such_module.sub is not installed"


def marked(node: ast.AST) -> bool:
    return any("optional" in ast.unparse(d) for d in getattr(node, "decorator_list", []))


def test_every_test_that_imports_an_opt_in_module_carries_the_marker():
    unmarked = []
    for path in sorted(TESTS.rglob("test_*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        module_marked = any(
            isinstance(n, ast.Assign)
            and ast.unparse(n).startswith("pytestmark")
            and "optional" in ast.unparse(n)
            for n in tree.body
        )
        for function in (n for n in tree.body if isinstance(n, ast.FunctionDef)):
            used = {
                (node.names[0].name if isinstance(node, ast.Import) else node.module).split(".")[0]
                for node in ast.walk(function)
                if isinstance(node, ast.Import) or (isinstance(node, ast.ImportFrom) and node.module)
            } | set(re.findall(r"importorskip\(['\"]([\w.]+)['\"]", ast.unparse(function)))
            if used & OPT_IN_MODULES and not (marked(function) or module_marked):
                unmarked.append(f"{path.name}::{function.name}")
    assert unmarked == []
