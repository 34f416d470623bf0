"""A policy set is saved atomically (A-152): a real ``refimpl train`` killed by real signals at many moments
of its save, a full disk, and a second writer all leave the target loading as the whole old set or the
whole new set, never a mix and never nothing.

The child processes are real ``refimpl train --episodes 5`` runs. To hit the short save window on purpose,
a child may replace the ``os`` module *of refimpl.policy_saving only* by a proxy that counts the save's
system calls and, at call number K, announces it on stderr and sleeps until the test's signal arrives. The
package itself has no test hook; unhooked children are killed at spread delays as well.
"""

import contextlib
import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from refimpl.policy_saving import save_policies
from refimpl.policy_store import load_policies

ROOT = Path(__file__).resolve().parents[2]
CHILD = """
import atexit, os, sys, time
import refimpl.files as files
import refimpl.policy_saving as store
stop_at, calls = int(sys.argv[1]), []
class Pausing:
    def __getattr__(self, name):
        return getattr(os, name)
def pausing(name):
    real = getattr(os, name)
    def call(*args, **kwargs):
        calls.append(name)
        if len(calls) == stop_at:
            sys.stderr.write(f"STOP {name}\\n")
            sys.stderr.flush()
            time.sleep(float(sys.argv[4]))  # long enough for the signal, short where the save defers it
        return real(*args, **kwargs)
    return call
proxy = Pausing()
for name in ("open", "write", "fsync", "close", "mkdir", "rename", "replace", "unlink", "lstat"):
    setattr(proxy, name, pausing(name))
store.os = files.os = proxy  # the policy store and its one writer
atexit.register(lambda: sys.stderr.write("CALLS " + " ".join(calls) + "\\n"))
from refimpl.cli import main
sys.exit(main(["train", "--out", sys.argv[2], "--episodes", "5", "--seed", sys.argv[3], "--force"]))
"""
ENV = os.environ | {"PYTHONPATH": str(ROOT)}
SIGNALS = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)


def child(stop_at, out, seed=0, pause=3.0):
    command = [sys.executable, "-c", CHILD, str(stop_at), str(out), str(seed), str(pause)]
    return subprocess.Popen(
        command, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=ENV, start_new_session=True
    )


