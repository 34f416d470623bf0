"""The index of the paper (refimpl.paper.INDEX) against the code, the tests, the vectors and the docs:
every equation (1)–(12) has its function and its test, every name resolves, every cited register id
exists, every register entry is cited or marked doc-only, and docs/equations.md and the case counts of
docs/conformance.md print the index and the shipped vectors."""

import ast
import fnmatch
import inspect
import re
from pathlib import Path

import pytest

from refimpl.conformance.cases import FILES
from refimpl.conformance.generate import files_table
from refimpl.conformance.vectors import load_vectors, vector_paths
from refimpl.paper import INDEX, entry_of_vector, markdown_table, resolve

ROOT = Path(__file__).resolve().parent.parent
REGISTER = ROOT / "docs" / "ambiguities.md"
ID = r"(?<![\w-])A-\d{3}(?!\d)"
RANGE = re.compile(rf"({ID})\s*[–-]\s*({ID})")
DOC_ONLY = "**Doc-only**"
CONVENTIONS = ("A-010", "A-090")  # cited once per module, in its docstring
MISSPELT = re.compile(r"\beqs?\. \(|\bEquations? \(|\bEq\.\(|\bEq \(")


def _register() -> dict[str, str]:
    """Register entries by id: the text from the entry's heading to the next heading."""
    parts = re.split(r"^(?=#{2,3} )", REGISTER.read_text(encoding="utf-8"), flags=re.M)
    return {m.group(1): part for part in parts if (m := re.match(r"### (A-\d{3})\b", part))}


ENTRIES = _register()


def _citing_files() -> list[Path]:
    files = [*ROOT.glob("refimpl/**/*.py"), *ROOT.glob("refimpl/conformance/vectors/*.json")]
    files += [*ROOT.glob("tests/**/*.py"), *ROOT.glob("docs/**/*.md"), ROOT / "README.md"]
    return [path for path in files if path != REGISTER and path.is_file()]


def _cited(text: str) -> set[str]:
    """The ids a text cites, a range ``A-030 – A-033`` citing every registered id within it."""
    ids = set(re.findall(ID, text))
    for low, high in RANGE.findall(text):
        ids |= {i for i in ENTRIES if low <= i <= high}
    return ids


CITED = {path: _cited(path.read_text(encoding="utf-8")) for path in _citing_files()}


def _test_names(file: str) -> set[str]:
    tree = ast.parse((ROOT / "tests" / file).read_text(encoding="utf-8"))
    return {node.name for node in tree.body if isinstance(node, ast.FunctionDef | ast.ClassDef)}


@pytest.mark.parametrize("number", range(1, 13))
def test_every_equation_has_its_function_and_its_test(number):
    entries = [entry for entry in INDEX if number in entry.equations]
    assert entries, f"eq. ({number}) has no entry in refimpl.paper.INDEX"
    assert any(entry.functions and entry.tests for entry in entries)


@pytest.mark.parametrize("name", sorted({name for entry in INDEX for name in entry.functions}))
def test_every_function_of_the_index_exists_and_cites_its_place(name):
    try:
        target = resolve(name)
    except ImportError as error:  # a module of an optional extra that is not installed
        if "optional" not in str(error):
            raise
        pytest.skip(str(error))
    places = [entry for entry in INDEX if name in entry.functions]
    module = inspect.getmodule(target)
    text = (inspect.getdoc(target) or "") + (inspect.getdoc(module) or "")
    sections = {section for entry in places for section in re.findall(r"§[IVX]+(?:-[A-D])?", entry.place)}
    assert any(section in text for section in sections), f"{name}: its docstrings cite none of {sections}"


@pytest.mark.parametrize("test", sorted({test for entry in INDEX for test in entry.tests}))
def test_every_test_of_the_index_exists(test):
    file, _, pattern = test.partition("::")
    assert (ROOT / "tests" / file).is_file(), f"no test file tests/{file}"
    assert fnmatch.filter(_test_names(file), pattern), f"no test in tests/{file} matches {pattern!r}"


def test_every_vector_function_has_exactly_one_entry_and_its_header_cites_it():
    functions = {name for spec in FILES for name in spec.functions}
    assert {name for entry in INDEX for name in entry.vectors} == functions
    for case in load_vectors():
        assert case.equation == entry_of_vector(case.function).place, case.id


def test_every_cited_register_id_exists():
    unknown = {f"{path.relative_to(ROOT)}: {i}" for path, ids in CITED.items() for i in ids - set(ENTRIES)}
    unknown |= {f"refimpl.paper: {i}" for entry in INDEX for i in entry.ambiguities if i not in ENTRIES}
    assert not unknown, sorted(unknown)
    within = {i for text in ENTRIES.values() for i in re.findall(ID, text)}
    assert within <= set(ENTRIES), sorted(within - set(ENTRIES))


def test_every_register_entry_is_cited_or_marked_doc_only():
    cited = set().union(*CITED.values())
    silent = [i for i, text in ENTRIES.items() if i not in cited and DOC_ONLY not in text]
    assert not silent, f"register entries cited nowhere and not marked {DOC_ONLY}: {silent}"


def test_module_wide_conventions_are_cited_once_per_module_in_its_docstring():
    for path in ROOT.glob("refimpl/**/*.py"):
        if path.parent.name == "cases" or path.name == "paper.py":
            continue  # data, not prose: the index and the cases' notes and flags carry ids by design
        text = path.read_text(encoding="utf-8")
        docstring = ast.get_docstring(ast.parse(text)) or ""
        for convention in CONVENTIONS:
            count = len(re.findall(rf"(?<![\w-]){convention}(?!\d)", text))
            assert count <= 1, f"{path.relative_to(ROOT)} cites {convention} {count} times"
            assert count == 0 or convention in docstring, (
                f"{path.relative_to(ROOT)}: {convention} not in docstring"
            )


def test_eq_is_spelled_one_way():
    files = [*ROOT.glob("refimpl/**/*.py"), *ROOT.glob("refimpl/conformance/vectors/*.json")]
    files += [ROOT / "docs" / "equations.md", ROOT / "docs" / "conformance.md"]
    wrong = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in files
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if MISSPELT.search(line)
    ]
    assert not wrong, "write 'Eq. (n)' or 'Eqs. (n)–(m)':\n" + "\n".join(wrong)


def test_equations_md_prints_the_index():
    text = (ROOT / "docs" / "equations.md").read_text(encoding="utf-8")
    assert markdown_table() in text, (
        "docs/equations.md must hold refimpl.paper.markdown_table():\n" + markdown_table()
    )


def test_conformance_md_prints_the_case_counts_of_the_shipped_vectors():
    text = (ROOT / "docs" / "conformance.md").read_text(encoding="utf-8")
    assert vector_paths(), "no shipped vectors"
    assert files_table() in text, "docs/conformance.md must hold generate.files_table():\n" + files_table()
