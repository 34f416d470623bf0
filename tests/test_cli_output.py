"""What the CLI tells a reader: defaults and choices in --help, and JSON whose every field is named."""

import contextlib
import io
import json
import re

import pytest

from refimpl import __version__
from refimpl.cli import main
from refimpl.completion import EQ12_READINGS
from refimpl.experiments import PAPER_TABLE_I
from refimpl.options import CHOICES, CONSENSUS_RULES
from refimpl.progress import _PlainProgress
from refimpl.readings import CATALOGUE
from refimpl.readings import READINGS as READINGS_CATALOGUE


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
    worded = {r.name: r.values for r in CATALOGUE if r.meanings}
    assert worded == {"reading": EQ12_READINGS, "consensus": CONSENSUS_RULES}
    for row in CATALOGUE:  # the readings whose values need words: every value has its meaning
        if row.meanings:
            for name, meaning in zip(row.values, row.meanings, strict=True):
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
    assert (result["version"], result["engine"]) == (__version__, "fast")
    interval = result["success_interval"]
    assert set(interval) == {"low", "high", "confidence"}
    assert interval["low"] <= result["success_rate"] <= interval["high"]
    assert not any(isinstance(value, list) for value in result.values())


def test_evaluate_help_gives_every_reading_its_meaning_and_register_id(capsys, monkeypatch):
    text = help_text(capsys, monkeypatch, "evaluate")
    assert not re.search(r"the reading of [a-z_]+:", text) and "(docs/ambiguities.md)" not in text
    for reading in READINGS_CATALOGUE:
        if reading.name in CHOICES and reading.name != "reading":
            values = " | ".join(reading.values)
            assert f"{reading.summary}: {values} ({reading.register}; companion: {reading.companion})" in text


def test_the_progress_lines_say_how_much_is_done():
    progress = _PlainProgress(11, "Table I", "rows")
    with contextlib.redirect_stderr(io.StringIO()) as err:
        for _ in range(11):
            progress.update()
    lines = err.getvalue().splitlines()
    assert (
        lines[0] == "Table I: 2 of 11 rows done (18 %)" and lines[-1] == "Table I: 11 of 11 rows done (100 %)"
    )
    assert len(lines) == 10  # one per tenth crossed: 2, 3, 4, 5, 6, 7, 8, 9, 10, 11 of 11


def test_a_long_run_says_how_far_it_is_at_least_every_ten_minutes_while_it_advances():
    now = [0.0]
    progress = _PlainProgress(1_000, "training", "transitions", clock=lambda: now[0])
    with contextlib.redirect_stderr(io.StringIO()) as err:
        for seconds, n in [(300, 5), (599, 5), (601, 5), (1300, 0), (1500, 0), (1700, 5), (1800, 90)]:
            now[0] = seconds
            progress.update(n)
    assert err.getvalue().splitlines() == [
        "training: 15 of 1,000 transitions done (1 %)",  # 601 s after the start, the first heartbeat
        "training: 20 of 1,000 transitions done (2 %)",  # no line while nothing advanced (1300, 1500 s)
        "training: 110 of 1,000 transitions done (11 %)",  # a tenth crossed, 100 s after the last line
    ]


def test_reproduce_json_labels_the_papers_figures(capsys, tmp_path):
    assert main(["reproduce", "--missions", "2", "--json", "--out", str(tmp_path)]) == 0
    run = json.loads(capsys.readouterr().out)
    assert {k: run[k] for k in ("version", "engine", "seeds", "profile", "missions", "l")} == {
        "version": __version__, "engine": "fast", "seeds": {"evaluation": 0}, "profile": "paper",
        "missions": 2, "l": 2,
    }  # fmt: skip
    assert "readings" not in run, "only readings changed from the paper profile are listed"
    rows = run["rows"]
    assert len(rows) == len(PAPER_TABLE_I)
    first = rows[0]
    assert first["paper"] == {"success": 86, "iterations_mean": 6.62, "iterations_std": 2.93}
    assert (first["rooms"], first["agents"], first["policy"]) == (10, 3, "10Lx3A")
    assert all(not isinstance(value, list) for row in rows for value in row.values())


def test_reproduce_labels_its_time_and_says_its_changed_readings_in_json(capsys, tmp_path):
    assert main(["reproduce", "--missions", "1", "--out", str(tmp_path)]) == 0
    assert re.search(r"^\(evaluated in \d+\.\d s\)$", capsys.readouterr().out, re.MULTILINE)
    argv = ["reproduce", "--missions", "1", "--json", "--out", str(tmp_path), "--set", "fire=subenvironment"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["readings"] == {"fire": "subenvironment"}
