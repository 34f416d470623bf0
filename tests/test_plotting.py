"""The mission plot and Figs. 2–3: the data they draw (no matplotlib needed), the figures (plot extra)."""

import sys

import numpy as np
import pytest

from refimpl.baselines import Greedy
from refimpl.cli import main
from refimpl.experiments import PSE, SCENARIOS, table_one, train_scenarios
from refimpl.figures import (
    CLIP_PERCENTILES,
    bar_kind,
    budget_text,
    episodes_text,
    mean_label,
    reward_limits,
    running_reward,
    smoothed,
    write_figures,
)
from refimpl.firesearch import END, FireSearch
from refimpl.mission import Mission, run_mission
from refimpl.plotting import HOME, agent_paths, belief_history, plot_mission
from refimpl.policy_saving import save_policies
from refimpl.policy_store import SHIPPED, load_policies, scenario_label


class ScoutFirstRoom:
    """Every agent scouts room 0 of its sub-environment; agent 0 of the 8-room one ends at once."""

    def act(self, model, location, belief, agent, n_agents):
        return END if model.n_rooms == 8 and agent == 0 else 1


def scripted_record(**options):
    mission = Mission(18, 5, [ScoutFirstRoom()], rng=np.random.default_rng(0), **options)
    while not mission.done:
        mission.step()
    return mission.record()


@pytest.fixture
def figure_module():
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    return Figure


def test_agent_paths_map_subenvironment_rooms_to_building_rooms():
    """18 × 5: agents 0, 2, 4 scout building room 0, agent 3 room 10; agent 1 ends at step 1, and
    eq. (12) (equation reading, l = 2) ends everyone at step 2."""
    paths = agent_paths(scripted_record())
    nan = np.nan
    expected = [[HOME] * 5, [0, nan, 0, 10, 0], [nan] * 5]
    np.testing.assert_array_equal(paths, np.array(expected, dtype=float))


def test_agent_paths_follow_the_step_cap():
    paths = agent_paths(scripted_record(reading="example", max_steps=3))
    assert paths.shape == (4, 5)
    np.testing.assert_array_equal(paths[1:, 0], [0, 0, 0])
    np.testing.assert_array_equal(paths[1:, 3], [10, 10, 10])


@pytest.mark.parametrize("consensus", ["nb", "average", "none"])
def test_belief_history_averages_each_subenvironment(consensus):
    record = run_mission(25, 8, [Greedy()], rng=np.random.default_rng(5), consensus=consensus)
    history = belief_history(record)
    assert history.shape == (25, record.iterations + 1)
    np.testing.assert_array_equal(history[:10, 0], FireSearch(10).initial_belief()[1:])
    np.testing.assert_array_equal(history[20:, 0], FireSearch(5).initial_belief()[1:])
    for t, step in enumerate(record.trace, start=1):
        third = np.mean([step.beliefs[i][1:] for i in (2, 5)], axis=0)
        np.testing.assert_array_equal(history[20:, t], third)
    assert np.all((history >= 0) & (history <= 1))


def test_nb_agents_share_the_plotted_belief():
    record = run_mission(10, 3, [Greedy()], rng=np.random.default_rng(2))
    last = record.trace[0]
    assert all(o >= 0 for o in last.observations)  # everyone observed, so NB made them agree
    np.testing.assert_array_equal(belief_history(record)[:, 1], np.array(last.beliefs[0][1:]))


def test_plot_mission_draws_paths_and_beliefs(figure_module):
    record = run_mission(18, 5, [Greedy()], rng=np.random.default_rng(1))
    figure = plot_mission(record)
    assert isinstance(figure, figure_module)
    paths_axes, belief_axes, _colorbar = figure.axes
    lines = {line.get_label(): line for line in paths_axes.lines}
    paths = agent_paths(record)
    for i in range(5):
        np.testing.assert_array_equal(lines[f"agent {i}"].get_ydata(), paths[:, i])
    np.testing.assert_array_equal(belief_axes.images[0].get_array(), belief_history(record))
    outcome = "success" if record.success else "failure"
    assert f"18 rooms × 5 agents: {outcome} after {record.iterations} steps" in figure.get_suptitle()


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_plot_mission_writes_the_file(figure_module, tmp_path, suffix, magic):
    path = tmp_path / f"mission{suffix}"
    plot_mission(scripted_record(), path=path)
    assert path.read_bytes().startswith(magic)
    plot_mission(scripted_record(), path=str(path))
    assert path.stat().st_size > 0


@pytest.mark.parametrize("function", [plot_mission, agent_paths, belief_history])
def test_a_record_is_required(function):
    with pytest.raises(TypeError, match=r"record=\{'n_rooms': 3\}: must be a refimpl.records.MissionRecord"):
        function({"n_rooms": 3})


def test_beliefs_are_required():
    record = run_mission(10, 3, [Greedy()], rng=np.random.default_rng(0), keep_beliefs=False)
    for function in (plot_mission, belief_history):
        with pytest.raises(ValueError, match=r"record=.*: has no beliefs in its trace: .*keep_beliefs=True"):
            function(record)
    assert agent_paths(record).shape == (record.iterations + 1, 3)


def test_path_must_be_a_path():
    with pytest.raises(TypeError, match=r"path=3: must be None, a str or an os.PathLike"):
        plot_mission(scripted_record(), path=3)


def test_without_matplotlib_the_error_names_the_extra(monkeypatch):
    for name in ("matplotlib", "matplotlib.figure", "matplotlib.ticker"):
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(ImportError, match=r"plot_mission needs matplotlib, .*pip install 'refimpl\[plot\]'"):
        plot_mission(scripted_record())


