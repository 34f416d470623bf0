"""Tests of refimpl.fast: every kernel is bitwise its reference row by row, and the mission twin's records
are the reference loop's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.baselines import Greedy
from refimpl.completion import EQ12_READINGS
from refimpl.consensus import ALL_ON_ONE, FOCUS_WEIGHT, novelty_biased_consensus
from refimpl.evaluation import evaluate, mission_generators
from refimpl.fast import evaluate_batched, run_mission_batched
from refimpl.fast.kernels import (
    belief_update_rows,
    forward_rows,
    greedy_rows,
    input_vector_rows,
    novelty_biased_rows,
    reward_rows,
    sample_observation_rows,
)
from refimpl.firesearch import END, FireSearch
from refimpl.firesearch_values import UNKNOWN
from refimpl.mission import run_mission
from refimpl.options import CONSENSUS_RULES
from refimpl.policies import PolicyError, QPolicy
from refimpl.policy_store import load_policies
from refimpl.qnet import QNetwork
from refimpl.readings import READINGS as SOURCE_READINGS

CHANGED_VALUES = {
    r.name: r.values[1:] for r in SOURCE_READINGS if r.name != "reading"
}  # every reading value beyond the paper profile's

FAST = settings(max_examples=60, deadline=None)


@st.composite
def belief_rows(draw, model: FireSearch, max_rows: int = 6) -> np.ndarray:
    """(B, S) beliefs: coarse ones with zeros and exact ties, fine ones near the 1e-4 rank tolerance,
    and generic random ones."""
    rows = []
    for _ in range(draw(st.integers(1, max_rows))):
        kind = draw(st.sampled_from(["coarse", "near_ties", "random"]))
        if kind == "coarse":
            weights = draw(st.lists(st.integers(0, 6), min_size=model.n_states, max_size=model.n_states))
            weights[0] += sum(weights) == 0
            rows.append(np.array(weights, dtype=float) / sum(weights))
        elif kind == "near_ties":
            steps = draw(st.lists(st.integers(0, 4), min_size=model.n_rooms, max_size=model.n_rooms))
            rooms = 0.4 / model.n_rooms + 5e-5 * np.array(steps, dtype=float)
            rows.append(np.concatenate([[1.0 - rooms.sum()], rooms]))
        else:
            seed = draw(st.integers(0, 2**32 - 1))
            values = np.random.default_rng(seed).random(model.n_states) ** 3
            rows.append(values / values.sum())
    return np.array(rows)


models = st.integers(1, 14).map(FireSearch)


# --- the kernels, row by row: the reference's arithmetic, unchecked (their callers check) -----


@FAST
@given(st.data())
def test_belief_update_is_bitwise_the_reference(data):
    model = data.draw(models)
    beliefs = data.draw(belief_rows(model))
    actions = np.array(
        data.draw(st.lists(st.integers(0, model.n_rooms), min_size=len(beliefs), max_size=len(beliefs)))
    )
    observations = np.array(
        [UNKNOWN if a == END else data.draw(st.integers(0, UNKNOWN)) for a in actions], dtype=np.int64
    )
    batched, totals = belief_update_rows(model, beliefs, actions, observations)
    assert np.all(totals > 0.0)  # every scout observation has positive probability
    for i in range(len(beliefs)):
        expected = model.belief_update(beliefs[i], int(actions[i]), int(observations[i]))
        assert batched[i].tobytes() == expected.tobytes()


@FAST
@given(st.data())
def test_sample_observations_match_the_reference(data):
    model = data.draw(models)
    n = data.draw(st.integers(1, 8))
    states = np.array(data.draw(st.lists(st.integers(0, model.n_rooms), min_size=n, max_size=n)))
    actions = np.array(data.draw(st.lists(st.integers(0, model.n_rooms), min_size=n, max_size=n)))
    edges = st.sampled_from([0.0, 0.045, 0.09, 0.45, 0.9, 0.99, np.nextafter(1.0, 0.0)])
    u = np.array(data.draw(st.lists(st.floats(0.0, 1.0, exclude_max=True) | edges, min_size=n, max_size=n)))
    drawn = sample_observation_rows(states, actions, u)
    expected = [
        model.sample_observation(int(s), int(a), float(x)) for s, a, x in zip(states, actions, u, strict=True)
    ]
    assert drawn.tolist() == expected


@FAST
@given(st.data())
def test_input_vectors_match_the_reference(data):
    model = data.draw(models)
    beliefs = data.draw(belief_rows(model))
    locations = np.array(
        data.draw(st.lists(st.integers(0, model.home), min_size=len(beliefs), max_size=len(beliefs)))
    )
    size = model.n_rooms + data.draw(st.integers(0, 3))
    vectors = input_vector_rows(model.n_rooms, locations, beliefs, size)
    for i in range(len(beliefs)):
        assert vectors[i].tobytes() == model.input_vector(int(locations[i]), beliefs[i], size).tobytes()


@FAST
@given(st.data())
def test_reward_and_greedy_are_bitwise_the_reference(data):
    model = data.draw(models)
    beliefs = data.draw(belief_rows(model))
    n = len(beliefs)
    locations = np.array(data.draw(st.lists(st.integers(0, model.home), min_size=n, max_size=n)))
    team = np.array(data.draw(st.lists(st.integers(1, 7), min_size=n, max_size=n)))
    agents = np.array([data.draw(st.integers(0, t - 1)) for t in team])
    rewards = reward_rows(model, beliefs, locations, agents, team)
    greedy = greedy_rows(model, rewards)
    for i in range(n):
        args = (beliefs[i], int(locations[i]), int(agents[i]), int(team[i]))
        assert rewards[i].tobytes() == model.reward(*args).tobytes()
        assert greedy[i] == model.greedy_action(*args)


@FAST
@given(st.data())
def test_novelty_biased_is_bitwise_the_reference_on_members(data):
    model = data.draw(st.integers(1, 12).map(FireSearch))
    n_agents = data.draw(st.integers(1, 12))
    rows = data.draw(st.integers(1, 5))
    drawn = [data.draw(belief_rows(model, n_agents)) for _ in range(rows)]
    beliefs = np.stack([np.resize(b, (n_agents, model.n_states)) for b in drawn])
    components = np.array(
        data.draw(
            st.lists(
                st.lists(st.integers(-1, model.n_rooms), min_size=n_agents, max_size=n_agents),
                min_size=rows,
                max_size=rows,
            )
        )
    )
    members = np.array(
        data.draw(
            st.lists(
                st.lists(st.booleans(), min_size=n_agents, max_size=n_agents), min_size=rows, max_size=rows
            )
        )
    )
    on_one = data.draw(st.lists(st.booleans(), min_size=rows, max_size=rows))  # every agent on one
    components[on_one] = components[on_one, :1]
    weight = data.draw(st.sampled_from([0.8, 0.5, 0.3]))
    all_on_one = data.draw(st.sampled_from(ALL_ON_ONE))
    common = novelty_biased_rows(beliefs, components, members, weight, all_on_one)
    for r in range(rows):
        chosen = np.flatnonzero(members[r])
        if chosen.size == 0:
            expected = beliefs[r, 0]
        else:
            expected = novelty_biased_consensus(
                beliefs[r, chosen], components[r, chosen], focus_weight=weight, all_on_one=all_on_one
            )
        assert common[r].tobytes() == expected.tobytes()


@pytest.mark.parametrize("all_on_one", ALL_ON_ONE)
def test_novelty_biased_many_members(all_on_one):
    """Sixteen members cross numpy's 8-wide pairwise-sum blocks; still bitwise (row 2: all on one)."""
    rng = np.random.default_rng(7)
    beliefs = rng.random((3, 16, 6)) ** 2
    beliefs /= beliefs.sum(axis=2, keepdims=True)
    components = rng.integers(-1, 6, size=(3, 16))
    components[2] = 4
    members = np.ones((3, 16), dtype=bool)
    common = novelty_biased_rows(beliefs, components, members, FOCUS_WEIGHT, all_on_one)
    for r in range(3):
        expected = novelty_biased_consensus(beliefs[r], components[r], all_on_one=all_on_one)
        assert common[r].tobytes() == expected.tobytes()