def kill(process, sig):
    """SIGTERM to the process, as ``kill PID`` sends it; SIGINT and SIGKILL to its whole process group, as
    Ctrl-C and a killed session do. Whatever survives is then killed, so no worker outlives the test."""
    if sig == signal.SIGTERM:
        process.send_signal(sig)
    else:
        os.killpg(process.pid, sig)
    try:
        process.communicate(timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()


def wait_for_stop(process):
    """Read the child's stderr up to its announced moment; the announced call, or "" if the run ended."""
    while True:
        line = process.stderr.readline()
        if line.startswith("STOP") or line == "":
            return line.removeprefix("STOP ").strip()


def fingerprint(folder):
    return {label: [n.to_bytes() for n in p.networks] for label, p in load_policies(folder).items()}


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    """The old set (seed 1), the new set (seed 0) a run writes, and the system calls of its save."""
    base = tmp_path_factory.mktemp("sets")
    runs = {}
    for seed, name in ((1, "old"), (0, "new")):
        if name == "new":
            shutil.copytree(base / "old", base / name)  # a run that replaces a set, as the tests do
        process = child(0, base / name, seed)
        _, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
        runs[name] = err.strip().splitlines()[-1].split()[1:]
    return base / "old", base / "new", runs["new"], fingerprint(base / "old"), fingerprint(base / "new")


def moments(calls):
    """Every structural call of the save (folders, renames, fsyncs, the lock) and a spread of the writes."""
    structural = [k for k, name in enumerate(calls, 1) if name in {"mkdir", "rename", "unlink"}]
    spread = list(range(1, len(calls) + 1, max(1, len(calls) // 6)))
    return sorted({*structural, *spread, len(calls) - 1})


def kill_at(sets, tmp_path, k, sig):
    old, _, _, before, after = sets
    target = tmp_path / f"at{k}" / "weights"
    shutil.copytree(old, target)
    process = child(k, target)
    wait_for_stop(process)
    kill(process, sig)
    loaded = fingerprint(target)
    assert loaded in (before, after), f"killed at call {k} by {sig!r}: a set that is neither old nor new"
    leftovers = sorted(p.name for p in target.parent.iterdir() if p.name != "weights")
    if sig != signal.SIGKILL:
        assert leftovers == [], f"{sig!r} at call {k} left {leftovers}"
    return loaded == after


def test_a_save_killed_at_any_moment_loads_as_the_old_or_the_new_set(sets, tmp_path):
    calls = sets[2]
    points = moments(calls)
    assert len(points) >= 12 and "rename" in calls and "fsync" in calls
    with ThreadPoolExecutor(3) as pool:
        jobs = [pool.submit(kill_at, sets, tmp_path, k, SIGNALS[i % 3]) for i, k in enumerate(points)]
        outcomes = [job.result() for job in jobs]
    assert not outcomes[0] and outcomes[-1]  # both sides of the swap were seen


def test_a_save_killed_at_spread_delays_loads_as_the_old_or_the_new_set(sets, tmp_path):
    old, _, _, before, after = sets
    started = time.perf_counter()
    run = child(0, tmp_path / "timing", 0)
    run.communicate(timeout=300)
    duration = time.perf_counter() - started
    for i, fraction in enumerate((0.8, 0.9, 0.95, 1.0)):
        target = tmp_path / f"delay{i}" / "weights"
        shutil.copytree(old, target)
        process = child(0, target)
        time.sleep(duration * fraction)
        kill(process, SIGNALS[i % 3])
        assert fingerprint(target) in (before, after)


def test_the_next_save_finishes_or_undoes_a_killed_one(sets, tmp_path):
    """SIGKILL between the two renames of the swap leaves the folder absent: the loader reads the whole
    new set where the save left it, and the next save completes the swap and clears every leftover."""
    old, _, calls, before, after = sets
    last_rename = [k for k, name in enumerate(calls, 1) if name == "rename"][2]  # the new set moves in
    target = tmp_path / "weights"
    shutil.copytree(old, target)
    process = child(last_rename, target)
    assert wait_for_stop(process) == "rename"
    kill(process, signal.SIGKILL)
    assert not target.exists() and fingerprint(target) == after
    rerun = child(0, target, 1)
    _, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    assert fingerprint(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["weights"]


def test_a_second_writer_is_refused_while_the_first_saves(sets, tmp_path):
    old, _, calls, before, _ = sets
    target = tmp_path / "weights"
    shutil.copytree(old, target)
    first = child(len(calls) // 2, target, pause=120.0)  # in the middle of writing the files
    assert wait_for_stop(first)
    second = subprocess.run(
        [sys.executable, "-m", "refimpl.cli", "train", "--out", str(target), "--episodes", "5", "--force"],
        capture_output=True, text=True, env=ENV, timeout=300, check=False,
    )  # fmt: skip
    assert second.returncode == 2 and "is being written by another process" in second.stderr
    assert "training 4 scenarios" not in second.stderr  # refused before training
    kill(first, signal.SIGTERM)
    assert fingerprint(target) == before


class FullDisk:
    """``os`` for refimpl.policy_saving, whose ``write`` fails with ENOSPC from its n-th call on."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def __getattr__(self, name):
        return getattr(os, name)

    def write(self, fd, data):
        self.calls += 1
        if self.calls >= self.n:
            raise OSError(errno.ENOSPC, "No space left on device")
        return os.write(fd, data)


@pytest.mark.parametrize("n", [1, 2, 5, 12, 23])
def test_a_full_disk_leaves_the_old_set_and_no_debris(tiny_set, tmp_path, monkeypatch, n):
    folder, results = tiny_set
    target = tmp_path / "weights"
    shutil.copytree(folder, target)
    before = fingerprint(target)
    import refimpl.files as files
    import refimpl.policy_saving as store

    full = FullDisk(n)
    monkeypatch.setattr(store, "os", full)
    monkeypatch.setattr(files, "os", full)  # the one writer of the set's files
    with pytest.raises(OSError, match="No space left on device"):
        save_policies(results[::-1], target, force=True)
    monkeypatch.undo()
    assert fingerprint(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["weights"]


def test_a_full_disk_is_one_line_from_the_cli(tmp_path):
    code = (
        "import errno, os, sys\n"
        "import refimpl.policy_saving as store\n"
        "class Full:\n"
        "    def __getattr__(self, name): return getattr(os, name)\n"
        "    def write(self, fd, data): raise OSError(errno.ENOSPC, 'No space left on device')\n"
        "import refimpl.files as files\n"
        "store.os = files.os = Full()\n"
        "from refimpl.cli import main\n"
        f"sys.exit(main(['train', '--out', {str(tmp_path / 'w')!r}, '--episodes', '5']))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=ENV, check=False
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1] == "refimpl: error: [Errno 28] No space left on device"
    assert sorted(p.name for p in tmp_path.iterdir()) == []
