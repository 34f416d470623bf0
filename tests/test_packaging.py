"""What a packager or a citer relies on: the licence in the wheel, a valid CITATION.cff, the version and
``python -m refimpl``."""

import importlib.metadata
import json
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import jsonschema
import pytest
import yaml

import refimpl

tomllib = pytest.importorskip("tomllib", reason="reading pyproject.toml needs Python >= 3.11")
ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_the_licence_is_mit_as_pyproject_says():
    assert PYPROJECT["license"] == "MIT" and PYPROJECT["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License\n") and "Permission is hereby granted, free of charge" in text


def test_citation_cff_is_valid_cff_1_2():
    schema = json.loads((ROOT / "tests" / "data" / "cff-1.2.0.schema.json").read_text(encoding="utf-8"))
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    jsonschema.Draft7Validator(schema, format_checker=jsonschema.FormatChecker()).validate(citation)
    assert citation["version"] == refimpl.__version__ and citation["license"] == PYPROJECT["license"]
    paper = citation["preferred-citation"]["title"]
    assert (
        paper
        == "Extending Decision-Making Policies in Partially Observable Environments for Active Perception"
    )


def test_an_invalid_citation_is_caught():
    schema = json.loads((ROOT / "tests" / "data" / "cff-1.2.0.schema.json").read_text(encoding="utf-8"))
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    del citation["authors"]
    with pytest.raises(jsonschema.ValidationError, match="'authors' is a required property"):
        jsonschema.validate(citation, schema)


def test_metadata_names_authors_and_classifiers():
    assert PYPROJECT["authors"] and PYPROJECT["classifiers"] and PYPROJECT["dynamic"] == ["version"]
    assert not any(c.startswith("License ::") for c in PYPROJECT["classifiers"])  # PEP 639: the expression


@pytest.mark.parametrize(
    "argv", [["-m", "refimpl", "--version"], ["-c", "import refimpl.cli; refimpl.cli.main()", "--version"]]
)
def test_version_and_python_m_refimpl(argv):
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout == f"refimpl {refimpl.__version__}\n"


def test_python_m_refimpl_runs_the_cli():
    done = subprocess.run(
        [sys.executable, "-m", "refimpl", "--help"], capture_output=True, text=True, cwd=ROOT
    )
    assert done.returncode == 0 and "reproduce" in done.stdout and "evaluate" in done.stdout
    wrong = subprocess.run(
        [sys.executable, "-m", "refimpl", "nonsense"], capture_output=True, text=True, cwd=ROOT
    )
    assert wrong.returncode == 2 and "invalid choice: 'nonsense'" in wrong.stderr


def test_installed_metadata_agrees_when_installed():
    try:
        installed = importlib.metadata.version("refimpl")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("refimpl is not installed (run from a plain checkout)")
    assert installed == refimpl.__version__


def test_the_wheel_carries_the_licence(tmp_path):
    """Builds a wheel offline from a copy of the sources (needs setuptools >= 77, from the test extra)."""
    setuptools = pytest.importorskip("setuptools")
    if int(setuptools.__version__.split(".")[0]) < 77:
        pytest.skip(f"setuptools {setuptools.__version__} is older than the build-system's >= 77")
    source = tmp_path / "src"
    shutil.copytree(ROOT / "refimpl", source / "refimpl", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    command = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "--no-deps",
        "--no-build-isolation",
        "-q",
        "-w",
        "dist",
        str(source),
    ]
    subprocess.run(command, cwd=tmp_path, check=True, capture_output=True)
    (wheel,) = (tmp_path / "dist").glob("refimpl-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    info = f"refimpl-{refimpl.__version__}.dist-info"
    assert f"{info}/licenses/LICENSE" in names
    metadata = zipfile.ZipFile(wheel).read(f"{info}/METADATA").decode()
    assert "License-Expression: MIT" in metadata and "License-File: LICENSE" in metadata
    assert "refimpl/__main__.py" in names and "refimpl/weights/manifest.json" in names
    assert {"refimpl/show/page.html", "refimpl/show/page.css", "refimpl/show/page.js"} <= set(names)


def test_the_sdist_ships_the_package_and_leaves_the_tests_to_the_repository(tmp_path):
    """The tests read the docs, CITATION.cff, CHANGELOG.md and .ci/run (README): the sdist leaves them out
    (MANIFEST.in) rather than ship a suite that cannot run from it."""
    setuptools = pytest.importorskip("setuptools")
    if int(setuptools.__version__.split(".")[0]) < 77:
        pytest.skip(f"setuptools {setuptools.__version__} is older than the build-system's >= 77")
    source = tmp_path / "src"
    for folder in ("refimpl", "tests"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md", "LICENSE", "MANIFEST.in"):
        shutil.copy(ROOT / name, source / name)
    build = "import sys; from setuptools import build_meta; print(build_meta.build_sdist(sys.argv[1]))"
    done = subprocess.run(
        [sys.executable, "-c", build, str(tmp_path / "dist")], cwd=source, check=True, capture_output=True
    )
    (name,) = done.stdout.decode().split()[-1:]
    with tarfile.open(tmp_path / "dist" / name) as sdist:
        names = {member.split("/", 1)[1] for member in sdist.getnames() if "/" in member}
    assert not [n for n in names if n.startswith("tests/")], "no tests in the sdist"
    assert {"README.md", "LICENSE", "pyproject.toml", "refimpl/show/page.js"} <= names
    assert "refimpl/weights/manifest.json" in names and "refimpl/conformance/vectors/missions.json" in names
