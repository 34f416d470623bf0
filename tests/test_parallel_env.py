"""The PettingZoo environment: PettingZoo's own tests, equivalence with the reference loop, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("gymnasium")  # the module imports PettingZoo's test helpers below
pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test, parallel_seed_test

from refimpl.baselines import Greedy
from refimpl.completion import EQ12_READINGS
from refimpl.distribution import agent_counts
from refimpl.firesearch import END, FireSearch
from refimpl.mission import run_mission
from refimpl.parallel_env import FireSearchParallelEnv
from refimpl.readings import READINGS as SOURCE_READINGS

pytestmark = pytest.mark.optional("pettingzoo")

LAYOUTS = [(10, 3), (18, 5), (20, 6), (25, 8), (4, 2)]  # (4, 1) at l = 2 is a fixed outcome


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("rooms", "agents"), LAYOUTS)
def test_pettingzoo_parallel_api_test(rooms, agents):
    parallel_api_test(FireSearchParallelEnv(rooms, agents), num_cycles=100)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("rooms", "agents"), LAYOUTS)
def test_pettingzoo_parallel_seed_test(rooms, agents):
    parallel_seed_test(lambda: FireSearchParallelEnv(rooms, agents, consensus="average"))


def greedy_actions(env, infos, n_rooms, n_agents, pse_rooms=10):
    """What the BM baseline would choose for every live agent, from the infos alone."""
    eta = -(-n_rooms // pse_rooms)
    counts = agent_counts(n_agents, eta)
    actions = {}
    for name in env.agents:
        i = int(name.removeprefix("agent_"))
        info = infos[name]
        model = FireSearch(info["belief"].size - 1)
        actions[name] = model.greedy_action(info["belief"], info["location"], i // eta, int(counts[i % eta]))
    return actions


@settings(max_examples=12, deadline=None)
@given(
    layout=st.sampled_from(LAYOUTS[:4]),
    reading=st.sampled_from(EQ12_READINGS),
    seed=st.integers(0, 2**32 - 1),
)
def test_driving_the_env_with_bm_reproduces_run_mission(layout, reading, seed):
    """reset(seed=s) + BM's actions = run_mission(..., rng=default_rng(s)) with a BM team (A-114)."""
    rooms, agents = layout
    env = FireSearchParallelEnv(rooms, agents, reading=reading)
    _, infos = env.reset(seed=seed)
    while env.agents:
        _, _, _, _, infos = env.step(greedy_actions(env, infos, rooms, agents))
    expected = run_mission(rooms, agents, [Greedy()], rng=np.random.default_rng(seed), reading=reading)
    assert env.record() == expected


def test_spaces_follow_the_subenvironments():
    env = FireSearchParallelEnv(25, 8)
    assert [env.action_space(a).n for a in env.possible_agents] == [11, 11, 6, 11, 11, 6, 11, 11]
    for agent in env.possible_agents:
        space = env.observation_space(agent)
        assert space.shape == (22,) and space.dtype == np.float64
        assert env.observation_space(agent) is space
    observations, infos = env.reset(seed=0)
    for agent, x in observations.items():
        assert env.observation_space(agent).contains(x)
        assert x[10] == 1.0 and x.sum() == pytest.approx(2.0)  # at home, belief sums to 1
        assert infos[agent]["location"] == env.action_space(agent).n - 1  # home h = Δ
    assert infos["agent_2"]["subenvironment"] == 2 and infos["agent_2"]["belief"].size == 6