# --- the mission twin ---------------------------------------------------------------------------------------


def scouting_network(pse_rooms: int, seed: int, hidden: tuple[int, ...] = (8,)) -> QNetwork:
    """A random QNetwork of the PSE's shape whose ``end`` output is pushed down, so missions run on."""
    net = QNetwork.init(2 * (pse_rooms + 1), pse_rooms + 1, hidden, rng=np.random.default_rng(seed))
    layers = [(W, b.copy()) for W, b in net.layers]
    layers[-1][1][0] -= 2.0
    return QNetwork(layers)


class _LowestRoom:
    """A decision rule without a batched form: scout room 0 of the sub-environment, then end."""

    def act(self, model, location, belief, agent, n_agents):
        return END if location == 0 else 1


@st.composite
def scenarios(draw):
    pse_rooms = draw(st.integers(1, 10))
    n_rooms = draw(st.integers(1, 30))
    eta = -(-n_rooms // pse_rooms)
    n_agents = draw(st.integers(eta, eta + 8))
    kinds = draw(
        st.lists(
            st.sampled_from(["greedy", "net", "net.forward", "callable", "rule"]), min_size=1, max_size=3
        )
    )
    seed = draw(st.integers(0, 2**16))
    members = {
        "greedy": lambda: Greedy(),
        "net": lambda: scouting_network(pse_rooms, seed),
        "net.forward": lambda: QPolicy(scouting_network(pse_rooms, seed + 1, (6, 5)).forward, pse_rooms),
        "callable": lambda: lambda x: x[: pse_rooms + 1] - x[pse_rooms + 1 :],
        "rule": lambda: _LowestRoom(),
    }
    options = {
        "pse_rooms": pse_rooms,
        "l": draw(st.integers(1, 3)),
        "reading": draw(st.sampled_from(EQ12_READINGS)),
        "max_steps": draw(st.integers(1, 30)),
        "consensus": draw(st.sampled_from(CONSENSUS_RULES)),
        "keep_beliefs": draw(st.booleans()),
        "allow_fixed_outcome": True,  # degenerate layouts too: both loops must agree on them
    }
    for name, values in twin_values().items():  # every reading of the sources the twin runs
        options[name] = draw(st.sampled_from(values))
    return n_rooms, n_agents, [members[k]() for k in kinds], options


def twin_values() -> dict[str, tuple[str, ...]]:
    """Per reading of the sources (``reading`` aside, drawn above), the values the twin runs: the paper
    profile's and those of CHANGED_VALUES, so the strategy grows with the table."""
    return {
        r.name: (r.paper, *CHANGED_VALUES.get(r.name, ())) for r in SOURCE_READINGS if r.name != "reading"
    }


@settings(max_examples=200, deadline=None)
@given(scenarios(), st.integers(0, 2**32 - 1), st.integers(1, 5))
def test_run_mission_batched_records_equal_the_reference_loop(scenario, seed, count):
    n_rooms, n_agents, team, options = scenario
    expected = [
        run_mission(n_rooms, n_agents, team, rng=g, **options) for g in mission_generators(seed, count)
    ]
    assert (
        run_mission_batched(n_rooms, n_agents, team, mission_generators(seed, count), **options) == expected
    )


def test_average_consensus_of_many_observers_is_the_references():
    """13 agents in one sub-environment: the gain falls below 0.05 (A-063), in both engines."""
    expected = [run_mission(10, 13, [Greedy()], rng=g, consensus="average") for g in mission_generators(0, 2)]
    assert run_mission_batched(10, 13, [Greedy()], mission_generators(0, 2), consensus="average") == expected


def test_run_mission_batched_equal_on_table_one_scenarios():
    net = scouting_network(10, 3, (16, 16))
    for n_rooms, n_agents in [(10, 3), (18, 5), (20, 6), (25, 8)]:
        for team, pse in [([net], 10), ([Greedy()], n_rooms)]:
            rngs = mission_generators(11, 8)
            twin = run_mission_batched(n_rooms, n_agents, team, rngs, pse_rooms=pse)
            expected = [
                run_mission(n_rooms, n_agents, team, rng=g, pse_rooms=pse) for g in mission_generators(11, 8)
            ]
            assert twin == expected


def test_evaluate_batched_equals_evaluate():
    team = [scouting_network(10, 5)]
    assert evaluate_batched(18, 5, team, missions=12, seed=4) == evaluate(18, 5, team, missions=12, seed=4)


def test_run_mission_batched_of_no_generators():
    assert run_mission_batched(10, 3, [Greedy()], []) == []


def test_run_mission_batched_reports_the_policy_error_of_the_reference():
    wrong_shape = scouting_network(10, 1)  # 22 inputs, but the PSE below has 3 rooms
    with pytest.raises(PolicyError) as reference:
        run_mission(7, 9, [Greedy(), wrong_shape], rng=mission_generators(2, 1)[0], pse_rooms=3)
    with pytest.raises(PolicyError, match=r"^mission 0: agent 3 at step 1: its policy failed: x=") as twin:
        run_mission_batched(7, 9, [Greedy(), wrong_shape], mission_generators(2, 2), pse_rooms=3)
    assert str(twin.value) == f"mission 0: {reference.value}"


def test_run_mission_batched_reports_an_invalid_action():
    class Outside:
        def act(self, model, location, belief, agent, n_agents):
            return model.n_actions

    with pytest.raises(PolicyError, match=r"^mission 0: agent 0 at step 1: action 4 outside 0..3$"):
        run_mission_batched(3, 2, [Outside()], mission_generators(0, 2))


@pytest.mark.parametrize(
    ("rngs", "options", "pattern"),
    [
        ([np.random.default_rng(0), 3], {}, r"rngs\[1\]=3: must be a numpy.random.Generator"),
        ("seed", {}, r"rngs='seed': must be a sequence of numpy.random.Generator"),
        ([], {"rng": np.random.default_rng(0)}, r"rng=Generator.*: is not an option of run_mission_batched"),
        ([], {"replay": (0, [])}, r"replay=\(0, \[\]\): is not an option of run_mission_batched"),
    ],
)
def test_run_mission_batched_rejects(rngs, options, pattern):
    with pytest.raises(TypeError, match=pattern):
        run_mission_batched(10, 3, [Greedy()], rngs, **options)


def test_run_mission_batched_checks_the_scenario_like_the_reference():
    with pytest.raises(ValueError, match=r"n_agents=0: must be >= 1"):
        run_mission_batched(10, 0, [Greedy()], [])
    with pytest.raises(ValueError, match=r"consensus='vote': must be one of"):
        run_mission_batched(10, 3, [Greedy()], [], consensus="vote")


@pytest.mark.parametrize(
    ("n_rooms", "n_agents", "team", "options"),
    [
        (0, 3, [Greedy()], {}),
        (10, True, [Greedy()], {}),
        (10, 3, [Greedy()], {"pse_rooms": 0}),
        (10, 3, [Greedy()], {"l": 0}),
        (10, 3, [Greedy()], {"max_steps": 0}),
        (10, 3, [Greedy()], {"reading": "vote"}),
        (10, 3, [Greedy()], {"consensus": "vote"}),
        (30, 2, [Greedy()], {}),
        (10, 3, [], {}),
        (10, 3, "ab", {}),
        (10, 3, [3], {}),
    ],
)
def test_run_mission_batched_rejects_a_scenario_as_the_reference_does(n_rooms, n_agents, team, options):
    with pytest.raises((TypeError, ValueError)) as reference:
        run_mission(n_rooms, n_agents, team, rng=np.random.default_rng(0), **options)
    with pytest.raises(type(reference.value)) as twin:
        run_mission_batched(n_rooms, n_agents, team, [np.random.default_rng(0)], **options)
    assert str(twin.value) == str(reference.value)


def test_run_mission_batched_rejects_an_unknown_option():
    with pytest.raises(TypeError, match=r"speed=2: is not a mission option \(they are pse_rooms, "):
        run_mission_batched(10, 3, [Greedy()], [], speed=2)
    with pytest.raises(ValueError, match=r"message_loss=0.5: must be 0 in the twin"):
        run_mission_batched(10, 3, [Greedy()], [], message_loss=0.5)  # a Mission option the twin does not run


def test_run_mission_batched_equal_with_the_shipped_weights():
    """The trained 10L×3A team extended to 25 rooms × 8 agents, and the dedicated 25L×8A team."""
    policies = load_policies()
    for label, pse in [("10Lx3A", 10), ("25Lx8A", 25)]:
        team = [QPolicy(network, pse) for network in policies[label].networks]
        expected = [run_mission(25, 8, team, rng=g, pse_rooms=pse) for g in mission_generators(3, 10)]
        assert run_mission_batched(25, 8, team, mission_generators(3, 10), pse_rooms=pse) == expected


@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 40))
def test_forward_rows_is_bitwise_the_single_forward(seed, rows):
    rng = np.random.default_rng(seed)
    network = QNetwork.init(22, 11, (64, 64), rng=rng)
    x = rng.random((rows, 22))
    stacked = np.stack([network.forward(row) for row in x])
    assert forward_rows(network, x).tobytes() == stacked.tobytes()
