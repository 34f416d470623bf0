"""docs/security.md, promise by promise: one test named after each promise, and a test that the page and
this file name the same promises. The deeper checks live in the other files of tests/robustness/; each
test here checks its promise directly, on the smallest case that could break it."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from refimpl.baselines import Greedy
from refimpl.completion import mission_complete
from refimpl.conformance.vectors import VECTORS_DIR, load_file
from refimpl.distribution import agent_counts
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.mission import run_mission
from refimpl.policy_saving import save_policies
from refimpl.policy_store import load_policies
from refimpl.qnet import QNetwork
from refimpl.subenvironments import asrp_action

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "security.md"
ENV = {"PYTHONPATH": str(ROOT)}


def promises():
    return re.findall(r"^- \*\*([a-z0-9-]+)\*\* —", PAGE.read_text(encoding="utf-8"), flags=re.M)


def test_every_promise_of_the_page_has_its_test_and_every_test_its_promise():
    tests = {name[len("test_promise_") :] for name in globals() if name.startswith("test_promise_")}
    assert sorted(p.replace("-", "_") for p in promises()) == sorted(tests)


def one_set(folder):
    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=1, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0))
    save_policies([TrainingResult(config, 0, (network,), np.zeros(2), 1)], folder)
    return folder


def refimpl(*argv):
    command = [sys.executable, "-m", "refimpl.cli", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, env=os.environ | ENV, check=False)


def test_promise_no_code_running_imports():
    from test_security_scan import PACKAGE, findings

    sources = sorted(PACKAGE.rglob("*.py"))
    name = lambda path: str(path.relative_to(PACKAGE.parent))  # noqa: E731
    assert [f for p in sources for f in findings(p.read_text(encoding="utf-8"), name(p))] == []
    assert findings("import subprocess\n") and findings("import subprocess\n", "refimpl/other.py")
    assert findings("import pickle\n") and findings("np.load(f)\n")


def test_promise_pickles_are_refused(tmp_path):
    import pickle

    path = tmp_path / "net.npz"
    path.write_bytes(pickle.dumps({"W0": np.ones(2)}))
    with pytest.raises(ValueError, match=r"net\.npz'?: not a readable \.npz archive .*pickled"):
        QNetwork.load(path)


def test_promise_malformed_content_is_one_value_error(tmp_path):
    folder = one_set(tmp_path / "set")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["scenarios"]["2Lx1A"]["transitions"] = -3
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError) as error:
        load_policies(folder)
    text = str(error.value)
    assert "\n" not in text and "manifest.json" in text and "scenarios.2Lx1A.transitions" in text


def test_promise_file_system_problems_stay_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        QNetwork.load(tmp_path / "missing.npz")
    with pytest.raises(IsADirectoryError):
        QNetwork.load(tmp_path)


def test_promise_bounded_reads(tmp_path):
    path = tmp_path / "huge.npz"
    with open(path, "wb") as handle:
        handle.truncate(1 << 40)  # a sparse terabyte
    with pytest.raises(ValueError, match=r"is larger than the limit of 67,108,864 bytes"):
        QNetwork.load(path)


def test_promise_deep_json_is_a_value_error(tmp_path):
    folder = one_set(tmp_path / "set")
    (folder / "manifest.json").write_text("[" * 100_000)
    with pytest.raises(ValueError, match=r"manifest\.json'?: is not valid JSON"):
        load_policies(folder)


def test_promise_incomplete_vector_files_are_refused(tmp_path):
    source = VECTORS_DIR / "completion.json"
    document = json.loads(source.read_text(encoding="utf-8"))
    case = document["cases"][0]
    case.pop("output", None)
    case.pop("error", None)
    path = tmp_path / "completion.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: case ")):
        load_file(path)


def test_promise_sizes_beyond_int64_are_refused():
    with pytest.raises(ValueError, match=r"int64 range"):
        mission_complete(np.array([2**63, 5], dtype=np.uint64), 2)
    with pytest.raises(ValueError, match=r"r="):
        agent_counts(2**63, 1)
    assert asrp_action(np.array([2**53, 2**53 + 1]), 2) == 1


def test_promise_paths_are_used_exactly_as_given(tmp_path):
    QNetwork.init(2, 2, (2,), rng=np.random.default_rng(0)).save(tmp_path / "agent")
    pytest.importorskip("matplotlib")
    from refimpl.plotting import plot_mission

    record = run_mission(6, 2, [Greedy()], rng=np.random.default_rng(0), max_steps=3)
    plot_mission(record, tmp_path / "figure")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["agent", "figure"]
    assert (tmp_path / "figure").read_bytes().startswith(b"\x89PNG")


def test_promise_manifests_name_plain_files_inside_their_folder(tmp_path):
    folder = one_set(tmp_path / "set")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["scenarios"]["2Lx1A"]["networks"] = [".."]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"networks\[0\]='\.\.': .*plain file name"):
        load_policies(folder)


def test_promise_policy_sets_are_saved_atomically(tmp_path, monkeypatch):
    """A full disk in the middle of a save leaves the old set whole and nothing beside it (the killed
    saves are in test_atomic_saves.py)."""
    import os

    import refimpl.files as files
    import refimpl.policy_store as store

    folder = one_set(tmp_path / "set")
    before = (folder / "2Lx1A-agent0.npz").read_bytes()

    class FullDisk:
        def __getattr__(self, name):
            return getattr(os, name)

        def write(self, fd, data):
            raise OSError(28, "No space left on device")

    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=2, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(1))
    monkeypatch.setattr(store, "os", FullDisk())
    monkeypatch.setattr(files, "os", FullDisk())  # the one writer of the set's files
    with pytest.raises(OSError, match="No space"):
        save_policies([TrainingResult(config, 1, (network,), np.zeros(3), 2)], folder, force=True)
    monkeypatch.undo()
    assert (folder / "2Lx1A-agent0.npz").read_bytes() == before and len(load_policies(folder)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]


def test_promise_policy_sets_are_replaced_only_with_force(tmp_path):
    result = refimpl("train", "--out", ROOT / "refimpl" / "weights", "--episodes", 5)
    assert result.returncode == 2 and "already holds a policy set; give --force" in result.stderr


def test_promise_reproduce_overwrites_only_its_own_figures(tmp_path):
    (tmp_path / "fig3_success_rate.png").write_bytes(b"mine")
    result = refimpl("reproduce", "--missions", 1, "--out", tmp_path)
    assert result.returncode == 2 and "was not written by refimpl" in result.stderr
    assert (tmp_path / "fig3_success_rate.png").read_bytes() == b"mine"


def test_promise_cli_failures_are_one_line():
    result = refimpl("evaluate", "--rooms", 0, "--agents", 3)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith("refimpl: error: ")


def test_promise_outputs_are_checked_before_any_work(tmp_path):
    (tmp_path / "file").write_text("x")
    result = refimpl("train", "--out", tmp_path / "file")
    assert result.returncode == 2 and "training" not in result.stderr.split("error:")[0]


def test_promise_absurd_sizes_are_refused_up_front():
    result = refimpl("evaluate", "--rooms", 10**12, "--agents", 3)
    assert result.returncode == 2 and "needs up to" in result.stderr and "available" in result.stderr


def test_promise_nothing_is_fetched():
    from test_security_scan import FORBIDDEN_MODULES

    assert {"socket", "urllib", "http", "requests"} <= FORBIDDEN_MODULES
    assert (ROOT / "refimpl" / "weights" / "manifest.json").is_file()
    assert load_policies()  # the shipped set loads from the package, offline


def test_promise_import_needs_numpy_only():
    extras = ("matplotlib", "tqdm", "dask", "pettingzoo")
    code = f"import sys, refimpl; print(sorted(m for m in {extras} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.stdout.strip() == "[]", result.stderr


def test_promise_the_replay_page_loads_nothing(tmp_path):
    from refimpl.show import write_replay

    record = run_mission(10, 3, [Greedy()], rng=np.random.default_rng(0))
    hostile = "</script><script>alert(1)</script>"
    page = write_replay(record, tmp_path / "m.html", title=hostile).read_text(encoding="utf-8")
    assert hostile not in page and "&lt;/script&gt;" in page
    assert '<meta http-equiv="Content-Security-Policy" content="default-src \'none\';' in page
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)
    assert "innerHTML" not in page and "eval(" not in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.html"], "no temporary file left"


def test_promise_only_regular_files_are_read(tmp_path):
    folder = one_set(tmp_path / "set")
    os.mkfifo(folder / "fifo")
    (folder / "2Lx1A-rewards.npy").unlink()
    (folder / "2Lx1A-rewards.npy").symlink_to("fifo")  # inside the folder, to a FIFO nobody writes
    with pytest.raises(ValueError, match=r"2Lx1A-rewards\.npy'?: is a FIFO \(named pipe\), not a regular"):
        load_policies(folder)


def test_promise_vector_files_are_bounded_in_values(tmp_path):
    from refimpl.conformance.vector_schema import MAX_CONTAINERS

    path = tmp_path / "completion.json"
    path.write_text("[" + ",".join(["[]"] * MAX_CONTAINERS) + "]")
    with pytest.raises(ValueError, match=r"holds 100,001 arrays and objects, more than the limit of 100,000"):
        load_file(path)


def test_promise_loads_follow_a_replacing_save(tmp_path, monkeypatch):
    """A save swaps a new set in while a load is between its manifest and its files: the load follows
    the swap and returns the whole new set (the real race: test_load_races.py)."""
    import refimpl.policy_store as store

    folder = one_set(tmp_path / "set")
    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=1, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(7))
    real, swapped = store._load_entry, []

    def swapping(*args):
        if not swapped:
            swapped.append(save_policies([TrainingResult(config, 7, (network,), np.ones(2), 1)], folder,
                                         force=True))  # fmt: skip
        return real(*args)

    monkeypatch.setattr(store, "_load_entry", swapping)
    assert load_policies(folder)["2Lx1A"].seed == 7 and swapped


def test_promise_a_second_train_is_refused_before_it_trains(tmp_path):
    from refimpl.policy_saving import locked_target

    with locked_target(tmp_path / "set"):  # as a running train holds it
        result = refimpl("train", "--out", tmp_path / "set", "--episodes", 5)
    assert result.returncode == 2 and "is being written by another process" in result.stderr
    assert "training" not in result.stderr.split("error:")[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_promise_writers_keep_the_users_files(tmp_path):
    (tmp_path / "vectors").mkdir()
    (tmp_path / "vectors" / "mine.txt").write_text("mine")
    result = refimpl("vectors", "generate", tmp_path / "vectors")
    assert result.returncode == 2 and "holds files that are not refimpl's vectors (mine.txt)" in result.stderr
    assert sorted(p.name for p in (tmp_path / "vectors").iterdir()) == ["mine.txt"]
    (tmp_path / "target").write_text("the user's")
    (tmp_path / "agent.npz").symlink_to(tmp_path / "target")
    QNetwork.init(2, 2, (2,), rng=np.random.default_rng(0)).save(tmp_path / "agent.npz")
    assert (tmp_path / "target").read_text() == "the user's"  # the link replaced, not written through


def test_promise_every_pool_stops_in_one_line(tmp_path):
    code = (
        "import os, signal, sys\n"
        "from refimpl.cli_safety import guarded\n"
        "from refimpl.sweeps import sweep\n"
        "def die(_): os.kill(os.getpid(), signal.SIGKILL)\n"
        "if __name__ == '__main__':\n"
        "    sys.exit(guarded(lambda: sweep(die, [1, 2])))\n"
    )
    script = tmp_path / "die.py"
    script.write_text(code)
    command = [sys.executable, str(script)]
    env = os.environ | ENV
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=60, check=False)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert "a worker process of the sweep died (killed by SIGKILL" in result.stderr


def test_promise_study_sizes_are_refused_up_front():
    result = refimpl("sensitivity", "--scheduler", "local", "--workers", 10**6)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "--workers=1000000" in result.stderr
    result = refimpl("sensitivity", "--missions", 10**12)
    assert result.returncode == 2 and "needs up to" in result.stderr and "available" in result.stderr
