"""Policy sets on disk, Table I, the figures and the CLI, on a tiny trained policy set."""

import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from refimpl.cli import main
from refimpl.experiments import PAPER_TABLE_I, SCENARIOS, format_table, table_one, train_scenarios
from refimpl.plotting import smoothed
from refimpl.policy_store import SHIPPED, load_policies, save_policies, scenario_label

TINY = {"hidden": (8,), "batch_size": 8, "memory_size": 100}


@pytest.fixture(scope="module")
def tiny_set(tmp_path_factory):
    folder = tmp_path_factory.mktemp("policies")
    with ThreadPoolExecutor(2) as pool:
        results = train_scenarios(300, 0, executor=pool, **TINY)
    save_policies(results, folder)
    return folder, results


def test_policy_set_round_trip(tiny_set):
    folder, results = tiny_set
    stored = load_policies(folder)
    assert sorted(stored) == sorted(scenario_label(n, r) for n, r in SCENARIOS)
    for result in results:
        label = scenario_label(result.config.n_rooms, result.config.n_agents)
        assert [n.to_bytes() for n in stored[label].networks] == [n.to_bytes() for n in result.networks]
        assert stored[label].episode_rewards.tobytes() == result.episode_rewards.tobytes()
        assert stored[label].config == result.config


def test_training_does_not_depend_on_the_executor(tiny_set):
    _, results = tiny_set
    with ThreadPoolExecutor(1) as one:
        serial = train_scenarios(300, 0, scenarios=SCENARIOS[:1], executor=one, **TINY)
    assert [n.to_bytes() for n in serial[0].networks] == [n.to_bytes() for n in results[0].networks]


def _copy(folder, tmp_path):
    for path in folder.iterdir():
        (tmp_path / path.name).write_bytes(path.read_bytes())
    return tmp_path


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
    import hashlib

    digest = hashlib.sha256((copy / "10Lx3A-rewards.npy").read_bytes()).hexdigest()
    manifest["scenarios"]["10Lx3A"]["sha256"]["10Lx3A-rewards.npy"] = digest
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"pickle"):
        load_policies(copy)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: m.update(format_version=9), r"format_version 1"),
        (lambda m: m["scenarios"]["10Lx3A"].update(networks=["../../etc/passwd"]), r"plain file name"),
        (lambda m: m["scenarios"]["10Lx3A"].pop("seed"), r"entry '10Lx3A' is malformed"),
        (lambda m: m["scenarios"]["10Lx3A"]["config"].update(n_agents=4), r"disagree"),
    ],
)
def test_a_bad_manifest_is_refused(tiny_set, tmp_path, edit, match):
    copy = _copy(tiny_set[0], tmp_path)
    manifest = json.loads((copy / "manifest.json").read_text())
    edit(manifest)
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=match):
        load_policies(copy)


def test_missing_and_unreadable_manifests(tmp_path):
    with pytest.raises(ValueError, match=r"holds no manifest.json"):
        load_policies(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"is not valid JSON"):
        load_policies(tmp_path)


def test_table_one_has_every_row_of_the_paper(tiny_set):
    rows = table_one(load_policies(tiny_set[0]), missions=2)
    assert [(r.rooms, r.agents, r.policy) for r in rows] == list(PAPER_TABLE_I)
    text = format_table(rows)
    assert text.count("\n") == len(rows) + 1 and "10Lx3A extended" in text


def test_smoothed_is_a_trailing_mean():
    assert smoothed(np.array([1.0, 3.0, 5.0, 7.0]), window=2).tolist() == [1.0, 2.0, 4.0, 6.0]


def test_shipped_policies_load():
    stored = load_policies(SHIPPED)
    assert sorted(stored) == sorted(scenario_label(n, r) for n, r in SCENARIOS)
    transitions = {p.config.transitions for p in stored.values()}
    assert len(transitions) == 1  # every scenario had the same budget


def test_cli_evaluate_prints_one_line_and_json(capsys):
    assert main(["evaluate", "--rooms", "10", "--agents", "3", "--policy", "bm", "--missions", "5"]) == 0
    assert "10L x 3A, bm: success" in capsys.readouterr().out
    assert main(["evaluate", "--rooms", "18", "--agents", "5", "--policy", "extended", "--missions", "3",
                 "--json"]) == 0  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert result["missions"] == 3 and 0 <= result["success_rate"] <= 1


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["evaluate", "--rooms", "25", "--agents", "2", "--policy", "extended"], r"r=2: must be >= eta = 3"),
        (["evaluate", "--rooms", "10", "--agents", "3", "--policy", "magic"], r"--policy='magic'"),
        (["evaluate", "--rooms", "0", "--agents", "3"], r"n_rooms=0"),
        (["evaluate", "--rooms", "12", "--agents", "3", "--policy", "dedicated"], r"no trained 12Lx3A team"),
    ],
)
def test_cli_errors_are_one_line(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("refimpl: error: ")
    assert __import__("re").search(match, err)


def test_cli_reproduce_on_a_tiny_set(tiny_set, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert main(["reproduce", "--weights", str(tiny_set[0]), "--missions", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Table I" in out and out.count("BM") == 4
    assert (tmp_path / "fig2_training_reward.png").stat().st_size > 10_000
    assert (tmp_path / "fig3_success_rate.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "command", [["evaluate"], ["reproduce"], ["train"], ["vectors", "generate"], ["conformance"]]
)
def test_every_command_has_help_with_an_example(capsys, command):
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    assert exit_.value.code == 0
    assert "example" in capsys.readouterr().out


def test_usage_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--rooms", "10", "--agents", "3", "--reading", "vote"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'vote'" in err and "--help" in err


def test_reproduce_without_matplotlib_prints_the_table_and_says_how(tiny_set, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "matplotlib", None)  # as if the extra were absent
    assert main(["reproduce", "--weights", str(tiny_set[0]), "--missions", "1", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "Table I" in captured.out
    assert "pip install 'refimpl[plot]'" in captured.err
    assert not list(tmp_path.glob("*.png"))


def test_results_page_shows_what_reproduce_prints():
    """docs/results.md quotes Table I verbatim; regenerate it when the model or the weights change."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "results.md").read_text(encoding="utf-8")
    table = format_table(table_one(load_policies(SHIPPED)))
    assert table in page
