"""What the CLI tells a reader: defaults and choices in --help, and JSON whose every field is named."""

import json

import pytest

from refimpl.cli import CONSENSUS_HELP, READING_HELP, main
from refimpl.completion import READINGS
from refimpl.experiments import PAPER_TABLE_I
from refimpl.options import CONSENSUS_RULES


def help_text(capsys, monkeypatch, *command):
    monkeypatch.setenv("COLUMNS", "2000")  # no wrapping inside a sentence
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    assert exit_.value.code == 0
    return " ".join(capsys.readouterr().out.split())  # unwrap argparse's line breaks


def test_evaluate_help_shows_every_default_and_spells_out_the_choices(capsys, monkeypatch):
    text = help_text(capsys, monkeypatch, "evaluate")
    for default in ("(default: bm)", "(default: 100)", "(default: 0)", "(default: 2)", "(default: equation)"):
        assert default in text
    assert "(default: nb)" in text and "(default: 30)" in text
    assert set(READING_HELP) == set(READINGS) and set(CONSENSUS_HELP) == set(CONSENSUS_RULES)
    for name, meaning in (READING_HELP | CONSENSUS_HELP).items():
        assert f"{name} = {meaning}" in text
    assert "bm = the greedy baseline BM" in text and "extended = the 10Lx3A policy extended by §III" in text


def test_evaluate_json_names_every_field(capsys):
    argv = ["evaluate", "--rooms", "10", "--agents", "3", "--missions", "4", "--seed", "1", "--json"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert {k: result[k] for k in ("rooms", "agents", "policy", "seed", "l", "missions")} == {
        "rooms": 10, "agents": 3, "policy": "bm", "seed": 1, "l": 2, "missions": 4,
    }  # fmt: skip
    assert (result["reading"], result["consensus"], result["max_steps"]) == ("equation", "nb", 30)
    interval = result["success_interval"]
    assert set(interval) == {"low", "high", "confidence"}
    assert interval["low"] <= result["success_rate"] <= interval["high"]
    assert not any(isinstance(value, list) for value in result.values())


def test_reproduce_json_labels_the_papers_figures(capsys, tmp_path):
    assert main(["reproduce", "--missions", "2", "--json", "--out", str(tmp_path)]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == len(PAPER_TABLE_I)
    first = rows[0]
    assert first["paper"] == {"success": 86, "iterations_mean": 6.62, "iterations_std": 2.93}
    assert (first["rooms"], first["agents"], first["policy"]) == (10, 3, "10Lx3A")
    assert all(not isinstance(value, list) for row in rows for value in row.values())
