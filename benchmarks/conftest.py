"""Shared fixtures of the benchmarks (issue 6).

Full run: ``python -m pytest benchmarks --benchmark-only``. Smoke run, seconds, every benchmark once on
small sizes: ``python -m pytest benchmarks --benchmark-disable``. The plain ``python -m pytest`` does not
collect this folder (``testpaths = ["tests"]``). The benchmarks run in one process: the ``-n auto`` of the
test options gives them no xdist workers (timings of parallel workers would disturb each other, and
pytest-benchmark switches itself off under xdist).
"""

from __future__ import annotations

import numpy as np
import pytest

from refimpl.experiments import SCENARIOS
from refimpl.policy_store import load_policies, scenario_label
from refimpl.qnet import QNetwork


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto`` (pyproject's addopts) starts no worker for the benchmarks: they run in this process."""
    return 0


@pytest.fixture(scope="session")
def smoke(request: pytest.FixtureRequest) -> bool:
    """True under ``--benchmark-disable``: run each benchmark once, on small sizes."""
    return bool(request.config.getoption("benchmark_disable"))


@pytest.fixture(scope="session")
def policies() -> dict[str, tuple[QNetwork, ...]]:
    """Label → networks of every Table I team: the shipped trained weights, or random networks of the
    same shape (64-64 hidden) when none ship."""
    try:
        return {label: stored.networks for label, stored in load_policies().items()}
    except (FileNotFoundError, ValueError):
        rng = np.random.default_rng(0)
        return {
            scenario_label(n, r): tuple(QNetwork.init(2 * (n + 1), n + 1, rng=rng) for _ in range(r))
            for n, r in SCENARIOS
        }


@pytest.fixture(scope="session")
def pse_networks(policies: dict[str, tuple[QNetwork, ...]]) -> tuple[QNetwork, ...]:
    """The three 10L×3A networks extended to every building."""
    return policies[scenario_label(10, 3)]
