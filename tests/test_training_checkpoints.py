"""Checkpoints of the training twin (refimpl.fast.checkpoints): a run stopped between episode batches and
started again from its checkpoint ends in the same bytes as a run that never stopped; a checkpoint of
another training, or a file that is not one, is refused with its rule."""

import io
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from refimpl.cli import main
from refimpl.fast import learning as fast_learning
from refimpl.fast.checkpoints import Checkpointing, TrainingState
from refimpl.fast.learning import _fingerprint, train_batched
from refimpl.learning import COMPANION_REPLAY, TrainingConfig
from refimpl.policy_store import load_policies

RING = TrainingConfig(n_rooms=5, n_agents=3, transitions=1_500, hidden=(8,), batch_size=8, memory_size=60)
HISTORY = TrainingConfig(
    n_rooms=4, n_agents=2, transitions=900, hidden=(8,), next_state="own", end_target="reward",
    **(COMPANION_REPLAY | {"batch_size": 16, "updates_per_replay": 3}),
)  # fmt: skip
EPISODES = TrainingConfig(n_rooms=6, n_agents=2, transitions=None, episodes=75, hidden=(8,), batch_size=8)


class _StopError(Exception):
    pass


def _stopped_after(batches):
    seen = []

    def progress(transitions):
        seen.append(transitions)
        if len(seen) == batches:
            raise _StopError

    return progress


def _same(one, other):
    assert [n.to_bytes() for n in one.networks] == [n.to_bytes() for n in other.networks]
    assert one.episode_rewards.tobytes() == other.episode_rewards.tobytes()
    assert one.transitions == other.transitions


@pytest.mark.parametrize("config", [RING, HISTORY, EPISODES], ids=["ring", "history", "episodes"])
def test_a_run_stopped_and_resumed_twice_ends_in_the_same_bytes(tmp_path, config):
    whole = train_batched(config, 4)
    checkpoint = Checkpointing(tmp_path / "run.npz", every=0)
    for batches in (2, 3):  # stopped after its 2nd batch, then 3 batches after the resume
        with pytest.raises(_StopError):
            train_batched(config, 4, progress=_stopped_after(batches), checkpoint=checkpoint)
    resumed = train_batched(config, 4, checkpoint=checkpoint)
    assert resumed.episodes > 5 * config.replay_every  # the stops fell inside the run
    _same(resumed, whole)


def test_a_finished_checkpoint_gives_the_result_without_training(tmp_path):
    checkpoint = Checkpointing(tmp_path / "run.npz", every=3600)
    seen = []
    first = train_batched(RING, 1, progress=lambda t: seen.append(os.path.exists(checkpoint.path)),
                          checkpoint=checkpoint)  # fmt: skip
    assert seen[0] is False and seen[-1] is True  # not written before an hour passed; written at the end
    again = []
    _same(train_batched(RING, 1, progress=again.append, checkpoint=checkpoint), first)
    assert again == []  # nothing left to play


def test_a_checkpoint_of_another_training_or_seed_is_refused(tmp_path):
    checkpoint = Checkpointing(tmp_path / "run.npz", every=0)
    with pytest.raises(_StopError):
        train_batched(RING, 1, progress=_stopped_after(1), checkpoint=checkpoint)
    other = TrainingConfig(**(RING.to_dict() | {"hidden": (8,), "gamma": 0.05}))
    with pytest.raises(
        ValueError, match=r"checkpoint=.*run\.npz.*another training \(gamma: 0\.001, not 0\.05\)"
    ):
        train_batched(other, 1, checkpoint=checkpoint)
    with pytest.raises(ValueError, match=r"checkpoint=.*training seed 1, not 2"):
        train_batched(RING, 2, checkpoint=checkpoint)


def _rewritten(path, **changes):
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    header = json.loads(arrays["header"].tobytes())
    for name, value in changes.items():
        if name in header:
            header[name] = value
        elif value is None:
            del arrays[name]
        else:
            arrays[name] = value
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())


