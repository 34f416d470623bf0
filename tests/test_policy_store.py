"""refimpl.policy_store: policy sets on disk, written atomically and read as hostile files."""

import hashlib
import json

import numpy as np
import pytest

from refimpl.cli import main
from refimpl.experiments import SCENARIOS
from refimpl.policy_saving import save_policies
from refimpl.policy_store import SHIPPED, load_policies, scenario_label


def _copy(folder, tmp_path):
    tmp_path.mkdir(parents=True, exist_ok=True)
    for path in folder.iterdir():
        (tmp_path / path.name).write_bytes(path.read_bytes())
    return tmp_path


def test_policy_set_round_trip(tiny_set):
    folder, results = tiny_set
    stored = load_policies(folder)
    assert sorted(stored) == sorted(scenario_label(n, r) for n, r in SCENARIOS)
    for result in results:
        label = scenario_label(result.config.n_rooms, result.config.n_agents)
        assert [n.to_bytes() for n in stored[label].networks] == [n.to_bytes() for n in result.networks]
        assert stored[label].episode_rewards.tobytes() == result.episode_rewards.tobytes()
        assert stored[label].config == result.config


def test_a_corrupted_network_file_is_refused(tiny_set, tmp_path):
    copy = _copy(tiny_set[0], tmp_path)
    target = copy / "10Lx3A-agent0.npz"
    target.write_bytes(target.read_bytes()[:-10] + b"0123456789")
    with pytest.raises(ValueError, match=r"10Lx3A-agent0.npz.*sha256"):
        load_policies(copy)


def test_a_pickled_rewards_file_is_refused(tiny_set, tmp_path):
    copy = _copy(tiny_set[0], tmp_path)
    np.save(copy / "10Lx3A-rewards.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    manifest = json.loads((copy / "manifest.json").read_text())

    digest = hashlib.sha256((copy / "10Lx3A-rewards.npy").read_bytes()).hexdigest()
    manifest["scenarios"]["10Lx3A"]["sha256"]["10Lx3A-rewards.npy"] = digest
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"pickle"):
        load_policies(copy)


E = "10Lx3A"


def entry(m):
    return m["scenarios"][E]


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: m.update(format_version=9), r"format_version 1"),
        (
            lambda m: entry(m)["networks"].__setitem__(0, "../../etc/passwd"),
            r"networks\[0\]=.*plain file",
        ),
        (lambda m: entry(m)["networks"].__setitem__(1, ".."), r"networks\[1\]='\.\.': .*plain file name"),
        (lambda m: entry(m).pop("seed"), r"entry '10Lx3A' is malformed"),
        (lambda m: entry(m)["config"].update(n_agents=4), r"disagree"),
        (lambda m: entry(m).update(seed=float("inf")), r"field scenarios\.10Lx3A\.seed: NaN and Infinity"),
        (
            lambda m: entry(m)["config"].update(beta=float("nan")),
            r"scenarios\.10Lx3A\.config\.beta: NaN",
        ),
        (lambda m: entry(m).update(seed=-1), r"field scenarios\.10Lx3A\.seed: seed=-1: must be >= 0"),
        (lambda m: entry(m).update(transitions=-5), r"field scenarios\.10Lx3A\.transitions: .*must be >= 1"),
        (lambda m: entry(m)["config"].update(transitions=-5), r"scenarios\.10Lx3A\.config: transitions=-5"),
        (
            lambda m: entry(m)["config"].update(alignment="diagonal"),
            r"scenarios\.10Lx3A\.config: alignment='diagonal': must be one of",
        ),
        (
            lambda m: entry(m).update(episodes=True),
            r"scenarios\.10Lx3A\.episodes: .*an integer",
        ),
        (lambda m: entry(m)["config"].update(hidden=[9]), r"10Lx3A-agent0\.npz.*hidden \[9\]\) requires"),
        (lambda m: entry(m)["sha256"].pop("10Lx3A-rewards.npy"), r"scenarios\.10Lx3A\.sha256=.*each listed"),
    ],
)
def test_a_bad_manifest_is_refused_naming_the_file_and_the_field(tiny_set, tmp_path, edit, match):
    copy = _copy(tiny_set[0], tmp_path)
    manifest = json.loads((copy / "manifest.json").read_text())
    edit(manifest)
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=match) as error:
        load_policies(copy)
    assert str(copy) in str(error.value) and "\n" not in str(error.value)