def test_step_rewards_are_the_reward_of_the_executed_action():
    env = FireSearchParallelEnv(18, 5)
    _, before = env.reset(seed=4)
    actions = {"agent_0": 3, "agent_1": 2, "agent_2": 5, "agent_3": 1, "agent_4": 7}
    observations, rewards, terminations, truncations, infos = env.step(actions)
    for i, agent in enumerate(env.possible_agents):
        model = FireSearch(10 if i % 2 == 0 else 8)
        n_local = 3 if i % 2 == 0 else 2
        expected = model.reward(before[agent]["belief"], model.home, i // 2, n_local)[actions[agent]]
        assert rewards[agent] == expected
        assert infos[agent]["executed_action"] == actions[agent]
        assert infos[agent]["location"] == actions[agent] - 1
        assert infos[agent]["observation"] in range(4)
        assert abs(infos[agent]["belief"].sum() - 1.0) < 1e-12
        assert np.array_equal(observations[agent][11 : 11 + model.n_states], infos[agent]["belief"])
    assert not any(terminations.values()) and not any(truncations.values())


def test_end_terminates_and_eq_12_ends_everyone():
    """18 × 5, equation reading: sub-environment 1 starts with 2 agents, so one `end` there ends the
    mission at the next step whatever the others choose (eq. (12))."""
    env = FireSearchParallelEnv(18, 5)
    _, start = env.reset(seed=0)
    _, rewards, terminations, _, infos = env.step({f"agent_{i}": END if i == 1 else 1 for i in range(5)})
    assert terminations == {f"agent_{i}": i == 1 for i in range(5)}
    assert rewards["agent_1"] == FireSearch(8).reward(start["agent_1"]["belief"], 8, 0, 2)[END]
    assert env.agents == ["agent_0", "agent_2", "agent_3", "agent_4"]
    _, rewards, terminations, truncations, after = env.step({name: 2 for name in env.agents})
    assert terminations == dict.fromkeys(env.possible_agents[:1] + env.possible_agents[2:], True)
    assert not any(truncations.values())
    assert all(info["executed_action"] == END and info["observation"] == -1 for info in after.values())
    model = FireSearch(10)
    assert rewards["agent_0"] == model.reward(infos["agent_0"]["belief"], 0, 0, 3)[END]
    assert env.agents == [] and env.record().iterations == 2


def test_step_cap_truncates():
    env = FireSearchParallelEnv(10, 3, max_steps=2)
    env.reset(seed=1)
    env.step({"agent_0": 1, "agent_1": 2, "agent_2": 3})
    _, _, terminations, truncations, _ = env.step({"agent_0": 2, "agent_1": 3, "agent_2": 4})
    assert truncations == dict.fromkeys(env.possible_agents, True)
    assert terminations == dict.fromkeys(env.possible_agents, False)
    assert env.agents == []


def test_reset_without_seed_continues_the_generator():
    a, b = FireSearchParallelEnv(10, 3), FireSearchParallelEnv(10, 3)
    a.reset(seed=5)
    b.reset(seed=5)
    fires = []
    for env in (a, b):
        env.reset()
        fires.append(env._mission.fire_room)
    assert fires[0] == fires[1]
    assert a.reset(seed=5)[1]["agent_0"]["belief"].tolist() == FireSearch(10).initial_belief().tolist()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"n_agents": "3"}, TypeError, r"n_agents='3': must be an integer"),
        ({"n_agents": 0}, ValueError, r"n_agents=0: must be >= 1"),
        ({"n_rooms": 0}, ValueError, r"n_rooms=0: must be >= 1"),
        ({"n_rooms": 25, "n_agents": 2}, ValueError, r"r=2: must be >= eta = 3"),
        ({"pse_rooms": 1.5}, TypeError, r"pse_rooms=1.5: must be an integer"),
        ({"reading": "vote"}, ValueError, r"reading='vote': must be one of"),
        ({"consensus": None}, ValueError, r"consensus=None: must be one of"),
        ({"max_steps": 0}, ValueError, r"max_steps=0: must be >= 1"),
    ],
)
def test_constructor_rejects_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        FireSearchParallelEnv(**({"n_rooms": 10, "n_agents": 3} | kwargs))