@pytest.mark.parametrize(
    ("changes", "rule"),
    [
        ({"format": "other/1"}, r"its format must be 'refimpl-training-checkpoint/1'"),
        ({"theta": np.zeros((3, 5))}, r"its parameters and moments must have the shape"),
        ({"theta": np.full((3, 5), np.nan)}, r"its array 'theta' must be finite"),
        ({"actions": np.zeros((3, 60))}, r"its array 'actions' must be int64 with 2 dimensions"),
        ({"memory_cursor": np.array([60, 0, 0])}, r"its memories do not fit this training's replay memory"),
        (
            {"memory_size": np.array([-1, 0, 0])},
            r"its Adam steps, memory sizes and cursors must be 3 counts >= 0 each",
        ),
        ({"actions": np.full((3, 60), 6)}, r"its memories' actions must lie in \[0, 6\)"),
        ({"rewards": None}, r"its array 'rewards' must be float64"),
        ({"extra": np.zeros(2)}, r"holds the arrays"),
        ({"spawned": 1}, r"it books 10 episodes but spawned 1 episode generators"),
        ({"transitions": -3}, r"its transitions must be an integer >= 0"),
        ({"epsilon": "0x1.8p+1"}, r"its epsilon must lie in \[0, 1\]"),
        ({"epsilon": 0.5}, r"its epsilon must be a float in hex notation"),
        ({"replay_rng": {"bit_generator": "MT19937"}}, r"its replay generator must be a PCG64 state"),
        (
            {"replay_rng": {"bit_generator": "PCG64", "state": 3}},
            r"its replay generator must be a PCG64 state",
        ),
        ({"replay_rng": [1]}, r"its replay generator's state must be a JSON object"),
        (
            {"numerics": "0123456789abcdef"},
            r"was written by a refimpl that trains this config to other bytes \(numerics 0123456789abcdef, "
            r"this refimpl's [0-9a-f]{16}\); resume it with the refimpl that wrote it, or remove it",
        ),
        ({"numerics": 7}, r"its numerics must be a fingerprint string, got 7"),
        ({"cpu_seconds": -1.0}, r"its cpu_seconds must be a finite number >= 0, got -1\.0"),
        ({"cpu_seconds": "9"}, r"its cpu_seconds must be a finite number >= 0, got '9'"),
    ],
    ids=lambda value: str(value)[:40],
)
def test_a_damaged_checkpoint_is_refused_with_its_rule(tmp_path, changes, rule):
    checkpoint = Checkpointing(tmp_path / "run.npz", every=0)
    with pytest.raises(_StopError):
        train_batched(RING, 1, progress=_stopped_after(1), checkpoint=checkpoint)
    _rewritten(checkpoint.path, **changes)
    with pytest.raises(ValueError, match=rf"checkpoint='.*run\.npz': {rule}"):
        train_batched(RING, 1, checkpoint=checkpoint)


def _header_of(path):
    with np.load(path, allow_pickle=False) as archive:
        return json.loads(archive["header"].tobytes())


def test_a_checkpoint_names_its_arithmetic_and_one_from_before_the_fingerprint_still_resumes(tmp_path):
    checkpoint = Checkpointing(tmp_path / "run.npz", every=0)
    with pytest.raises(_StopError):
        train_batched(HISTORY, 3, progress=_stopped_after(2), checkpoint=checkpoint)
    assert _header_of(checkpoint.path)["numerics"] == _fingerprint(HISTORY, 3)
    with np.load(checkpoint.path, allow_pickle=False) as archive:  # as refimpl wrote it before 2026-12-20
        arrays = {name: archive[name] for name in archive.files}
    header = _header_of(checkpoint.path)
    del header["numerics"], header["cpu_seconds"]
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    checkpoint.path.write_bytes(buffer.getvalue())
    _same(train_batched(HISTORY, 3, checkpoint=checkpoint), train_batched(HISTORY, 3))
    assert _header_of(checkpoint.path)["numerics"] == _fingerprint(HISTORY, 3)  # named from the resume on
    assert _header_of(checkpoint.path)["cpu_seconds"] > 0  # counted from the resume on


def test_a_checkpoint_counts_the_cpu_time_of_its_training_across_resumes(tmp_path, monkeypatch):
    clock = [100.0]

    def process_time():  # one CPU second per call: the count does not depend on the machine's speed
        clock[0] += 1.0
        return clock[0]

    monkeypatch.setattr(fast_learning.time, "process_time", process_time)
    checkpoint = Checkpointing(tmp_path / "run.npz", every=0)
    with pytest.raises(_StopError):
        train_batched(RING, 1, progress=_stopped_after(2), checkpoint=checkpoint)
    first = _header_of(checkpoint.path)["cpu_seconds"]
    assert first >= 2.0  # the clock read at the start, then at two checkpoints
    clock[0] = 0.0  # a new process: its own clock, from zero
    train_batched(RING, 1, checkpoint=checkpoint)
    assert _header_of(checkpoint.path)["cpu_seconds"] >= first + 2.0  # the resumed run adds its own time


def test_the_fingerprint_is_the_arithmetic_of_the_config_and_seed(monkeypatch):
    first = _fingerprint(RING, 1)
    assert len(first) == 16 and first == _fingerprint(RING, 1)
    assert len({first, _fingerprint(RING, 2), _fingerprint(HISTORY, 1)}) == 3
    shifted = TrainingConfig(**(RING.to_dict() | {"hidden": (8,), "alignment": "shifted"}))
    assert _fingerprint(shifted, 1) != first  # a consensus reading the learners see
    targets = fast_learning._targets
    monkeypatch.setattr(fast_learning, "_targets", lambda *args: targets(*args) * (1 + 2**-40))
    assert _fingerprint(RING, 1) != first  # the Q targets' last bits
    monkeypatch.undo()
    assert _fingerprint(RING, 1) == first