def rewrite(folder, name, content):
    """Replace a file of the set and record its new digest, as whoever controls the folder could."""
    (folder / name).write_bytes(content)
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["scenarios"][name.split("-")[0]]["sha256"][name] = hashlib.sha256(content).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))


def test_nan_rewards_are_refused(tiny_set, tmp_path):
    copy = _copy(tiny_set[0], tmp_path)
    rewards = np.load(copy / "10Lx3A-rewards.npy", allow_pickle=False)
    rewards[3] = np.nan
    buffer = __import__("io").BytesIO()
    np.save(buffer, rewards, allow_pickle=False)
    rewrite(copy, "10Lx3A-rewards.npy", buffer.getvalue())
    with pytest.raises(ValueError, match=r"10Lx3A-rewards\.npy'?: holds NaN or infinite rewards"):
        load_policies(copy)


def test_a_link_that_leaves_the_folder_is_refused(tiny_set, tmp_path):
    copy = _copy(tiny_set[0], tmp_path / "set")
    outside = tmp_path / "outside.npz"
    outside.write_bytes((copy / "10Lx3A-agent0.npz").read_bytes())
    (copy / "10Lx3A-agent0.npz").unlink()
    (copy / "10Lx3A-agent0.npz").symlink_to(outside)
    with pytest.raises(ValueError, match=r"10Lx3A-agent0\.npz'?: is a link that leaves the policy folder"):
        load_policies(copy)


def test_a_missing_scenario_is_refused_naming_the_set(tiny_set, tmp_path, capsys):
    copy = _copy(tiny_set[0], tmp_path)
    manifest = json.loads((copy / "manifest.json").read_text())
    del manifest["scenarios"]["20Lx6A"]
    (copy / "manifest.json").write_text(json.dumps(manifest))
    assert main(["reproduce", "--weights", str(copy), "--missions", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "field scenarios: lacks ['20Lx6A']" in err and str(copy) in err


def test_replacing_a_policy_set_needs_force(tiny_set, tmp_path):
    folder, results = tiny_set
    target = _copy(folder, tmp_path / "set")
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    with pytest.raises(ValueError, match=r"already holds a policy set; give --force"):
        save_policies(results[:1], target)
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before
    save_policies(results[:1], target, force=True)
    assert sorted(load_policies(target)) == ["10Lx3A"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]  # no lock, no temporary folder left


@pytest.mark.parametrize("content", ["a file", "a folder of other files", "a policy set with an extra file"])
def test_save_never_deletes_files_it_did_not_write(tiny_set, tmp_path, content):
    folder, results = tiny_set
    target = tmp_path / "out"
    if content == "a file":
        target.write_text("mine")
    else:
        _copy(folder, target) if "policy set" in content else target.mkdir()
        (target / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match=r"directory=.*out'?: (is a file|holds files)"):
        save_policies(results[:1], target, force=True)
    assert (target if content == "a file" else target / "notes.txt").read_text() == "mine"


def test_a_second_writer_is_refused_while_one_holds_the_lock(tiny_set, tmp_path):
    import fcntl

    target = tmp_path / "set"
    with open(tmp_path / ".set.lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(ValueError, match=r"is being written by another process"):
            save_policies(tiny_set[1][:1], target)
    assert not target.exists()
    save_policies(tiny_set[1][:1], target)
    assert sorted(load_policies(target)) == ["10Lx3A"]


def test_missing_and_unreadable_manifests(tmp_path):
    with pytest.raises(ValueError, match=r"holds no manifest.json"):
        load_policies(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"is not valid JSON"):
        load_policies(tmp_path)


def test_shipped_policies_load():
    stored = load_policies(SHIPPED)
    assert sorted(stored) == sorted(scenario_label(n, r) for n, r in SCENARIOS)
    transitions = {p.config.transitions for p in stored.values()}
    assert len(transitions) == 1  # every scenario had the same budget
    # a manifest without the consensus readings means the paper's
    assert {(p.config.alignment, p.config.all_on_one) for p in stored.values()} == {("room", "mean")}
