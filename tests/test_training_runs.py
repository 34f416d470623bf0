"""`train_scenarios` (so `refimpl train` and `reproduce --train`): the exact fast trainer, longest task
first, progress per episode batch, plain progress lines in logs."""

from concurrent.futures import ThreadPoolExecutor

import pytest

from refimpl.cli import main
from refimpl.experiments import SCENARIOS, train_scenarios
from refimpl.learning import TrainingConfig, train

TINY = {"hidden": (8,), "batch_size": 8, "memory_size": 100}


def test_train_scenarios_gives_the_reference_trainers_bytes_and_ticks_per_episode_batch():
    seen = []
    results = train_scenarios(400, 3, progress=seen.append, **TINY)  # the default process pool
    assert [(r.config.n_rooms, r.config.n_agents) for r in results] == list(SCENARIOS)  # scenario order
    for result in results:
        reference = train(TrainingConfig(n_rooms=result.config.n_rooms, n_agents=result.config.n_agents,
                                         transitions=400, **TINY), 3)  # fmt: skip
        assert [n.to_bytes() for n in result.networks] == [n.to_bytes() for n in reference.networks]
        assert result.episode_rewards.tobytes() == reference.episode_rewards.tobytes()
    assert seen == sorted(seen) and seen[-1] == 400 * len(SCENARIOS)


def test_train_scenarios_with_an_executor_and_an_episode_budget():
    seen = []
    with ThreadPoolExecutor(2) as pool:
        results = train_scenarios(None, 0, executor=pool, progress=seen.append, episodes=12, **TINY)
    assert [r.episodes for r in results] == [12] * len(SCENARIOS)
    assert seen == [12, 24, 36, 48]  # one tick per finished scenario with a foreign executor


def test_the_training_progress_is_plain_lines_in_a_log(tmp_path, capsys):
    assert main(["train", "--budget", "300", "--out", str(tmp_path / "set")]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = [line for line in err.splitlines() if line.startswith("training: ")]
    assert (
        lines[-1]
        == f"training: {300 * len(SCENARIOS):,} of {300 * len(SCENARIOS):,} agent transitions done (100 %)"
    )
    assert len(lines) >= 2


class _Recording(ThreadPoolExecutor):
    def __init__(self):
        super().__init__(1)
        self.order = []

    def submit(self, fn, /, *args, **kwargs):
        self.order.append((args[0][0].n_rooms, args[0][0].n_agents))
        return super().submit(fn, *args, **kwargs)


def test_the_longest_training_is_handed_out_first():
    scenarios = [(25, 8), (18, 5), (10, 3), (20, 6)]
    with _Recording() as pool:
        results = train_scenarios(100, 0, scenarios=scenarios, executor=pool, **TINY)
    assert pool.order == [(10, 3), (18, 5), (20, 6), (25, 8)]  # fewest agents: most episode batches
    assert [(r.config.n_rooms, r.config.n_agents) for r in results] == scenarios


def test_a_training_with_more_replay_work_per_episode_is_handed_out_first():
    """The companion profile's 20-room training (A-281: 4,024 steps of 512 samples every 30 episodes)
    costs more than the 10-room ones with more episodes: it starts first, not third."""
    with _Recording() as pool:
        train_scenarios(None, 0, executor=pool, per_scenario={(20, 6): {"updates_per_replay": 16}},
                        episodes=2, **TINY)  # fmt: skip
    assert pool.order == [(20, 6), (10, 3), (18, 5), (25, 8)]


def test_a_scenario_takes_its_own_settings_and_bad_ones_are_refused():
    """A-281: ``per_scenario`` gives one scenario config keywords of its own, on top of the common ones."""
    with ThreadPoolExecutor(1) as pool:
        common, own = train_scenarios(
            None, 0, scenarios=[(3, 2), (4, 2)], executor=pool, per_scenario={(4, 2): {"gamma": 0.05}},
            episodes=2, **TINY,
        )  # fmt: skip
    assert (common.config.gamma, own.config.gamma) == (0.001, 0.05)
    with pytest.raises(TypeError, match="per_scenario"):
        train_scenarios(None, 0, scenarios=[(3, 2)], per_scenario={(3, 2): 0.05}, episodes=2, **TINY)
