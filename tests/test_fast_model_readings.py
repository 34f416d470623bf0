"""The model's readings (A-181 … A-186) in the fast twin: every kernel is bitwise the FireSearch method
under each reading, and the mission twin's records equal the reference
loop's under each (A-090). Each equality is paired with a check that the reading changes the reference's
result on the same kind of input, so the equality could not hold with the default kernel."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.baselines import Greedy
from refimpl.evaluation import mission_generators
from refimpl.fast import run_mission_batched, twin_can_run
from refimpl.fast.kernels import belief_update_rows, greedy_rows, reward_rows
from refimpl.firesearch import END, FireSearch
from refimpl.firesearch_values import UNKNOWN
from refimpl.mission import run_mission
from refimpl.options import MissionOptions
from refimpl.policies import QPolicy
from refimpl.readings import PROFILES, READINGS, model_readings
from refimpl.readings import READINGS as SOURCE_READINGS
from tests.test_fast import belief_rows, scouting_network

CHANGED_VALUES = {
    r.name: r.values[1:] for r in SOURCE_READINGS if r.name != "reading"
}  # every reading value beyond the paper profile's

MODEL_READINGS = {r.name: r.values for r in READINGS if r.scope == "model"}
CHANGED = [(name, value) for name, values in MODEL_READINGS.items() for value in values[1:]]
# Sizes where a reading acts: Δ = 10 (home_tours), Δ = 20 (model_20), and others where those are no-ops.
SIZES = st.sampled_from([10, 20]) | st.integers(1, 14) | st.sampled_from([15, 20, 21, 25])

FAST = settings(max_examples=50, deadline=None)


def _rewards(model, beliefs, locations, agent, team):
    """The reward kernel of every row, an agent index and a team size per row or one for all."""
    rows = (len(beliefs),)
    agents, teams = (np.broadcast_to(np.asarray(v, dtype=np.int64), rows) for v in (agent, team))
    return reward_rows(model, beliefs, np.asarray(locations, dtype=np.int64), agents, teams)


@st.composite
def reading_models(draw, fixed: tuple[str, str] | None = None) -> FireSearch:
    """A FireSearch of a drawn size with every model reading drawn, ``fixed`` = (name, value) imposed."""
    readings = {name: draw(st.sampled_from(values)) for name, values in MODEL_READINGS.items()}
    if fixed is not None:
        readings[fixed[0]] = fixed[1]
    return FireSearch(draw(SIZES), **readings)


@st.composite
def reading_beliefs(draw, model: FireSearch, max_rows: int = 8) -> np.ndarray:
    """Beliefs of tests/test_fast.py (zeros, exact ties, near ties under a leading ``u``, random), plus
    near ties under a small ``u`` (rank ties in the search cases: chains of steps < 1e-4 that anchored and
    chained ranks split differently) and ``u``-leading beliefs with a random room profile (tours)."""
    rows = [*draw(belief_rows(model, max_rows // 2))]
    for _ in range(draw(st.integers(0, max_rows // 2))):
        kind = draw(st.sampled_from(["chained_ties", "u_leads", "peaked"]))
        n = model.n_rooms
        if kind == "chained_ties":
            steps = draw(st.lists(st.integers(0, 6), min_size=n, max_size=n))
            rooms = 1.0 / n + 6e-5 * np.array(steps, dtype=float)
            u = draw(st.sampled_from([0.0, 0.01 / n, 0.5 / n]))
            row = np.concatenate([[u], rooms])
        else:
            seed = draw(st.integers(0, 2**32 - 1))
            row = np.random.default_rng(seed).random(model.n_states) ** 2
            if kind == "u_leads":
                row[0] = row[1:].max() * draw(st.sampled_from([1.0, 1.5, 4.0]))
            else:
                row[1 + draw(st.integers(0, n - 1))] += draw(st.sampled_from([1.0, 3.0, 10.0]))
        rows.append(row / row.sum())
    return np.array(rows)


@st.composite
def reward_arguments(draw, model: FireSearch):
    beliefs = draw(reading_beliefs(model))
    n = len(beliefs)
    locations = np.array(draw(st.lists(st.integers(0, model.home), min_size=n, max_size=n)))
    at_home = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    locations[at_home] = model.home  # home rows often: the home tours and end_tour
    team = np.array(draw(st.lists(st.integers(1, 8), min_size=n, max_size=n)))
    agents = np.array([draw(st.integers(0, t - 1)) for t in team])
    return beliefs, locations, agents, team


def _scout_arguments(data, model: FireSearch, n: int) -> tuple[np.ndarray, np.ndarray]:
    actions = np.array(data.draw(st.lists(st.integers(0, model.n_rooms), min_size=n, max_size=n)))
    observations = np.array(
        [UNKNOWN if a == END else data.draw(st.integers(0, UNKNOWN)) for a in actions], dtype=np.int64
    )
    return actions, observations


# --- the model, row by row ----------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "value"), [(None, None), *CHANGED])
@FAST
@given(data=st.data())
def test_belief_update_is_bitwise_the_reference_under_each_reading(name, value, data):
    model = data.draw(reading_models(None if name is None else (name, value)))
    beliefs = data.draw(reading_beliefs(model))
    actions, observations = _scout_arguments(data, model, len(beliefs))
    batched, totals = belief_update_rows(model, beliefs.copy(), actions, observations)
    assert np.all(totals > 0.0)
    for i in range(len(beliefs)):
        expected = model.belief_update(beliefs[i], int(actions[i]), int(observations[i]))
        assert batched[i].tobytes() == expected.tobytes()


@pytest.mark.parametrize(("name", "value"), [(None, None), *CHANGED])
@FAST
@given(data=st.data())
def test_reward_and_greedy_are_bitwise_the_reference_under_each_reading(name, value, data):
    model = data.draw(reading_models(None if name is None else (name, value)))
    beliefs, locations, agents, team = data.draw(reward_arguments(model))
    rewards = _rewards(model, beliefs, locations, agents, team)
    greedy = greedy_rows(model, rewards)
    for i in range(len(beliefs)):
        args = (beliefs[i], int(locations[i]), int(agents[i]), int(team[i]))
        assert rewards[i].tobytes() == model.reward(*args).tobytes()
        assert int(greedy[i]) == model.greedy_action(*args)


def test_the_20_room_model_at_20_rooms_with_every_agent_and_location():
    """Every location and agent table (agent % 6, agents 0 … 7) of the companion's 20-room model, on a
    ``u``-leading belief (tours, no ranks) and on search beliefs (five ranks), with both rank-tie rules."""
    rng = np.random.default_rng(20)
    for rank_ties in MODEL_READINGS["rank_ties"]:
        model = FireSearch(20, model_20="companion", rank_ties=rank_ties, end_tour="added")
        beliefs = rng.random((8, 21)) ** 3
        beliefs[:4, 0] = 5.0
        beliefs /= beliefs.sum(axis=1, keepdims=True)
        rows = np.array(
            [(b, location, agent) for b in range(8) for location in range(21) for agent in range(8)]
        )
        b, locations, agents = beliefs[rows[:, 0]], rows[:, 1], rows[:, 2]
        rewards = _rewards(model, b, locations, agents, 8)
        for i in range(len(rows)):
            assert rewards[i].tobytes() == model.reward(b[i], int(locations[i]), int(agents[i]), 8).tobytes()


# --- each reading changes the reference's result on these inputs, so the equalities above can fail ---------


def _reference_rewards(model, beliefs, locations, agents, team):
    return np.stack(
        [
            model.reward(b, int(x), int(a), int(t))
            for b, x, a, t in zip(beliefs, locations, agents, team, strict=True)
        ]
    )


@pytest.mark.parametrize(("name", "value"), CHANGED)
def test_each_reading_changes_the_reference_and_the_twin_follows(name, value):
    """On fixed inputs of the strategies' kinds, the reading changes the reference's result; the twin gives
    the reading's result, not the default's (a default kernel would fail the equality tests above)."""
    n_rooms = 20 if name == "model_20" else 10
    default, changed = FireSearch(n_rooms), FireSearch(n_rooms, **{name: value})
    rng = np.random.default_rng(5)
    beliefs = rng.random((60, n_rooms + 1)) ** 2
    beliefs[:20, 0] = 3.0  # u leads: tours, end_tour
    beliefs[20:40, 1:] = 0.1 + 6e-5 * rng.integers(0, 6, size=(20, n_rooms))  # near ties: rank ties
    beliefs[20:40, 0] = 0.0
    beliefs /= beliefs.sum(axis=1, keepdims=True)
    locations = np.where(np.arange(60) % 2 == 0, n_rooms, rng.integers(0, n_rooms, size=60))
    agents = np.arange(60) % 3
    team = np.full(60, 3)
    if name == "drift":
        actions = rng.integers(1, n_rooms + 1, size=60)
        observations = rng.integers(0, UNKNOWN, size=60)
        expected = np.stack(
            [
                changed.belief_update(b, int(a), int(o))
                for b, a, o in zip(beliefs, actions, observations, strict=True)
            ]
        )
        other = np.stack(
            [
                default.belief_update(b, int(a), int(o))
                for b, a, o in zip(beliefs, actions, observations, strict=True)
            ]
        )
        twin = belief_update_rows(changed, beliefs, actions, observations)[0]
    elif name == "bm_ties":
        tied = np.zeros((3, n_rooms + 1))
        tied[:, 1 + np.arange(3)], tied[:, 4:] = [[0.3, 0.3, 0.1], [0.2, 0.25, 0.25], [0.4, 0.1, 0.4]], 0.0
        tied /= tied.sum(axis=1, keepdims=True)  # two rooms tie at rank 1 in the search case
        expected = np.array([changed.greedy_action(b, n_rooms, 0, 3) for b in tied])
        other = np.array([default.greedy_action(b, n_rooms, 0, 3) for b in tied])
        twin = greedy_rows(changed, _rewards(changed, tied, np.full(3, n_rooms), 0, 3))
    else:
        expected = _reference_rewards(changed, beliefs, locations, agents, team)
        other = _reference_rewards(default, beliefs, locations, agents, team)
        twin = _rewards(changed, beliefs, locations, agents, team)
    assert not np.array_equal(expected, other)
    assert twin.tobytes() == expected.tobytes()


def test_the_readings_are_no_ops_where_the_reference_ignores_them():
    """home_tours acts at Δ = 10 only, model_20 at Δ = 20 only, end_tour not with the 20-room model."""
    rng = np.random.default_rng(9)
    for n_rooms, readings in [(9, {"home_tours": "companion"}), (19, {"model_20": "companion"})]:
        beliefs = rng.random((12, n_rooms + 1))
        beliefs[:, 0] = 5.0
        beliefs /= beliefs.sum(axis=1, keepdims=True)
        args = (beliefs, np.full(12, n_rooms), np.arange(12) % 3, np.full(12, 3))
        assert _rewards(FireSearch(n_rooms, **readings), *args).tobytes() == (
            _rewards(FireSearch(n_rooms), *args).tobytes()
        )
    model = FireSearch(20, model_20="companion")
    beliefs = np.tile(model.initial_belief(), (3, 1))
    args = (beliefs, np.array([20, 20, 4]), np.arange(3), 3)
    added = FireSearch(20, model_20="companion", end_tour="added")
    assert _rewards(added, *args).tobytes() == _rewards(model, *args).tobytes()


# --- the mission twin -------------------------------------------------------------------------------------


def test_the_twin_runs_every_model_reading():
    for name, value in CHANGED:
        assert value in CHANGED_VALUES[name] and twin_can_run(MissionOptions(**{name: value}))


def _both(n_rooms, n_agents, team, seed, count, **options):
    twin = run_mission_batched(n_rooms, n_agents, team, mission_generators(seed, count), **options)
    reference = [
        run_mission(n_rooms, n_agents, team, rng=g, **options) for g in mission_generators(seed, count)
    ]
    return twin, reference


# (n_rooms, n_agents, pse_rooms): one environment of 10 and of 20 rooms, and PSE 10 in 20/30 rooms.
BUILDINGS = [(10, 3, 10), (20, 6, 20), (20, 6, 10), (30, 9, 10)]


@pytest.mark.parametrize(("name", "value"), CHANGED)
@pytest.mark.parametrize(("n_rooms", "n_agents", "pse_rooms"), BUILDINGS)
def test_mission_twin_equals_the_reference_under_each_reading(name, value, n_rooms, n_agents, pse_rooms):
    for team in ([Greedy()], [QPolicy(scouting_network(pse_rooms, 4, (16,)).forward, pse_rooms)]):
        twin, reference = _both(n_rooms, n_agents, team, 17, 6, pse_rooms=pse_rooms, **{name: value})
        assert twin == reference


def test_mission_twin_equals_the_reference_under_the_companion_model_readings():
    """All six model readings at once (the companion profile's), 20 rooms × 6 agents with PSE 20 and the
    companion's 20-room model, and PSE 10 in 20- and 30-room buildings; Greedy, QPolicy and mixed teams."""
    readings = model_readings(PROFILES["companion"])
    assert readings["model_20"] == "companion" and len(readings) == len(MODEL_READINGS)
    for n_rooms, n_agents, pse_rooms in BUILDINGS:
        net = scouting_network(pse_rooms, 8, (16, 16))
        for team in ([Greedy()], [net], [Greedy(), net]):
            twin, reference = _both(n_rooms, n_agents, team, 3, 12, pse_rooms=pse_rooms, **readings)
            assert twin == reference


@pytest.mark.parametrize(
    ("name", "value", "n_rooms", "n_agents", "pse_rooms", "policy"),
    [
        ("drift", "per-room", 20, 6, 10, "net"),
        ("drift", "per-room", 10, 3, 10, "greedy"),
        ("bm_ties", "last", 10, 3, 10, "greedy"),
        ("home_tours", "companion", 10, 3, 10, "greedy"),
        ("model_20", "companion", 20, 6, 20, "greedy"),
    ],
)
def test_the_reading_reaches_the_mission_twin(name, value, n_rooms, n_agents, pse_rooms, policy):
    """The readings that change missions here change the twin's traces too (so the equality above is not
    the default twin matching by chance). rank_ties and end_tour change no BM or QPolicy mission here
    (A-182, A-184: BM never picks ``end`` while ``u`` leads, and no tie chain flips its argmax), so the
    kernel tests above are what tells their twin from the default one."""
    team = [Greedy()] if policy == "greedy" else [scouting_network(pse_rooms, 4, (16,))]

    def traces(**readings):
        rngs = mission_generators(2, 40)
        records = run_mission_batched(n_rooms, n_agents, team, rngs, pse_rooms=pse_rooms, **readings)
        return [record.trace for record in records]  # the records themselves also name the readings

    assert traces(**{name: value}) != traces()
