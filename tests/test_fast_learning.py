"""The vectorised training twin gives byte-identical networks to the reference training."""

import pytest

from refimpl.fast.checkpoints import Checkpointing
from refimpl.fast.learning import train_batched
from refimpl.learning import MODEL_READINGS, TrainingConfig, train


@pytest.mark.parametrize(
    "config",
    [
        TrainingConfig(n_rooms=4, n_agents=2, transitions=2_000, hidden=(8,), batch_size=16),
        TrainingConfig(n_rooms=10, n_agents=3, transitions=4_000, hidden=(16,)),
        TrainingConfig(n_rooms=7, n_agents=5, transitions=3_000, hidden=(8, 8), replay_every=3),
        TrainingConfig(n_rooms=3, n_agents=1, transitions=500, hidden=(4,), max_steps=5),
    ],
)
def test_twin_equals_reference(config):
    reference, twin = train(config, 11), train_batched(config, 11)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()
    assert twin.transitions == reference.transitions


def test_twin_rejects_bad_arguments(tmp_path):
    checkpoint = Checkpointing(tmp_path / "run.npz")
    for options in ({}, {"checkpoint": checkpoint}):
        with pytest.raises(TypeError, match=r"config=.*TrainingConfig"):
            train_batched(None, 0, **options)
        with pytest.raises(ValueError, match=r"seed=-2"):
            train_batched(TrainingConfig(), -2, **options)


def test_both_trainers_state_their_cpu_time():
    config = TrainingConfig(n_rooms=4, n_agents=2, transitions=600, hidden=(8,), batch_size=16)
    reference, twin = train(config, 3), train_batched(config, 3)
    assert reference.cpu_seconds > 0 and twin.cpu_seconds > 0


def test_twin_with_an_episode_budget():
    config = TrainingConfig(n_rooms=5, n_agents=3, transitions=None, episodes=27, hidden=(8,), batch_size=8)
    reference, twin = train(config, 2), train_batched(config, 2)
    assert twin.episodes == reference.episodes == 27
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]


@pytest.mark.parametrize(
    "config",
    [
        TrainingConfig(n_rooms=6, n_agents=3, transitions=1_500, hidden=(8,), next_state="own"),
        TrainingConfig(
            n_rooms=5,
            n_agents=3,
            transitions=1_200,
            hidden=(8,),
            replay="history",
            batch_size=40,
            updates_per_replay=6,
            replay_every=4,
        ),
        # the first replays see one or two transitions per agent: single-row samples of unequal sizes
        TrainingConfig(
            n_rooms=3,
            n_agents=2,
            transitions=None,
            episodes=6,
            hidden=(4,),
            replay="history",
            replay_every=1,
            max_steps=2,
            batch_size=3,
            next_state="own",
        ),
        TrainingConfig(n_rooms=5, n_agents=3, transitions=1_500, hidden=(8,), end_target="reward"),
        TrainingConfig(
            n_rooms=4,
            n_agents=2,
            transitions=1_000,
            hidden=(8,),
            replay="history",
            batch_size=32,
            updates_per_replay=4,
            end_target="reward",
            next_state="own",
        ),
    ],
    ids=["own-next-state", "history-replay", "history-one-row", "end-target", "end-target-history"],
)
def test_twin_equals_reference_under_the_training_readings(config):
    reference, twin = train(config, 3), train_batched(config, 3)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()


def test_twin_ticks_progress_once_per_episode_batch():
    config = TrainingConfig(
        n_rooms=4, n_agents=2, transitions=None, episodes=25, hidden=(4,), replay_every=10
    )
    seen = []
    result = train_batched(config, 0, progress=seen.append)
    assert len(seen) == 3 and seen == sorted(seen) and seen[-1] == result.transitions


# a size where each model reading acts, and the reading's companion value
_MODEL_CASES = [
    ("drift", "per-room", 6, 3),
    ("rank_ties", "chained", 10, 3),
    ("home_tours", "companion", 10, 3),
    ("end_tour", "added", 10, 3),
    ("model_20", "companion", 20, 6),
]


@pytest.mark.parametrize(("name", "value", "rooms", "agents"), _MODEL_CASES, ids=[c[0] for c in _MODEL_CASES])
def test_twin_equals_reference_under_a_model_reading(name, value, rooms, agents):
    """A-241: the twin trains bitwise equal to the reference under each model reading the learners see."""
    assert value in MODEL_READINGS[name][1:]
    config = TrainingConfig(n_rooms=rooms, n_agents=agents, transitions=1_200, hidden=(8,), **{name: value})
    reference, twin = train(config, 5), train_batched(config, 5)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()


_CONSENSUS_CASES = [
    {"alignment": "shifted"},
    {"all_on_one": "scaled"},
    {"alignment": "shifted", "all_on_one": "scaled"},
]


@pytest.mark.parametrize("readings", _CONSENSUS_CASES, ids=["shifted", "scaled", "both"])
def test_twin_equals_reference_under_the_consensus_readings(readings):
    """A-280: both learners take the NB consensus readings, bitwise equal; each changes the training."""
    config = TrainingConfig(n_rooms=4, n_agents=3, transitions=1_200, hidden=(8,), **readings)
    reference, twin = train(config, 7), train_batched(config, 7)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()
    paper = train_batched(TrainingConfig(n_rooms=4, n_agents=3, transitions=1_200, hidden=(8,)), 7)
    assert [n.to_bytes() for n in paper.networks] != [n.to_bytes() for n in twin.networks]


def test_twin_equals_reference_under_the_companion_training_profile():
    """Every companion training reading at once, at a reduced replay (A-160, A-161, A-240, A-241)."""
    from refimpl.training_profiles import training_profile

    chosen = training_profile("companion") | {"batch_size": 32, "updates_per_replay": 4}
    assert (chosen["alignment"], chosen["all_on_one"]) == ("shifted", "scaled")
    config = TrainingConfig(n_rooms=10, n_agents=3, transitions=1_500, hidden=(8,), **chosen)
    reference, twin = train(config, 6), train_batched(config, 6)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()


def test_twin_equals_reference_under_the_companion_20_room_training():
    """A-281: the 20-room companion settings, the replay reduced, train bitwise equal in both learners."""
    from refimpl.training_profiles import training_profile

    reduced = {"batch_size": 24, "updates_per_replay": 3, "replay_every": 4}
    chosen = training_profile("companion", None, (20, 6)) | reduced
    config = TrainingConfig(n_rooms=20, n_agents=6, transitions=None, episodes=9, hidden=(8,), **chosen)
    reference, twin = train(config, 4), train_batched(config, 4)
    assert [n.to_bytes() for n in twin.networks] == [n.to_bytes() for n in reference.networks]
    assert twin.episode_rewards.tobytes() == reference.episode_rewards.tobytes()
