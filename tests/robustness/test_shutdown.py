"""Every pool refimpl starts ends cleanly (issue 21, A-262): Ctrl-C, SIGTERM or a worker's death during a
real ``refimpl sensitivity`` (local processes, and a Dask LocalCluster with the dask extra) stop every
worker and print one line, exit 130 / 143 / 2 within seconds, with no traceback and no process left.

Ctrl-C goes to the whole process group, as a terminal sends it; SIGTERM to the process only, as ``kill``
sends it. Each run is in a session of its own, so the test can see every process it left behind.
"""

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = os.environ | {"PYTHONPATH": str(ROOT)}
STUDY = ["sensitivity", "--readings", "alignment,drift", "--missions", "400"]


def start(argv, **options):
    command = [sys.executable, "-m", "refimpl.cli", *map(str, argv)]
    return subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV,
        start_new_session=True, **options,
    )  # fmt: skip


def group_left(pid, grace=5.0):
    """The processes of the session ``pid`` led (zombies too), after up to ``grace`` seconds for them to
    go."""
    deadline = time.monotonic() + grace
    while True:
        found = subprocess.run(["ps", "-eo", "pid=,sid="], capture_output=True, text=True).stdout
        alive = [row[0] for row in map(str.split, found.splitlines()) if row[1:] == [str(pid)]]
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.2)


def stopped(process, send):
    """Send the signal, then (exit status, seconds to exit, stderr, processes left)."""
    send()
    sent = time.monotonic()
    try:
        _, err = process.communicate(timeout=60)
        seconds = time.monotonic() - sent
    finally:
        left = group_left(process.pid)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    return process.returncode, seconds, err, left


def check(result, status, word):
    code, seconds, err, left = result
    assert code == status, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == f"refimpl: {word}", err
    assert [line for line in err.strip().splitlines() if not line.startswith("sensitivity: ")] == [
        f"refimpl: {word}"
    ], err  # one line (a log's progress lines aside)
    assert seconds < 20 and left == [], (seconds, left)
    return seconds


def ctrl_c(process):
    return lambda: os.killpg(process.pid, signal.SIGINT)


def sigterm(process):
    return lambda: process.send_signal(signal.SIGTERM)


SIGNALS = [(ctrl_c, 130, "interrupted"), (sigterm, 143, "terminated")]


@pytest.mark.parametrize("delay", [0.3, 1.5, 3.0])
@pytest.mark.parametrize(
    ("send", "status", "word"), [(ctrl_c, 130, "interrupted"), (sigterm, 143, "terminated")]
)
def test_a_signal_stops_a_local_study_in_one_line(tmp_path, delay, send, status, word):
    process = start([*STUDY, "--out", tmp_path])
    time.sleep(delay)  # while it starts, loads the policies, or runs its tasks
    check(stopped(process, send(process)), status, word)
    assert not (tmp_path / "sensitivity.png").exists()


@pytest.mark.parametrize("delay", [0.0, 0.02])
@pytest.mark.parametrize(("send", "status", "word"), SIGNALS)
def test_a_signal_right_after_the_training_banner_stops_it_in_one_line(tmp_path, delay, send, status, word):
    """While ``refimpl train`` starts its workers (its progress bar's thread already running): the hang
    of issue 21, a worker started as the interrupt landed and left holding the command's stderr."""
    process = start(["train", "--out", tmp_path / "set"])
    assert process.stderr.readline().startswith("training 4 scenarios")
    time.sleep(delay)
    check(stopped(process, send(process)), status, word)
    assert not (tmp_path / "set").exists()


def test_a_dead_worker_stops_the_study_in_one_line(tmp_path):
    process = start([*STUDY, "--out", tmp_path])
    deadline, workers = time.monotonic() + 60, []
    while not workers and time.monotonic() < deadline:
        time.sleep(0.2)
        found = subprocess.run(["pgrep", "-P", str(process.pid)], capture_output=True, text=True).stdout
        workers = [int(pid) for pid in found.split()]
    assert workers, "no worker started"
    time.sleep(0.5)
    code, seconds, err, left = stopped(process, lambda: os.kill(workers[0], signal.SIGKILL))
    assert code == 2 and "Traceback" not in err, err
    assert err.strip().splitlines()[-1].startswith("refimpl: error: a worker process of the sweep died")
    assert "killed by SIGKILL" in err and seconds < 20 and left == []


