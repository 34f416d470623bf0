"""Tests of refimpl.sweeps: executor-independent results, in task order."""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from refimpl.baselines import Greedy
from refimpl.evaluation import evaluate
from refimpl.policies import QPolicy
from refimpl.qnet import QNetwork
from refimpl.sweeps import EvaluationTask, evaluate_sweep, run_evaluation, sweep


def _square(x: int) -> int:
    return x * x


def _tasks() -> list[EvaluationTask]:
    network = QNetwork.init(22, 11, (8,), rng=np.random.default_rng(0))
    teams = {"extended": (QPolicy(network, 10),), "bm": (Greedy(),)}
    return [
        EvaluationTask(
            n, r, teams[kind], missions=6, seed=seed, options={"pse_rooms": 10 if kind == "extended" else n}
        )
        for n, r in [(10, 3), (18, 5)]
        for kind in teams
        for seed in (0, 1)
    ]


def _serial(tasks: list[EvaluationTask]):
    return [
        evaluate(t.n_rooms, t.n_agents, list(t.team), missions=t.missions, seed=t.seed, **t.options)
        for t in tasks
    ]


def test_sweep_keeps_task_order_on_the_default_process_pool():
    assert sweep(_square, list(range(7))) == [x * x for x in range(7)]


def test_evaluations_equal_serial_on_processes_and_threads():
    tasks = _tasks()
    expected = _serial(tasks)
    assert evaluate_sweep(tasks) == expected
    with ThreadPoolExecutor(max_workers=3) as pool:
        assert evaluate_sweep(tasks, executor=pool) == expected


def test_run_evaluation_is_evaluate():
    task = _tasks()[1]
    assert run_evaluation(task) == _serial([task])[0]


def test_evaluations_on_a_local_dask_cluster():
    distributed = pytest.importorskip("distributed")
    tasks = _tasks()[:4]
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert evaluate_sweep(tasks, executor=client.get_executor()) == _serial(tasks)


def test_sweep_of_nothing():
    assert sweep(_square, []) == []


@pytest.mark.parametrize(
    ("function", "tasks", "executor", "pattern"),
    [
        (3, [1], None, r"function=3: must be callable"),
        (_square, "abc", None, r"tasks='abc': must be a sequence of task specifications"),
        (_square, {1, 2}, None, r"tasks=\{1, 2\}: must be a sequence"),
        (_square, [1], "pool", r"executor='pool': must be a concurrent.futures.Executor or None"),
    ],
)
def test_sweep_rejects(function, tasks, executor, pattern):
    with pytest.raises(TypeError, match=pattern):
        sweep(function, tasks, executor=executor)


@pytest.mark.parametrize(
    ("kwargs", "error", "pattern"),
    [
        ({"team": [Greedy()]}, TypeError, r"team=\[Greedy\(\)\]: must be a non-empty tuple"),
        ({"team": ()}, TypeError, r"team=\(\): must be a non-empty tuple"),
        ({"missions": 0}, ValueError, r"missions=0: must be >= 1"),
        ({"seed": -1}, ValueError, r"seed=-1: must be >= 0"),
        ({"n_rooms": 1.5}, TypeError, r"n_rooms=1.5: must be an integer"),
        ({"options": [("l", 2)]}, TypeError, r"options=\[\('l', 2\)\]: must be a mapping"),
    ],
)
def test_evaluation_task_rejects(kwargs, error, pattern):
    arguments = {"n_rooms": 10, "n_agents": 3, "team": (Greedy(),)} | kwargs
    with pytest.raises(error, match=pattern):
        EvaluationTask(**arguments)


def test_run_evaluation_rejects_other_tasks():
    with pytest.raises(TypeError, match=r"task=\(10, 3\): must be an EvaluationTask"):
        run_evaluation((10, 3))


def test_sweep_reports_each_result_in_task_order():
    seen = []
    with ThreadPoolExecutor(2) as pool:
        results = sweep(abs, [-3, 1, -2, 5], executor=pool, progress=seen.append)
    assert results == seen == [3, 1, 2, 5]


HALF_SENT = """
import struct, sys, time
from concurrent.futures import wait
from refimpl.sweeps import interruptible_pool

def half_sent(_):
    # A worker stopped part-way through sending its result: the length of a long message, then nothing.
    caller = sys._getframe(1)
    while "result_queue" not in caller.f_locals:
        caller = caller.f_back
    caller.f_locals["result_queue"]._writer._send(struct.pack("!i", 1 << 20))
    time.sleep(600)

if __name__ == "__main__":
    try:
        with interruptible_pool(1) as pool:
            future = pool.submit(half_sent, 0)
            time.sleep(2.0)  # the header is in the pipe, and the manager thread reads the rest
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        print("stopped")
"""


def test_an_interrupted_pool_exits_although_a_worker_died_mid_result(tmp_path):
    """The hang a Ctrl-C once met (A-154): a worker terminated while it sent its result left the pool's
    manager thread waiting for the rest, and the interpreter waiting for that thread at exit."""
    script = tmp_path / "half_sent.py"
    script.write_text(HALF_SENT)
    root = Path(__file__).resolve().parents[1]
    env = os.environ | {"PYTHONPATH": str(root)}
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=60, check=False
    )
    assert done.returncode == 0 and done.stdout.strip() == "stopped", done.stderr
