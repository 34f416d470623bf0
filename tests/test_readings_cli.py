"""The readings on the command line and in training (A-160, A-161, A-180, A-192, A-240, A-241)."""

import pytest

from refimpl.cli import main
from refimpl.firesearch import FireSearch
from refimpl.learning import END_TARGETS, MODEL_READINGS, NEXT_STATES, REPLAYS, TrainingConfig
from refimpl.readings import READINGS, TRAINING_READINGS, profile
from refimpl.training_profiles import (
    TRAINED_MODEL_READINGS,
    trained_under,
    training_profile,
    untrained_readings,
)


def test_training_readings_match_the_trainer_and_reach_its_config():
    assert {r.name: r.values for r in TRAINING_READINGS} == {
        "replay": REPLAYS,
        "next_state": NEXT_STATES,
        "end_target": END_TARGETS,
    }
    companion = TrainingConfig(**training_profile("companion"))
    assert (companion.replay, companion.next_state, companion.batch_size) == ("history", "own", 256)
    assert companion.end_target == "reward"
    assert TrainingConfig(**training_profile("paper")) == TrainingConfig()
    assert TrainingConfig(**training_profile("paper", {"next_state": "own"})).next_state == "own"
    with pytest.raises(ValueError, match="for training"):
        training_profile("paper", {"timing": "same-step"})
    with pytest.raises(ValueError, match=r"drift='per-rooms': must be one of"):
        training_profile("paper", {"drift": "per-rooms"})


def test_the_learners_model_readings_are_the_reward_readings_and_drift():
    """A-241: training takes every reading that changes R(b, a) and the drift, with their values."""
    expected = {r.name for r in READINGS if r.scope == "model" and (r.retrain or r.name == "drift")}
    assert {r.name for r in TRAINED_MODEL_READINGS} == set(MODEL_READINGS) == expected
    assert all(MODEL_READINGS[r.name] == r.values for r in TRAINED_MODEL_READINGS)
    companion = TrainingConfig(**training_profile("companion"))
    assert companion.model_readings == {r.name: r.companion for r in TRAINED_MODEL_READINGS}
    assert companion.model == FireSearch(10, **companion.model_readings)
    paper = TrainingConfig(**training_profile("paper", {"end_tour": "added"}))
    assert paper.model_readings == {r.name: r.paper for r in TRAINED_MODEL_READINGS} | {"end_tour": "added"}


def test_an_evaluation_under_other_reward_readings_says_so():
    """A-241: weights trained under the paper reward, evaluated under the companion's: one line naming
    the readings; under the same readings, or a reading that is not the reward's, nothing."""
    shipped = [TrainingConfig(), TrainingConfig(n_rooms=18, n_agents=5)]
    assert trained_under(shipped)["end_tour"] == "none"
    assert untrained_readings(shipped, profile("paper")) is None
    other = profile("paper", {"drift": "per-room", "alignment": "shifted"})
    assert untrained_readings(shipped, other) is None
    note = untrained_readings(shipped, profile("companion"))
    assert note is not None and "\n" not in note
    assert "rank_ties=anchored" in note and "rank_ties=chained" in note and "drift" not in note
    companion = [TrainingConfig(**training_profile("companion"))]
    assert untrained_readings(companion, profile("companion")) is None
    mixed = [TrainingConfig(), TrainingConfig(end_tour="added")]
    assert "end_tour=added/none" in untrained_readings(mixed, profile("companion"))
    with pytest.raises(TypeError, match="configs"):
        trained_under([{"end_tour": "added"}])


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


def test_cli_training_readings_are_never_ignored(capsys, tmp_path):
    """A-241: train refuses a reading it does not take; an evaluation refuses a training reading."""
    assert main(["train", "--set", "timing=same-step", "--episodes", "1", "--out", str(tmp_path / "a")]) == 2
    assert "timing" in capsys.readouterr().err and not (tmp_path / "a").exists()
    evaluate = ["evaluate", "--rooms", "10", "--agents", "3", "--missions", "2"]
    assert main([*evaluate, "--set", "end_target=reward"]) == 2
    assert "end_target=reward: a training reading" in capsys.readouterr().err
    assert main(["reproduce", "--set", "replay=history", "--out", str(tmp_path / "b")]) == 2


def test_cli_evaluate_says_when_the_weights_were_trained_under_other_reward_readings(capsys):
    extended = ["evaluate", "--rooms", "20", "--agents", "6", "--policy", "extended", "--missions", "2"]
    assert main([*extended, "--profile", "companion"]) == 0
    err = capsys.readouterr().err
    assert err.count("note: ") == 1 and "end_tour=none" in err and "end_tour=added" in err
    assert main([*extended, "--set", "drift=per-room"]) == 0
    assert "note: " not in capsys.readouterr().err
    bm = ["evaluate", "--rooms", "10", "--agents", "3", "--profile", "companion", "--missions", "2"]
    assert main(bm) == 0
    assert "note: " not in capsys.readouterr().err  # BM computes the reward itself: no weights


