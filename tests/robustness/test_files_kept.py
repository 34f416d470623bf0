"""Issue 21: only regular files are read (A-260), no writer loses a file of the user's or writes through a
link (A-261, A-266, A-267), a second ``train --out`` is refused before it trains (A-265), and the lows."""

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from refimpl.conformance.vector_schema import VectorFileError, read_document
from refimpl.conformance.vectors import VECTORS_DIR
from refimpl.files import open_regular, write_file
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.policy_saving import save_policies
from refimpl.policy_store import load_policies
from refimpl.qnet import QNetwork

ROOT = Path(__file__).resolve().parents[2]
ENV = os.environ | {"PYTHONPATH": str(ROOT)}


def refimpl(*argv, timeout=120):
    command = [sys.executable, "-m", "refimpl.cli", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, env=ENV, timeout=timeout, check=False)


def one_line(result, status=2):
    assert result.returncode == status, result.stderr
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr
    return result.stderr


def one_set(folder):
    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=1, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0))
    save_policies([TrainingResult(config, 0, (network,), np.zeros(2), 1)], folder)
    return folder


# --- reading: regular files only ---------------------------------------------------------------------


def test_a_fifo_link_in_a_policy_folder_is_refused_in_one_line_at_once(tmp_path):
    folder = one_set(tmp_path / "set")
    os.mkfifo(tmp_path / "set" / "pipe")
    agent = folder / "2Lx1A-agent0.npz"
    agent.unlink()
    agent.symlink_to("pipe")  # a link that stays inside the folder, to a FIFO nobody writes
    # A blocking open of the FIFO would wait for ever: the run's time-out tells a hang from the refusal
    # (no bound on the process's start, which a loaded machine can stretch).
    result = refimpl("evaluate", "--rooms", 10, "--agents", 3, "--policy", "extended", "--weights", folder,
                     timeout=60)  # fmt: skip
    assert re.search(r"2Lx1A-agent0\.npz'?: is a FIFO \(named pipe\), not a regular file", one_line(result))


@pytest.mark.parametrize("where", ["manifest", "pattern"])
def test_a_fifo_as_a_manifest_or_a_pattern_file_is_refused_without_waiting(tmp_path, where):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    if where == "manifest":
        (tmp_path / "set").mkdir()
        (tmp_path / "set" / "manifest.json").symlink_to(fifo)
        with pytest.raises(ValueError, match=r"manifest=.*manifest\.json'?: is a FIFO"):
            load_policies(tmp_path / "set")
    else:
        from refimpl.conformance.harness import read_patterns

        with pytest.raises(ValueError, match=r"pattern file=.*fifo'?: is a FIFO"):
            read_patterns(fifo)


def test_open_regular_refuses_devices_and_keeps_os_errors(tmp_path):
    device = r"path='/dev/zero': is a character device, not a regular file"
    with pytest.raises(ValueError, match=device), open_regular("/dev/zero"):
        pass
    with pytest.raises(IsADirectoryError), open_regular(tmp_path):
        pass
    with pytest.raises(FileNotFoundError), open_regular(tmp_path / "missing"):
        pass


# --- writing: the user's files kept, no link written through ------------------------------------------


def test_write_file_never_writes_through_a_link_nor_over_a_file_it_may_not_replace(tmp_path):
    outside = tmp_path / "outside"
    outside.write_bytes(b"the user's")
    (tmp_path / "link").symlink_to(outside)
    with pytest.raises(ValueError, match=r"exists and refimpl may not replace it"):
        write_file(tmp_path / "link", b"new")
    write_file(tmp_path / "link", b"new", replace=lambda path: True)
    assert outside.read_bytes() == b"the user's" and (tmp_path / "link").read_bytes() == b"new"
    assert not (tmp_path / "link").is_symlink()  # the link was replaced as a name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "outside"]  # no temporary file left


def test_vectors_generate_keeps_a_users_file_and_a_link_out_of_the_folder(tmp_path):
    folder, outside = tmp_path / "vectors", tmp_path / "outside.json"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    outside.write_text("outside")
    (folder / "qnet.json").symlink_to(outside)
    refused = refimpl("vectors", "generate", folder)
    assert "holds files that are not refimpl's vectors (notes.txt, qnet.json)" in one_line(refused)
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt", "qnet.json"]
    forced = refimpl("vectors", "generate", folder, "--force")
    assert forced.returncode == 0, forced.stderr
    assert (folder / "notes.txt").read_text() == "mine" and outside.read_text() == "outside"
    assert not (folder / "qnet.json").is_symlink() and json.loads((folder / "qnet.json").read_text())
    again = refimpl("vectors", "generate", folder / "sub")  # an empty or missing folder, then a vector set
    assert again.returncode == 0 and refimpl("vectors", "generate", folder / "sub").returncode == 0


