"""Tests of refimpl.sweeps: executor-independent results, in task order."""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from refimpl import sweeps
from refimpl.baselines import Greedy
from refimpl.evaluation import evaluate
from refimpl.policies import QPolicy
from refimpl.qnet import QNetwork
from refimpl.sweeps import EvaluationTask, evaluate_sweep, pool_map, run_evaluation, sweep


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


@pytest.mark.optional("dask")
def test_evaluations_on_a_local_dask_cluster():
    import distributed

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


def _half_sent(_):
    """A worker killed part-way through sending its result: the length of a long message, then nothing."""
    import struct

    sweeps._CONNECTION._send(struct.pack("!i", 1 << 20))
    os.kill(os.getpid(), signal.SIGKILL)


def _killed(_):
    os.kill(os.getpid(), signal.SIGKILL)


def _hungry(_):
    """A worker that runs out of memory under an address-space limit (RLIMIT_AS)."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, resource.RLIM_INFINITY))
    return bytearray(2 << 30)


def _slow(seconds):
    time.sleep(seconds)
    return seconds


def _refuse(x):
    raise ValueError(f"x={x}: refused")


@pytest.mark.parametrize(
    ("function", "error", "pattern"),
    [
        (_half_sent, ChildProcessError, r"a worker process of the sweep died \(killed by SIGKILL"),
        (_killed, ChildProcessError, r"died \(killed by SIGKILL: out of memory, or killed\)"),
        (_hungry, MemoryError, None),
        (_refuse, ValueError, r"x=\d: refused"),
    ],
)
def test_a_failing_worker_stops_the_pool_at_once_and_leaves_no_process(function, error, pattern):
    """The hangs of issue 21: a worker dying (killed mid-result, out of memory) or failing stops the
    whole pool, the error is raised in the caller, and no worker outlives the call."""
    started = time.monotonic()
    with pytest.raises(error, match=pattern):
        pool_map(function, [1, 2, 3], 2, initializer=time.sleep, initargs=(0.01,))
    assert time.monotonic() - started < 20
    assert multiprocessing.active_children() == []


def test_an_interrupt_in_the_caller_stops_every_busy_worker():
    def interrupt(index, result):
        raise KeyboardInterrupt

    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        pool_map(_slow, [0.0, 60.0, 60.0], 2, on_result=interrupt)
    assert time.monotonic() - started < 20  # not the 60 s the busy worker would take
    assert multiprocessing.active_children() == []


def test_pool_map_returns_in_task_order_and_passes_notes():
    seen, notes = [], []
    assert sweep(_square, [3, 1, 2], progress=seen.append) == [9, 1, 4] == seen
    assert pool_map(_noting, [5, 6], 2, on_note=notes.append) == [5, 6]
    assert sorted(notes) == [("note", 5), ("note", 6)]
    with pytest.raises(RuntimeError, match=r"note\(\) is for the workers"):
        sweeps.note(1)


def _noting(x):
    sweeps.note(("note", x))
    return x


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie has ended)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            return "\nState:\tZ" not in status.read()
    except FileNotFoundError:
        return False


LINUX = os.path.isdir("/proc/self/task")

INTERRUPTED_DURING_START = """
import multiprocessing.popen_fork, os, signal, threading, time
from refimpl.sweeps import pool_map
signal.signal(signal.SIGINT, signal.default_int_handler)  # as a command has it, even in the background
threading.Thread(target=time.sleep, args=(60,), daemon=True).start()  # as a progress bar's monitor thread
launch = multiprocessing.popen_fork.Popen._launch
def launch_then_interrupt(self, process_obj):
    launch(self, process_obj)
    os.kill(os.getpid(), signal.SIGINT)  # the main thread blocks it: the other thread takes it
    time.sleep(1.0)  # time for that thread to run, even on a loaded machine
multiprocessing.popen_fork.Popen._launch = launch_then_interrupt
try:
    pool_map(time.sleep, [30.0], 1)
except KeyboardInterrupt:
    tasks = [f"/proc/self/task/{t}/children" for t in os.listdir("/proc/self/task")]
    children = [int(c) for task in tasks for c in open(task).read().split()]
    print("children left:", children, flush=True)
    for child in children:
        os.kill(child, signal.SIGKILL)
"""


@pytest.mark.skipif(not LINUX or multiprocessing.get_start_method() != "fork", reason="Linux, fork workers")
def test_an_interrupt_taken_by_another_thread_while_a_worker_starts_leaves_no_worker():
    """The hang of issue 21 (`train` after its banner): another thread took Ctrl-C while the caller
    started a worker, the interrupt was raised inside start() before the process object knew its child,
    and that worker outlived the command, holding its output open."""
    done = subprocess.run([sys.executable, "-c", INTERRUPTED_DURING_START], capture_output=True, text=True,
                          timeout=60)  # fmt: skip
    assert done.stdout.strip() == "children left: []", done.stdout + done.stderr


PARENT_KILLED = r"""
import os, sys, time
from refimpl.sweeps import pool_map
def started():
    os.write(1, f"{os.getpid()}\n".encode())
pool_map(time.sleep, [2.0], 2, initializer=started)
"""


@pytest.mark.skipif(not LINUX, reason="reads /proc")
def test_workers_end_when_their_parent_is_killed():
    """A parent killed outright (the OOM killer, SIGKILL) cannot stop its workers: each must read the end
    of its pipe, so none may hold the parent's end open itself."""
    parent = subprocess.Popen([sys.executable, "-c", PARENT_KILLED], stdout=subprocess.PIPE, text=True)
    workers = [int(parent.stdout.readline()) for _ in range(2)]  # the workers' pids, once they run
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert left == []
