"""refimpl ships py.typed, so the package type-checks: ``python -m mypy`` (settings in pyproject.toml)
reports no error, with the README's set-up and again with the typed opt-in extras installed, whose
modules mypy then checks refimpl against. Skipped where mypy is not installed (pip install -e '.[test]')."""

import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_reports_no_error():
    check_types()


@pytest.mark.optional("dask", "pettingzoo")
def test_mypy_reports_no_error_against_the_typed_extras():
    check_types()


def check_types():
    pytest.importorskip("mypy")
    # One incremental cache per checkout, outside the repository: a warm run takes about a second.
    key = hashlib.sha256(str(ROOT).encode()).hexdigest()[:12]
    cache = Path(tempfile.gettempdir()) / f"refimpl-mypy-cache-{key}"
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(cache)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success: no issues found" in result.stdout, result.stdout + result.stderr
