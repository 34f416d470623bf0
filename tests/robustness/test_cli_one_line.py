"""No CLI input produces a traceback (issue 12): every failure is one line on stderr, ``refimpl: error: …``
(exit 2) or ``refimpl: internal error, please report: …`` (exit 70); Ctrl-C is ``refimpl: interrupted``
(exit 130) and SIGTERM ``refimpl: terminated`` (exit 143), and neither leaves partial output behind."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from refimpl import cli
from refimpl.policy_store import SHIPPED

ROOT = Path(__file__).resolve().parents[2]
EV = ["evaluate", "--rooms", 10, "--agents", 3]


def refimpl(*argv, cwd=None):
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-m", "refimpl.cli", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, env=env, cwd=cwd, timeout=120, check=False)


def one_line(result, status, pattern):
    assert result.returncode == status, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines and __import__("re").search(pattern, lines[-1]), result.stderr
    return lines[-1]


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["evaluate", "--rooms", 10**12, "--agents", 3], r"--rooms=1000000000000 .*needs up to .* available"),
        ([*EV, "--missions", 10**8], r"--missions=100000000 .*memory"),
        (
            [*EV, "--max-steps", 10**10],
            r"--max-steps=10000000000: .*memory",
        ),
        (["reproduce", "--missions", 10**8, "--out", "{tmp}/o"], r"--missions=100000000: .*memory"),
        (["train", "--budget", 10**12, "--out", "{tmp}/w"], r"--budget=1000000000000: .*memory"),
        (["train", "--episodes", 10**12, "--out", "{tmp}/w"], r"--episodes=1000000000000: .*memory"),
        (
            ["evaluate", "--rooms", "10**12", "--agents", 3],
            r"argument --rooms: invalid int value: '10\*\*12'",
        ),
        ([*EV, "--seed", 2**64], r"seed=18446744073709551616"),
        ([*EV, "--seed", -1], r"seed=-1: must be >= 0"),
        ([*EV, "--missions", 0], r"missions=0: must be >= 1"),
        (
            [*EV, "--policy", "extended", "--weights", "{tmp}"],
            r"no manifest",
        ),
        (
            [*EV, "--policy", "extended", "--weights", "{tmp}/deep"],
            r"manifest=.*deep/manifest.json'?: is not valid JSON here: it nests deeper",
        ),
        (["train", "--out", SHIPPED, "--episodes", 5], r"already holds a policy set; give --force"),
        (["train", "--out", "{tmp}/file", "--episodes", 5], r"is a file or a link, not a folder"),
        (["reproduce", "--out", "{tmp}/file"], r"--out=.*file'?: is a file or a link, not a folder"),
        (["reproduce", "--out", "{tmp}/foreign"], r"fig2_training_reward.png exists and was not written by"),
        (["conformance", "--adapter", "no_such_module:factory"], r"no_such_module"),
    ],
)
def test_cli_failures_are_one_line(tmp_path, argv, pattern):
    (tmp_path / "file").write_text("not a folder")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "fig2_training_reward.png").write_bytes(b"\x89PNG\r\n\x1a\n someone's own figure")
    (tmp_path / "deep").mkdir()
    (tmp_path / "deep" / "manifest.json").write_text("[" * 100_000 + "]" * 100_000)
    argv = [str(a).replace("{tmp}", str(tmp_path)) for a in argv]
    started = time.perf_counter()
    result = refimpl(*argv)
    one_line(result, 2, r"^refimpl: error: .*" + pattern)
    assert "training 4 scenarios" not in result.stderr  # refused before any work
    assert time.perf_counter() - started < 60
    assert (tmp_path / "foreign" / "fig2_training_reward.png").read_bytes().endswith(b"own figure")


@pytest.mark.parametrize("error", [KeyError("x"), AttributeError("y"), OverflowError("z"), RecursionError()])
def test_a_bug_is_one_internal_error_line_and_debug_shows_the_traceback(monkeypatch, capsys, error):
    def broken(args):
        raise error

    monkeypatch.setattr(cli, "_cmd_evaluate", broken)
    argv = ["evaluate", "--rooms", "10", "--agents", "3"]
    assert cli.main(argv) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"refimpl: internal error, please report: {type(error).__name__}")
    assert "--debug" in err
    assert cli.main([*argv, "--debug"]) == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and err.splitlines()[-1].startswith("refimpl: internal error")


@pytest.mark.parametrize("error", [MemoryError(), KeyboardInterrupt()])
def test_memory_errors_and_ctrl_c_in_process_are_one_line(monkeypatch, capsys, error):
    def failing(args):
        raise error

    monkeypatch.setattr(cli, "_cmd_evaluate", failing)
    status = cli.main(["evaluate", "--rooms", "10", "--agents", "3"])
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    if isinstance(error, MemoryError):
        assert status == 2 and err.startswith("refimpl: error: out of memory")
    else:
        assert status == 130 and err == "refimpl: interrupted\n"


@pytest.mark.parametrize(
    ("sig", "status", "word"), [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_a_signal_during_training_is_one_line_and_leaves_nothing(tmp_path, sig, status, word):
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    out = tmp_path / "set"
    command = [sys.executable, "-m", "refimpl.cli", "train", "--out", str(out), "--episodes", "100000"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    try:
        assert process.stderr.readline().startswith("training 4 scenarios")
        time.sleep(1.0)
        process.send_signal(sig)
        _, err = process.communicate(timeout=60)
    finally:  # whatever happens, no process of this test outlives it
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    assert process.returncode == status, err
    assert err.strip().splitlines()[-1] == f"refimpl: {word}" and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no set, no temporary folder, no lock


def test_a_command_started_with_ctrl_c_ignored_keeps_it_ignored(tmp_path):
    """A background job of a shell without job control starts with SIGINT ignored: the terminal's Ctrl-C
    (to the whole process group) leaves its training running, and SIGTERM still ends it in one line."""
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    out = str(tmp_path / "set")
    command = [sys.executable, "-m", "refimpl.cli", "train", "--out", out, "--episodes", "100000"]
    process = subprocess.Popen(
        command,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),  # in the child, before exec
    )
    try:
        assert process.stderr.readline().startswith("training 4 scenarios")
        time.sleep(1.0)
        os.killpg(process.pid, signal.SIGINT)
        with pytest.raises(subprocess.TimeoutExpired):
            process.wait(timeout=2.0)  # still training
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    assert process.returncode == 143, err
    assert err.strip().splitlines()[-1] == "refimpl: terminated" and "interrupted" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_the_reproduce_figures_are_replaced_only_when_refimpl_wrote_them(tmp_path):
    pytest.importorskip("matplotlib")
    first = refimpl("reproduce", "--missions", 1, "--out", tmp_path)
    assert first.returncode == 0, first.stderr
    again = refimpl("reproduce", "--missions", 1, "--out", tmp_path, "--json")
    assert again.returncode == 0, again.stderr
    assert len(json.loads(again.stdout)["rows"]) == 11
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig2_training_reward.png", "fig3_success_rate.png"]