TINY = {"hidden": (8,), "batch_size": 8, "memory_size": 100}


@pytest.fixture(scope="module")
def episode_set(tmp_path_factory):
    """A policy set trained with an episode budget (its manifest holds no transition budget)."""
    folder = tmp_path_factory.mktemp("episodes")
    save_policies(train_scenarios(None, 0, episodes=4, **TINY), folder)
    return load_policies(folder)


def test_fig2_limits_clip_single_episodes_but_keep_the_mean_curve():
    rewards = np.concatenate([np.linspace(-1000, 2000, 1000), [17_480.0, -46_775.0]])
    low, high, below, above = reward_limits(rewards)
    assert (below, above) == (1, 1)
    assert low < np.percentile(rewards, CLIP_PERCENTILES[0]) and high > np.percentile(
        rewards, CLIP_PERCENTILES[1]
    )
    assert low <= smoothed(rewards).min() and smoothed(rewards).max() <= high
    shipped = load_policies(SHIPPED)[scenario_label(*PSE)].episode_rewards
    _, high, _, above = reward_limits(shipped)
    assert shipped.max() == 17_480 > high and above >= 1  # the outlier of docs/results.md is not drawn


def test_the_running_reward_is_the_companions_and_sums_the_agents():
    """A-283: running ← 0.05·R + 0.95·running from 0; linear, so the team's equals the agents' sum."""
    agents = np.array([[10.0, -4.0, 7.0], [2.0, 6.0, -1.0]])
    team = running_reward(agents.sum(axis=0))
    assert team[0] == pytest.approx(0.05 * 12.0) and team[1] == pytest.approx(0.05 * 2 + 0.95 * team[0])
    assert team == pytest.approx(running_reward(agents[0]) + running_reward(agents[1]))
    with pytest.raises(ValueError, match="rate=0"):
        running_reward(agents[0], rate=0)
    shipped = load_policies(SHIPPED)[scenario_label(*PSE)].episode_rewards
    low, high, _, _ = reward_limits(shipped, "running")
    assert low <= running_reward(shipped)[9::10].min() and running_reward(shipped)[9::10].max() <= high
    with pytest.raises(ValueError, match="curve='ema'"):
        reward_limits(shipped, "ema")


def test_fig2_draws_the_running_reward_when_asked(episode_set, figure_module):
    from refimpl import figures

    figure = figures._fig2(figure_module, figures._scenario_teams(episode_set), "running")
    for ax in figure.axes:
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert legend[1].startswith("running reward (0.05·R + 0.95·running)")
        assert len(ax.get_lines()[1].get_xdata()) == 1  # 4 episodes: the last value, before a 10th


def test_the_budget_is_said_as_trained(episode_set):
    shipped = load_policies(SHIPPED)
    assert budget_text(shipped.values()) == "every team trained for 300,000 agent transitions"
    assert budget_text(episode_set.values()) == "every team trained for 4 episodes"
    mixed = [shipped[scenario_label(*PSE)], episode_set[scenario_label(*PSE)]]
    assert budget_text(mixed) == "the teams were trained with different budgets"


def test_fig3_draws_the_pse_in_its_own_building_as_one_bar():
    rows = table_one(load_policies(SHIPPED), missions=2)
    kinds = [(row.rooms, row.agents, bar_kind(row)) for row in rows]
    assert kinds[:2] == [(*PSE, "own"), (*PSE, "BM")]
    for rooms, agents in SCENARIOS[1:]:
        assert [k for n, r, k in kinds if (n, r) == (rooms, agents)] == ["dedicated", "extended", "BM"]


def test_fig2_at_a_tiny_budget_says_what_it_draws(episode_set, figure_module):
    from refimpl import figures

    figure = figures._fig2(figure_module, figures._scenario_teams(episode_set))
    for ax in figure.axes:
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [
            "one episode",
            "mean of the episodes so far",
        ]
        assert ax.get_title().endswith(": 4 episodes")
        ticks = ax.get_xticks()
        assert np.array_equal(ticks, np.round(ticks)), "integer episode ticks"
    assert (episodes_text(1), episodes_text(1_000)) == ("1 episode", "1,000 episodes")
    assert (
        mean_label(100) == "mean of the episodes so far"
        and mean_label(101) == "mean of the last 100 episodes"
    )


def test_the_mission_plot_keys_its_end_markers(figure_module):
    record = scripted_record()  # agent 0 of the 8-room sub-environment ends at once
    labels = [line.get_label() for line in plot_mission(record).axes[0].get_legend().get_lines()]
    assert "played end (Eq. (11))" in labels


def test_figures_of_an_episode_budget_set(episode_set, tmp_path):
    """Issue 12: the Fig. 2 title used to format the missing transition budget and crash."""
    pytest.importorskip("matplotlib")
    paths = write_figures(episode_set, table_one(episode_set, missions=2), tmp_path / "new")
    assert [p.name for p in paths] == ["fig2_training_reward.png", "fig3_success_rate.png"]
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in paths)


def test_reproduce_trains_with_an_episode_budget_and_draws(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert main(["reproduce", "--train", "--episodes", "2", "--missions", "1", "--out", str(tmp_path)]) == 0
    assert "figures: " in capsys.readouterr().err
    assert (tmp_path / "fig2_training_reward.png").stat().st_size > 10_000


def test_write_figures_without_matplotlib_names_the_extra(monkeypatch, episode_set, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r"write_figures needs matplotlib, .*pip install 'refimpl\[plot\]'"):
        write_figures(episode_set, table_one(episode_set, missions=1), tmp_path)
    assert not list(tmp_path.iterdir())