def test_a_report_link_or_a_foreign_report_file_is_refused_before_any_case(tmp_path):
    outside = tmp_path / "outside.json"
    outside.write_text("the user's")
    (tmp_path / "r.json").symlink_to(outside)
    (tmp_path / "mine.json").write_text("the user's own notes")
    for report, pattern in (("r.json", "is a link"), ("mine.json", "is not a refimpl report")):
        result = refimpl("conformance", "--adapter", "no_such_module:f", "--report", tmp_path / report)
        assert pattern in one_line(result)
    assert (
        outside.read_text() == "the user's" and (tmp_path / "mine.json").read_text() == "the user's own notes"
    )


def test_a_report_partial_link_is_not_written_through(tmp_path):
    """The old writer staged the report in ``r.json.partial``, through a link of that name."""
    outside = tmp_path / "outside"
    outside.write_text("the user's")
    (tmp_path / "r.json.partial").symlink_to(outside)
    result = refimpl("conformance", "--adapter", "no_such_module:f", "--report", tmp_path / "r.json")
    assert result.returncode == 2
    assert outside.read_text() == "the user's" and (tmp_path / "r.json.partial").is_symlink()
    assert json.loads((tmp_path / "r.json").read_text())["outcome"] == "error"


# --- the lock taken before training ------------------------------------------------------------------


def test_a_second_train_into_the_same_folder_is_refused_before_it_trains(tmp_path):
    out = tmp_path / "set"
    command = [sys.executable, "-m", "refimpl.cli", "train", "--out", str(out), "--episodes", "100000"]
    first = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)
    try:
        assert first.stderr.readline().startswith("training 4 scenarios")
        started = time.monotonic()
        second = refimpl("train", "--out", out, "--episodes", 5)
        seconds = time.monotonic() - started
        assert "is being written by another process" in one_line(second)
        assert "training 4 scenarios" not in second.stderr and seconds < 20
    finally:
        first.send_signal(signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            first.communicate(timeout=60)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(first.pid, signal.SIGKILL)
        first.wait()
    assert first.returncode == 143 and sorted(p.name for p in tmp_path.iterdir()) == []


# --- the lows ------------------------------------------------------------------------------------------


def test_a_seed_of_5000_digits_names_the_file_and_the_field(tmp_path):
    folder = one_set(tmp_path / "set")
    text = (folder / "manifest.json").read_text()
    (folder / "manifest.json").write_text(text.replace('"seed": 0', '"seed": ' + "9" * 5000))
    with pytest.raises(ValueError) as error:
        load_policies(folder)
    message = str(error.value)
    assert "manifest.json" in message and "scenarios.2Lx1A.seed" in message and "1000 digits" in message
    assert "Exceeds the limit" not in message and "\n" not in message


def test_train_with_no_episodes_is_one_line_without_its_banner(tmp_path):
    result = refimpl("train", "--episodes", 0, "--out", tmp_path / "w")
    assert one_line(result) == "refimpl: error: episodes=0: must be >= 1\n"
    assert list(tmp_path.iterdir()) == []


def test_the_training_banner_escapes_control_characters_of_out(tmp_path):
    out = tmp_path / "a\nb\x1b[31m"
    command = [sys.executable, "-m", "refimpl.cli", "train", "--out", str(out), "--episodes", "100000"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)
    try:
        banner = process.stderr.readline()
    finally:  # only the banner is under test; Ctrl-C during training: test_shutdown.py, test_training_runs.py
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate(timeout=60)
    assert banner.startswith("training 4 scenarios") and "\x1b" not in banner
    assert banner.rstrip("\n").endswith("a\\nb\\x1b[31m")


def test_16_mib_of_empty_arrays_in_a_vector_input_is_refused_before_parsing(tmp_path):
    document = json.loads((VECTORS_DIR / "completion.json").read_text(encoding="utf-8"))
    name = next(iter(document["cases"][0]["inputs"]))
    document["cases"][0]["inputs"][name] = "@"
    path = tmp_path / "completion.json"
    empty = "[" + ",".join(["[]"] * (5 << 20)) + "]"  # 15 MiB of [] (within the 16 MiB limit)
    path.write_text(json.dumps(document).replace('"@"', empty, 1), encoding="utf-8")
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(VectorFileError, match=r"holds 5,24\d,\d{3} arrays and objects, more than the limit"):
        read_document(path)
    grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) << 10
    assert grown < 4 * path.stat().st_size  # the file's bytes and their text, not 76 × the file