OUT_OF_MEMORY = textwrap.dedent(
    """
    import resource, sys
    from refimpl.cli_safety import guarded
    from refimpl.sweeps import sweep

    def hungry(gib):
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, resource.RLIM_INFINITY))
        return len(bytearray(gib << 30))

    sys.exit(guarded(lambda: sweep(hungry, [2, 2, 2])))
    """
)


def test_a_worker_out_of_memory_under_rlimit_as_is_one_line(tmp_path):
    """A worker whose address space is limited runs out of memory: the parent stops the pool and prints
    one line (exit 2), in seconds, with no worker left."""
    process = subprocess.Popen(
        [sys.executable, "-c", OUT_OF_MEMORY], stderr=subprocess.PIPE, text=True, env=ENV,
        start_new_session=True,
    )  # fmt: skip
    code, seconds, err, left = stopped(process, lambda: None)
    assert code == 2 and err.strip().splitlines() == ["refimpl: error: out of memory (give smaller sizes; "
                                                      "see docs/security.md, Resources)"], err  # fmt: skip
    assert seconds < 20 and left == []


@pytest.mark.parametrize(
    ("send", "status", "word"), [(ctrl_c, 130, "interrupted"), (sigterm, 143, "terminated")]
)
@pytest.mark.parametrize("delay", [1.0, 6.0])
@pytest.mark.optional("dask")
def test_a_signal_stops_a_dask_local_cluster_in_one_line(tmp_path, delay, send, status, word):
    process = start([*STUDY, "--scheduler", "local", "--workers", "2", "--out", tmp_path])
    time.sleep(delay)  # while the cluster starts, or while it runs the tasks
    check(stopped(process, send(process)), status, word)


BUSY_PORT = textwrap.dedent(
    """
    import socket
    from refimpl.sensitivity.cluster import dask_executor

    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))  # Dask's default HTTP port, as another cluster holds it
        taken.listen()
    except OSError:
        pass  # held already
    with dask_executor("local", 1):
        pass
    print("done")
    """
)


@pytest.mark.optional("dask")
def test_a_local_cluster_beside_another_says_nothing_of_ports():
    """Two studies on one machine: the second LocalCluster's HTTP server takes a free port without Dask's
    "Port 8787 is already in use" warning on the terminal (the command's output stays its own lines)."""
    done = subprocess.run(
        [sys.executable, "-c", BUSY_PORT], capture_output=True, text=True, env=ENV, timeout=120, check=True
    )
    assert done.stdout.strip() == "done" and "already in use" not in done.stderr, done.stderr


LAUNCHES = textwrap.dedent(
    """
    import signal
    from multiprocessing import util
    from refimpl.sensitivity.cluster import dask_executor

    launches, spawn = [], util.spawnv_passfds

    def recorded(*args):
        launches.append(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []))
        return spawn(*args)

    util.spawnv_passfds = recorded
    with dask_executor("local", 3):
        pass
    print(launches)
    """
)


@pytest.mark.optional("dask")
def test_every_process_of_a_dask_local_cluster_is_launched_with_ctrl_c_blocked():
    """The tracker multiprocessing starts with the first worker unblocks Ctrl-C in the launching thread;
    a worker launched after it then meets a terminal's Ctrl-C in its interpreter's start, and prints a
    traceback (A-262). In a fresh interpreter, where no tracker runs yet."""
    done = subprocess.run(
        [sys.executable, "-c", LAUNCHES], capture_output=True, text=True, env=ENV, timeout=120, check=True
    )  # fmt: skip
    assert done.stdout.strip() == str([True] * 4), done.stdout  # the tracker, then three workers


def test_absurd_study_sizes_and_worker_counts_are_refused_before_any_work():
    for argv, pattern in (
        (["--missions", 10**12], "--missions=1000000000000 --seeds=4 seeds: the run needs up to"),
        (["--scheduler", "local", "--workers", 10**6], "--workers=1000000: must lie in 1 …"),
        (["--seeds", ",".join(map(str, range(4000))), "--missions", 10**5], "needs up to"),
    ):
        done = subprocess.run(  # the time-out tells work begun (hours) from a refusal
            [sys.executable, "-m", "refimpl.cli", "sensitivity", *map(str, argv)],
            capture_output=True, text=True, env=ENV, timeout=60, check=False,
        )  # fmt: skip
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert done.stderr.startswith("refimpl: error: ") and pattern in done.stderr
