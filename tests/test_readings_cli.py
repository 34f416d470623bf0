"""The readings on the command line and in training (A-160, A-161, A-180, A-192)."""

import pytest

from refimpl.cli import main
from refimpl.learning import NEXT_STATES, REPLAYS, TrainingConfig
from refimpl.readings import TRAINING_READINGS, training_profile


def test_training_readings_match_the_trainer_and_reach_its_config():
    assert {r.name: r.values for r in TRAINING_READINGS} == {"replay": REPLAYS, "next_state": NEXT_STATES}
    companion = TrainingConfig(**training_profile("companion"))
    assert (companion.replay, companion.next_state, companion.batch_size) == ("history", "own", 256)
    assert TrainingConfig(**training_profile("paper")) == TrainingConfig()
    assert TrainingConfig(**training_profile("paper", {"next_state": "own"})).next_state == "own"
    with pytest.raises(ValueError, match="for training"):
        training_profile("paper", {"drift": "per-room"})


def test_cli_set_reaches_evaluate_and_a_fixed_outcome_exits_2(capsys):
    argv = ["evaluate", "--rooms", "10", "--agents", "3", "--missions", "3", "--json"]
    assert main([*argv, "--profile", "companion", "--set", "drift=fraction"]) == 0
    out = capsys.readouterr().out
    assert '"profile": "companion"' in out and '"drift"' not in out and '"alignment": "shifted"' in out
    extended = ["evaluate", "--rooms", "15", "--agents", "3", "--policy", "extended", "--missions", "5"]
    assert main(extended) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "A-192" in err and "--allow-fixed-outcome" in err
    assert main([*extended, "--allow-fixed-outcome"]) == 0
    assert main([*extended, "--reading", "half"]) == 0
    assert main(["train", "--set", "replay=sideways", "--episodes", "1", "--out", "unused"]) == 2
    assert "replay='sideways'" in capsys.readouterr().err