@pytest.mark.parametrize(
    ("actions", "error", "match"),
    [
        ([1, 1, 1], TypeError, r"actions=\[1, 1, 1\]: must be a mapping"),
        ({"agent_0": 1, "agent_1": 1}, ValueError, r"lacks an action for live agents \['agent_2'\]"),
        ({"agent_0": 1, "agent_1": 1, "agent_2": 1, "agent_9": 1}, ValueError, r"not live: \['agent_9'\]"),
        (
            {"agent_0": 1, "agent_1": 1, "agent_2": 11},
            ValueError,
            r"actions\['agent_2'\]=11: must be < e = 11",
        ),
        ({"agent_0": -1, "agent_1": 1, "agent_2": 1}, ValueError, r"actions\['agent_0'\]=-1: must be >= 0"),
        (
            {"agent_0": 1.0, "agent_1": 1, "agent_2": 1},
            TypeError,
            r"actions\['agent_0'\]=1.0: must be an int",
        ),
        ({"agent_0": True, "agent_1": 1, "agent_2": 1}, TypeError, r"actions\['agent_0'\]=True"),
    ],
)
def test_step_rejects_bad_actions_and_changes_nothing(actions, error, match):
    env = FireSearchParallelEnv(10, 3)
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step(actions)
    assert env._mission.t == 0 and env.agents == env.possible_agents


def test_dead_agent_may_not_act():
    env = FireSearchParallelEnv(10, 3, l=1)
    env.reset(seed=0)
    env.step({"agent_0": END, "agent_1": 1, "agent_2": 1})
    with pytest.raises(ValueError, match=r"not live: \['agent_0'\]"):
        env.step({"agent_0": 1, "agent_1": 1, "agent_2": 1})


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"seed": -1}, ValueError, r"seed=-1: must be >= 0"),
        ({"seed": "0"}, TypeError, r"seed='0': must be an integer"),
        ({"seed": 0, "options": 3}, TypeError, r"options=3: must be None or a mapping"),
    ],
)
def test_reset_rejects_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        FireSearchParallelEnv(10, 3).reset(**kwargs)


def test_state_errors():
    env = FireSearchParallelEnv(10, 3)
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step({})
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.record()
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"the mission is still running"):
        env.record()
    env.step(dict.fromkeys(env.agents, END))
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step({})
    with pytest.raises(ValueError, match=r"agent='agent_3': must be one of"):
        env.action_space("agent_3")
    with pytest.raises(TypeError, match=r"agent=0: must be an agent name \(a str\)"):
        env.observation_space(0)


MODEL_READINGS = [(r.name, v) for r in SOURCE_READINGS if r.scope == "model" for v in r.values]


@pytest.mark.parametrize(("name", "value"), MODEL_READINGS)
def test_rewards_are_the_mission_models_under_every_model_reading(name, value):
    """The env rewards with the model the mission runs (its layout's), whatever the model readings."""
    options = {name: value, "pse_rooms": 20}
    env = FireSearchParallelEnv(20, 6, **options)
    _, before = env.reset(seed=3)
    actions = {agent: 1 + k for k, agent in enumerate(env.possible_agents)}
    _, rewards, _, _, _ = env.step(actions)
    model = FireSearch(20, **{name: value})
    for i, agent in enumerate(env.possible_agents):
        expected = model.reward(before[agent]["belief"], model.home, i, 6)[actions[agent]]
        assert rewards[agent] == expected


def test_rewards_change_with_model_20():
    """Agent 0's rewards from home in a 20-room building: the companion's 20-room model is not the
    general one (A-186)."""
    row = {}
    for value in ("general", "companion"):
        env = FireSearchParallelEnv(20, 6, pse_rooms=20, model_20=value)
        env.reset(seed=0)
        row[value] = [env._reward_vector(0)[a] for a in range(6)]
    assert row["general"] == [-500.0, 80.0, 50.0, 40.0, 30.0, 10.0]
    assert row["companion"] == [-10.0, 60.0, 30.0, 20.0, 10.0, -10.0]
