"""§II-B: independent learners, the target of [1], replay memory, deterministic training."""

import numpy as np
import pytest

from refimpl.fast.learning import train_batched
from refimpl.firesearch import FireSearch
from refimpl.learning import Learners, ReplayMemory, TrainingConfig, q_target, train
from refimpl.training_config import DEFAULT_TRANSITIONS

SMALL = TrainingConfig(n_rooms=4, n_agents=2, transitions=600, hidden=(8,), batch_size=16, memory_size=200)


def test_q_target_worked_example():
    q = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 5.0]])
    q_next = np.array([[10.0, 0.0, 0.0], [4.0, 8.0, 2.0]])
    targets = q_target(
        q, q_next, np.array([1, 0]), np.array([100.0, -50.0]), np.array([False, True]), 0.98, 0.001
    )
    # row 0: (1 - 0.98) * 2 + 0.98 * (100 + 0.001 * 10) = 0.04 + 98.0098; other entries kept
    assert targets[0].tolist() == pytest.approx([1.0, 0.04 + 0.98 * 100.01, 3.0], abs=1e-12)
    # row 1 ended: no bootstrap: 0.02 * 0 + 0.98 * -50
    assert targets[1].tolist() == pytest.approx([-49.0, -1.0, 5.0], abs=1e-12)


def test_replay_memory_is_a_ring():
    memory = ReplayMemory(3, 2)
    for k in range(5):
        memory.add(np.full(2, k), k, float(k), np.full(2, k + 1), k == 4)
    assert memory.size == 3
    assert sorted(memory.actions.tolist()) == [2, 3, 4]
    assert memory.ended.tolist().count(True) == 1
    batch = memory.sample(np.random.default_rng(0), 50)
    assert batch.min() >= 0 and batch.max() < 3


def test_training_is_deterministic_to_the_byte():
    a, b = train(SMALL, seed=5), train(SMALL, seed=5)
    assert [n.to_bytes() for n in a.networks] == [n.to_bytes() for n in b.networks]
    assert a.episode_rewards.tobytes() == b.episode_rewards.tobytes()
    assert a.transitions == b.transitions >= SMALL.transitions
    c = train(SMALL, seed=6)
    assert [n.to_bytes() for n in c.networks] != [n.to_bytes() for n in a.networks]


def test_training_shapes_and_progress():
    seen = []
    result = train(SMALL, seed=0, progress=seen.append)
    assert len(result.networks) == 2
    assert all(n.n_inputs == 10 and n.n_outputs == 5 for n in result.networks)
    assert seen == sorted(seen) and seen[-1] == result.transitions
    assert result.episodes == len(seen)