def test_cli_train_under_the_companion_profile_records_its_readings(tmp_path):
    """`refimpl train --profile companion` trains under every companion training reading, the reward's
    included, and the manifest says so; --set changes one of them (A-241)."""
    folder = tmp_path / "companion"
    argv = ["train", "--profile", "companion", "--episodes", "2", "--out", str(folder)]
    assert main([*argv, "--set", "end_target=blended"]) == 0
    from refimpl.policy_store import load_policies

    configs = [stored.config for stored in load_policies(folder).values()]
    assert len(configs) == 4
    for config in configs:
        scenario = (config.n_rooms, config.n_agents)
        expected = training_profile("companion", {"end_target": "blended"}, scenario)
        assert all(getattr(config, name) == value for name, value in expected.items())
        assert (config.alignment, config.all_on_one) == ("shifted", "scaled")
        assert (config.gamma, config.replay_every) == ((0.05, 30) if scenario == (20, 6) else (0.001, 10))
    assert untrained_readings(configs, profile("companion")) is None


def test_the_learners_consensus_readings_are_the_missions():
    """A-280: training takes the mission's NB consensus readings, with their values and companion values."""
    from refimpl.learning import CONSENSUS_READINGS
    from refimpl.training_profiles import TRAINED_CONSENSUS_READINGS

    assert {r.name: r.values for r in TRAINED_CONSENSUS_READINGS} == CONSENSUS_READINGS
    assert set(CONSENSUS_READINGS) == {"alignment", "all_on_one"}
    companion = TrainingConfig(**training_profile("companion"))
    assert (companion.alignment, companion.all_on_one) == ("shifted", "scaled")
    assert TrainingConfig(**training_profile("paper", {"alignment": "shifted"})).alignment == "shifted"
    assert "alignment" not in TrainingConfig().to_dict()  # a paper value is not written to the manifest
    assert TrainingConfig(all_on_one="scaled").to_dict()["all_on_one"] == "scaled"
    with pytest.raises(ValueError, match=r"alignment='diagonal': must be one of"):
        TrainingConfig(alignment="diagonal")


def test_the_companion_20_room_training_is_its_scripts():
    """A-281: FireModel_ver2_POMDP20x6.py's settings apply to 20Lx6A under the companion profile only."""
    from refimpl.training_profiles import COMPANION_20_TRAINING

    twenty = TrainingConfig(n_rooms=20, n_agents=6, **training_profile("companion", None, (20, 6)))
    assert (twenty.gamma, twenty.epsilon_start, twenty.replay_every) == (0.05, 0.3, 30)
    assert (twenty.batch_size, twenty.updates_per_replay, twenty.max_steps) == (512, 4024, 51)
    assert training_profile("companion", None, (18, 5)) == training_profile("companion")
    assert training_profile("paper", None, (20, 6)) == training_profile("paper")
    assert set(COMPANION_20_TRAINING) <= set(TrainingConfig.__dataclass_fields__)
    with pytest.raises(TypeError, match="scenario"):
        training_profile("companion", None, [20, 6])
    with pytest.raises(ValueError, match="rooms=0"):
        training_profile("companion", None, (0, 6))


def test_cli_reproduce_train_checks_the_evaluation_readings_before_training(tmp_path, capsys):
    argv = ["reproduce", "--train", "--episodes", "1", "--out", str(tmp_path / "out")]
    assert main([*argv, "--set", "alignment=diagonal"]) == 2
    err = capsys.readouterr().err
    assert "alignment='diagonal'" in err and "training 4 scenarios" not in err


def test_cli_reproduce_train_gives_a_model_reading_to_both_training_and_evaluation(tmp_path, capsys):
    """A-241: `reproduce --train --set end_tour=added` trains under it and evaluates under it: no note."""
    out = tmp_path / "out"
    argv = ["reproduce", "--train", "--episodes", "2", "--missions", "2", "--out", str(out)]
    assert main([*argv, "--set", "end_tour=added", "--set", "end_target=reward"]) == 0
    assert "note: " not in capsys.readouterr().err
    from refimpl.policy_store import load_policies

    configs = [stored.config for stored in load_policies(out / "weights").values()]
    assert {(c.end_tour, c.end_target, c.rank_ties) for c in configs} == {("added", "reward", "anchored")}
    assert main(["reproduce", "--weights", str(out / "weights"), "--missions", "2", "--out", str(out)]) == 0
    assert "end_tour=added, not under this evaluation's end_tour=none" in capsys.readouterr().err


def test_cli_evaluate_gives_the_reference_loop_result_under_every_reading(capsys):
    """`evaluate` runs on the twin where it runs the options (A-236), with the reference's result."""
    import json

    from refimpl.baselines import Greedy
    from refimpl.evaluation import evaluate

    readings = profile("companion")
    argv = ["evaluate", "--rooms", "20", "--agents", "6", "--missions", "40", "--json"]
    assert main([*argv, "--profile", "companion"]) == 0
    printed = json.loads(capsys.readouterr().out)
    expected = evaluate(20, 6, [Greedy()], missions=40, seed=0, pse_rooms=20, **readings)
    got = printed["successes"], printed["iterations_mean"], printed["iterations_std"]
    assert got == (expected.successes, expected.iterations_mean, expected.iterations_std)