@pytest.mark.parametrize(
    ("content", "rule"),
    [
        (b"not a zip file", r"not a readable \.npz archive \(not a zip archive\)"),
        (None, r"not a readable \.npz archive .*object arrays, which are refused"),  # never unpickled
        (b"", r"not a readable \.npz archive"),
        ("compressed", r"member 'header.npy' is compressed; refimpl writes uncompressed \.npz files"),
    ],
)
def test_a_file_that_is_no_checkpoint_is_refused_unread(tmp_path, content, rule):
    path = tmp_path / "run.npz"
    if content is None or content == "compressed":
        buffer = io.BytesIO()
        if content is None:
            np.savez(buffer, header=np.array([{"format": "x"}], dtype=object))
        else:
            np.savez_compressed(buffer, header=np.zeros(10**6, dtype=np.uint8))  # a small zip bomb
        content = buffer.getvalue()
    path.write_bytes(content)
    with pytest.raises(ValueError, match=rf"checkpoint='.*run\.npz': {rule}"):
        TrainingState.load(path, RING, 1)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs os.mkfifo")
def test_a_fifo_in_place_of_a_checkpoint_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "run.npz")
    with pytest.raises(ValueError, match=r"checkpoint=.*FIFO"):
        train_batched(RING, 1, checkpoint=Checkpointing(tmp_path / "run.npz"))


def test_checkpointing_checks_its_arguments():
    with pytest.raises(TypeError, match=r"path=3: must be a path"):
        Checkpointing(3)
    with pytest.raises(ValueError, match=r"every=-1: must be a number of seconds >= 0"):
        Checkpointing("run.npz", every=-1)
    with pytest.raises(ValueError, match=r"every=nan"):
        Checkpointing("run.npz", every=float("nan"))
    with pytest.raises(TypeError, match=r"every='60': must be a number of seconds"):
        Checkpointing("run.npz", every="60")


def test_train_resumes_from_its_checkpoints_folder(tmp_path, capsys):
    flags = ["train", "--episodes", "10", "--checkpoints", str(tmp_path / "checkpoints")]
    assert main([*flags, "--out", str(tmp_path / "whole")]) == 0
    assert "CPU-s (summed across their resumes)" in capsys.readouterr().err.splitlines()[-1]
    names = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    assert names == ["10Lx3A-seed0.npz", "18Lx5A-seed0.npz", "20Lx6A-seed0.npz", "25Lx8A-seed0.npz"]
    assert main([*flags, "--out", str(tmp_path / "again")]) == 0  # every training resumes finished
    whole, again = load_policies(tmp_path / "whole"), load_policies(tmp_path / "again")
    for label, policy in whole.items():
        assert [n.to_bytes() for n in policy.networks] == [n.to_bytes() for n in again[label].networks]
    (tmp_path / "file").write_bytes(b"")
    assert main(["train", "--episodes", "10", "--checkpoints", str(tmp_path / "file"),
                 "--out", str(tmp_path / "third")]) == 2  # fmt: skip
    assert "--checkpoints=" in capsys.readouterr().err
    for inside in ("fourth", "fourth/checkpoints"):  # refused before training, not at the save
        assert main(["train", "--episodes", "10", "--checkpoints", str(tmp_path / inside),
                     "--out", str(tmp_path / "fourth")]) == 2  # fmt: skip
        err = capsys.readouterr().err
        assert "must lie outside the policy set's folder" in err and "training 4 scenarios" not in err


KILLED_CHILD = """
import sys
from refimpl.fast.checkpoints import Checkpointing
from refimpl.fast.learning import train_batched
from refimpl.learning import COMPANION_REPLAY, TrainingConfig
config = TrainingConfig(n_rooms=4, n_agents=2, transitions=3_000, hidden=(8,), next_state="own",
                        **(COMPANION_REPLAY | {"batch_size": 16, "updates_per_replay": 20}))
train_batched(config, 5, checkpoint=Checkpointing(sys.argv[1], every=0),
              progress=lambda done: print(done, flush=True))
"""


def test_a_training_killed_at_any_moment_resumes_to_the_same_bytes(tmp_path):
    """Real processes killed (SIGKILL) at moments spread over the run: each start resumes from the last
    whole checkpoint (a write is a rename into place), and the run ends in the bytes of one that never
    stopped."""
    config = TrainingConfig(n_rooms=4, n_agents=2, transitions=3_000, hidden=(8,), next_state="own",
                            **(COMPANION_REPLAY | {"batch_size": 16, "updates_per_replay": 20}))  # fmt: skip
    whole = train_batched(config, 5)
    path, killed = tmp_path / "run.npz", 0
    env = os.environ | {"PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    for batches in (1, 3, 2, 4, 1):  # killed once this many more batches are reported
        child = subprocess.Popen([sys.executable, "-c", KILLED_CHILD, str(path)], env=env,
                                 stdout=subprocess.PIPE, text=True)  # fmt: skip
        for _ in range(batches):
            if not child.stdout.readline():
                break
        child.send_signal(signal.SIGKILL)
        killed += child.wait() == -signal.SIGKILL
        child.stdout.close()
    assert killed >= 3  # most starts died mid-run
    _same(train_batched(config, 5, checkpoint=Checkpointing(path, every=0)), whole)
