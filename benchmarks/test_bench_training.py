"""Training throughput in environment (agent) steps per second: the reference and its vectorised twin.

Each round trains the PSE (10 rooms, 3 agents, 22 → 64 → 64 → 11 networks) on a fixed budget of agent
transitions, replays included; the steps per second are the budget over pytest-benchmark's median. Both
trainers run in one benchmark run, side by side (issue 15's target: the twin ≥ 20,000 per second on one
core, ``OPENBLAS_NUM_THREADS=1``). On a shared machine add ``--benchmark-timer time.process_time`` to
time CPU seconds instead of wall seconds.
"""

from __future__ import annotations

import pytest

from refimpl.fast.learning import train_batched
from refimpl.learning import TrainingConfig, train


@pytest.mark.parametrize("trainer", [train, train_batched], ids=["reference", "twin"])
def test_training_throughput(benchmark, smoke, trainer):
    config = TrainingConfig(transitions=500 if smoke else 20_000)
    result = benchmark.pedantic(trainer, args=(config, 0), rounds=1 if smoke else 3, iterations=1)
    benchmark.extra_info.update(transitions=result.transitions, episodes=result.episodes)
    if benchmark.stats is not None:
        benchmark.extra_info["steps_per_second"] = result.transitions / benchmark.stats["median"]