def test_training_improves_the_reward():
    """Run by the twin, which gives train's bytes (tests/test_fast_learning.py) in about half the time."""
    config = TrainingConfig(n_rooms=10, n_agents=3, transitions=20_000, hidden=(32, 32))
    rewards = train_batched(config, seed=0).episode_rewards
    quarter = rewards.size // 4
    assert rewards[-quarter:].mean() > rewards[:quarter].mean() + 500


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"n_rooms": 0}, ValueError, r"n_rooms=0: must be >= 1"),
        ({"transitions": 1.5}, TypeError, r"transitions=1.5: must be an integer"),
        ({"hidden": ()}, ValueError, r"hidden=\(\): must be a non-empty tuple"),
        ({"beta": 1.5}, ValueError, r"beta=1.5: must lie in \[0.0, 1.0\]"),
        ({"learning_rate": 0.0}, ValueError, r"learning_rate=0.0"),
        ({"gamma": "0.1"}, TypeError, r"gamma='0.1': must be a real number"),
    ],
)
def test_config_rejects_bad_values(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        TrainingConfig(**kwargs)


def test_train_rejects_bad_arguments():
    with pytest.raises(TypeError, match=r"config=.*TrainingConfig"):
        train({"n_rooms": 10}, seed=0)
    with pytest.raises(ValueError, match=r"seed=-1: must be >= 0"):
        train(SMALL, seed=-1)


def test_an_episode_budget_trains_exactly_that_many_episodes():
    config = TrainingConfig(n_rooms=4, n_agents=2, transitions=None, episodes=23, hidden=(8,), batch_size=8)
    result = train(config, seed=1)
    assert result.episodes == 23


def _one_episode(config, seed=4, episodes=1):
    """The memories after the first ``episodes`` episodes of a training run, all actions random (ε = 1,
    the networks untouched), and the last episode's (team reward, transitions)."""
    from refimpl.learning import Episode, run_episode

    learners = Learners.start(config, seed)
    for rng in learners.episode_generators(episodes):
        episode = Episode(learners.model, config.n_agents, int(rng.integers(config.n_rooms)))
        total = run_episode(episode, learners.networks, learners.memories, 1.0, config, rng)
    return learners.memories, total


def test_next_state_reading_changes_only_the_stored_next_inputs():
    """A-161: "own" stores s' before consensus; the play, the rewards and every other field are the same."""
    base = TrainingConfig(n_rooms=6, n_agents=3, transitions=1_000, hidden=(8,))
    after, total_after = _one_episode(base)
    before, total_before = _one_episode(
        TrainingConfig(**{**base.to_dict(), "hidden": (8,), "next_state": "own"})
    )
    assert total_after == total_before
    changed = 0
    for a, b in zip(after, before, strict=True):
        assert a.size == b.size
        for name in ("inputs", "actions", "rewards", "ended"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
        differ = np.any(a.next_inputs[: a.size] != b.next_inputs[: b.size], axis=1)
        changed += int(differ.sum())
        # the location part of s' is the same; only the belief part (after vs before consensus) differs
        assert np.array_equal(a.next_inputs[: a.size, :7], b.next_inputs[: b.size, :7])
        assert not np.any(differ & a.ended[: a.size])  # an agent that ends takes no part in consensus
    assert changed > 0
    ref = train(base, 1)
    own = train(TrainingConfig(**{**base.to_dict(), "hidden": (8,), "next_state": "own"}), 1)
    assert [n.to_bytes() for n in ref.networks] != [n.to_bytes() for n in own.networks]


def test_history_replay_keeps_every_transition_and_draws_distinct_samples():
    """A-160: the whole history (no ring), one sample of distinct transitions per replay."""
    memory = ReplayMemory(None, 2)
    for k in range(3000):
        memory.add(np.full(2, k), k % 5, float(k), np.full(2, k + 1), False)
    assert memory.size == 3000 and memory.actions[:3000].tolist() == [k % 5 for k in range(3000)]
    batch = memory.sample_distinct(np.random.default_rng(0), 256)
    assert len(set(batch.tolist())) == 256 and batch.max() < 3000
    assert memory.sample_distinct(np.random.default_rng(0), 5000).size == 3000


def test_replay_reading_changes_the_replays_only():
    """A-160: the episodes before the first replay are the same; the networks after it differ; the
    history regime with one full-batch step on a sample of 64 is not the ring regime."""
    ring = TrainingConfig(n_rooms=4, n_agents=2, transitions=None, episodes=20, hidden=(8,))
    history = TrainingConfig(
        n_rooms=4, n_agents=2, transitions=None, episodes=20, hidden=(8,), replay="history"
    )
    a, b = train(ring, 2), train(history, 2)
    assert a.episode_rewards[:10].tobytes() == b.episode_rewards[:10].tobytes()
    assert [n.to_bytes() for n in a.networks] != [n.to_bytes() for n in b.networks]


def test_readings_in_the_manifest_only_when_not_the_default():
    assert "replay" not in TrainingConfig().to_dict() and "next_state" not in TrainingConfig().to_dict()
    data = TrainingConfig(replay="history", next_state="own").to_dict()
    assert data["replay"] == "history" and data["next_state"] == "own"
    assert TrainingConfig(**(data | {"hidden": tuple(data["hidden"])})) == TrainingConfig(
        replay="history", next_state="own"
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"replay": "fifo"}, r"replay='fifo': must be one of 'ring', 'history'"),
        ({"next_state": "after"}, r"next_state='after': must be one of 'consensus', 'own'"),
    ],
)
def test_config_rejects_unknown_readings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrainingConfig(**kwargs)


def test_one_budget_at_most_and_transitions_by_default():
    assert TrainingConfig().transitions == DEFAULT_TRANSITIONS == 300_000
    assert TrainingConfig(transitions=None).transitions == DEFAULT_TRANSITIONS
    by_episodes = TrainingConfig(episodes=50)  # as the tutorial writes it
    assert (by_episodes.transitions, by_episodes.episodes) == (None, 50)
    with pytest.raises(ValueError, match=r"episodes=5: give one budget, not also transitions=1000"):
        TrainingConfig(transitions=1000, episodes=5)


def test_q_target_at_end_is_the_reward_alone_under_the_companion_reading():
    """A-240: ``end_target="reward"`` sets an ended row's taken entry to r; every other entry is the same."""
    q = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 5.0], [4.0, 1.0, 0.5]])
    q_next = np.array([[10.0, 0.0, 0.0], [4.0, 8.0, 2.0], [1.0, 1.0, 1.0]])
    args = (q, q_next, np.array([1, 0, 0]), np.array([100.0, -50.0, 7.0]), np.array([False, True, True]))
    blended, reward = q_target(*args, 0.98, 0.001), q_target(*args, 0.98, 0.001, "reward")
    assert reward[1, 0] == -50.0 and reward[2, 0] == 7.0  # r alone, not 0.02 Q + 0.98 r
    assert blended[1, 0] == pytest.approx(-49.0) and blended[2, 0] == pytest.approx(0.08 + 6.86)
    changed = blended != reward
    assert changed.tolist() == [[False] * 3, [True, False, False], [True, False, False]]
    with pytest.raises(ValueError, match=r"end_target='bootstrap': must be one of 'blended', 'reward'"):
        q_target(*args, 0.98, 0.001, "bootstrap")


