"""The vectorised training twin gives byte-identical networks to the reference training."""

import pytest

from refimpl.fast.learning import train_batched
from refimpl.learning import TrainingConfig, train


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


def test_twin_rejects_bad_arguments():
    with pytest.raises(TypeError, match=r"config=.*TrainingConfig"):
        train_batched(None, 0)
    with pytest.raises(ValueError, match=r"seed=-2"):
        train_batched(TrainingConfig(), -2)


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
    ],
    ids=["own-next-state", "history-replay", "history-one-row"],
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
