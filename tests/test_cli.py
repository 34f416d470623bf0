"""refimpl.cli: the commands, their help, their one-line errors, on a tiny trained policy set."""

import json
import re

import pytest

from refimpl.cli import main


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
    "command", [["evaluate"], ["show"], ["reproduce"], ["train"], ["vectors", "generate"], ["conformance"]]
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


@pytest.mark.parametrize(
    "budget", [["--budget", "300"], ["--episodes", "3"]], ids=["transition budget", "episode budget"]
)
def test_every_documented_budget_combination_trains_and_reproduces(tmp_path, capsys, budget):
    """``train`` and ``reproduce --train`` with either budget, then ``reproduce --weights`` on the set they
    wrote: each prints Table I and writes both figures (issue 12: an episode budget crashed Fig. 2)."""
    trained = tmp_path / "set"
    assert main(["train", "--out", str(trained), *budget]) == 0
    last = capsys.readouterr().err.splitlines()[-1]
    assert re.fullmatch(r"trained in \d+ s; the trainings took [\d,]+ CPU-s", last), last
    assert main(["reproduce", "--train", "--out", str(tmp_path / "r"), "--missions", "1", *budget]) == 0
    assert (
        main(["reproduce", "--weights", str(trained), "--missions", "1", "--out", str(tmp_path / "w")]) == 0
    )
    captured = capsys.readouterr()
    assert captured.out.count("Table I") == 2 and "error" not in captured.err
    if __import__("importlib").util.find_spec("matplotlib"):
        for out in ("r", "w"):
            assert sorted(p.name for p in (tmp_path / out).glob("*.png")) == [
                "fig2_training_reward.png", "fig3_success_rate.png"
            ]  # fmt: skip
    assert main(["train", "--out", str(trained), *budget]) == 2  # the set is there now: --force needed
    assert "give --force" in capsys.readouterr().err
