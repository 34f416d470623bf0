"""The benchmarks still run: every benchmark once on small sizes (``--benchmark-disable``), in one process
(the ``-n auto`` of the test options starts no xdist worker for them: benchmarks/conftest.py)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_smoke_run():
    pytest.importorskip("pytest_benchmark")
    options = ["--benchmark-disable", "-vv", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "benchmarks", *options],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert " PASSED" in result.stdout and "[gw" not in result.stdout  # no xdist worker ran a benchmark