def test_end_target_reading_changes_only_the_targets_of_end_transitions():
    """A-240: on the same memory and network, only the taken entry of a transition ending in ``end``
    changes; the play before the first replay is the same, the trained networks differ."""
    from refimpl.learning import _targets

    base = TrainingConfig(n_rooms=5, n_agents=3, transitions=None, episodes=30, hidden=(8,))
    companion = TrainingConfig(**{**base.to_dict(), "hidden": (8,), "end_target": "reward"})
    memories, _ = _one_episode(base, episodes=30)
    network = Learners.start(base, 4).networks[0]
    memory = memories[0]
    batch = np.arange(memory.size)
    blended, reward = _targets(network, memory, batch, base), _targets(network, memory, batch, companion)
    ends = np.flatnonzero(memory.ended[: memory.size])
    assert ends.size > 0
    expected = np.zeros(blended.shape, dtype=bool)
    expected[ends, memory.actions[ends]] = True
    assert np.array_equal(blended != reward, expected)
    assert np.array_equal(reward[ends, memory.actions[ends]], memory.rewards[ends])
    a, b = train(base, 2), train(companion, 2)
    assert a.episode_rewards[:10].tobytes() == b.episode_rewards[:10].tobytes()
    assert [n.to_bytes() for n in a.networks] != [n.to_bytes() for n in b.networks]


# (rooms, agents, episodes) where each model reading acts within the first random episodes
_ACTS = {
    ("drift", "per-room"): (6, 3, 3),
    ("rank_ties", "chained"): (10, 3, 100),
    ("home_tours", "companion"): (10, 3, 3),
    ("end_tour", "added"): (10, 3, 3),
    ("model_20", "companion"): (20, 6, 3),
}


@pytest.mark.parametrize(("name", "value"), list(_ACTS), ids=[f"{n}={v}" for n, v in _ACTS])
def test_a_model_reading_reaches_the_learners_and_changes_what_it_should(name, value):
    """A-241: the learners' model carries the reading; with random actions the same transitions are
    played, and a reward reading changes the stored rewards only, ``drift`` the beliefs (so the inputs,
    and through them some rewards) only."""
    rooms, agents, episodes = _ACTS[(name, value)]
    base = TrainingConfig(n_rooms=rooms, n_agents=agents, hidden=(8,))
    config = TrainingConfig(n_rooms=rooms, n_agents=agents, hidden=(8,), **{name: value})
    assert Learners.start(config, 0).model == FireSearch(rooms, **{name: value})
    assert config.to_dict()[name] == value and name not in base.to_dict()
    before, _ = _one_episode(base, episodes=episodes)
    after, _ = _one_episode(config, episodes=episodes)
    changed = set()
    for a, b in zip(before, after, strict=True):
        assert a.size == b.size
        for field in ("inputs", "next_inputs", "actions", "rewards", "ended"):
            if getattr(a, field)[: a.size].tobytes() != getattr(b, field)[: b.size].tobytes():
                changed.add(field)
    assert changed == ({"inputs", "next_inputs", "rewards"} if name == "drift" else {"rewards"})


def test_the_twenty_room_model_is_inert_below_twenty_rooms():
    base = TrainingConfig(n_rooms=10, n_agents=3, transitions=800, hidden=(8,))
    config = TrainingConfig(n_rooms=10, n_agents=3, transitions=800, hidden=(8,), model_20="companion")
    a, b = train(base, 1), train(config, 1)
    assert [n.to_bytes() for n in a.networks] == [n.to_bytes() for n in b.networks]


def test_every_reading_round_trips_through_a_manifest(tmp_path):
    """A-241: a policy set trained under non-default readings records them, and reads back equal."""
    from refimpl.policy_saving import save_policies
    from refimpl.policy_store import load_policies

    readings = {"end_target": "reward", "end_tour": "added", "drift": "per-room", "rank_ties": "chained"}
    config = TrainingConfig(n_rooms=4, n_agents=2, transitions=None, episodes=10, hidden=(4,), **readings)
    save_policies([train(config, 0)], tmp_path / "set")
    manifest = (tmp_path / "set" / "manifest.json").read_text()
    assert all(f'"{name}": "{value}"' in manifest for name, value in readings.items())
    assert "home_tours" not in manifest  # a default is not listed
    assert load_policies(tmp_path / "set")["4Lx2A"].config == config
    (tmp_path / "set" / "manifest.json").write_text(manifest.replace('"chained"', '"chain"'))
    with pytest.raises(ValueError, match=r"config: rank_ties='chain': must be one of"):
        load_policies(tmp_path / "set")
