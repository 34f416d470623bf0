"""Tests of refimpl.firesearch: the fire-search model of §IV and the reward of [1]."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.firesearch import END, FireSearch
from refimpl.firesearch_values import (
    DETECTION,
    END_OBSERVATION,
    LOW_CONFIDENCE,
    NEARLY_SURE,
    NO_FIRE,
    SEARCH,
    SURE,
    U_LEADS,
    UNKNOWN,
)
from refimpl.pomdp import belief_update, is_absolute

FAST = settings(max_examples=60, deadline=None)


@st.composite
def models_and_beliefs(draw, max_rooms: int = 12):
    """A model of 1 … max_rooms rooms and a belief on its simplex (zeros and ties included)."""
    model = FireSearch(draw(st.integers(1, max_rooms)))
    weights = draw(st.lists(st.integers(0, 20), min_size=model.n_states, max_size=model.n_states))
    if sum(weights) == 0:
        weights[0] = 1
    return model, np.array(weights, dtype=float) / sum(weights)


def _naive_ranks(rooms: list[float], k: int = 3, tolerance: float = 1e-4) -> list[int]:
    """Loop version of the A-034 rank rule: dense ranks, each rank anchored at its first value."""
    order = sorted(range(len(rooms)), key=lambda i: -rooms[i])
    ranks = [0] * len(rooms)
    rank, first = 1, rooms[order[0]]
    for i in order:
        if first - rooms[i] > tolerance:
            rank, first = rank + 1, rooms[i]
        if rank > k:
            break
        ranks[i] = rank
    return ranks


# --- construction -----------------------------------------------------------------------------


def test_sizes():
    model = FireSearch(10)
    assert (model.n_states, model.n_actions, model.home) == (11, 11, 10)


@pytest.mark.parametrize("bad", [0, -3])
def test_n_rooms_must_be_positive(bad):
    with pytest.raises(ValueError, match=rf"n_rooms={bad}: must be >= 1"):
        FireSearch(bad)


@pytest.mark.parametrize("bad", [2.0, True, "3", None])
def test_n_rooms_must_be_an_integer(bad):
    with pytest.raises(TypeError, match=r"n_rooms=.*: must be an integer"):
        FireSearch(bad)


def test_n_rooms_numpy_integer_becomes_int():
    assert type(FireSearch(np.int64(4)).n_rooms) is int


# --- initial belief, prediction, filter ----------------------------------------------------------


def test_initial_belief_at_ten_rooms():
    # u = 0.5 and the other 0.5 shared by 10 rooms: 0.05 each (note).
    np.testing.assert_allclose(FireSearch(10).initial_belief(), [0.5] + [0.05] * 10, rtol=0, atol=1e-15)


@given(st.integers(1, 200))
@FAST
def test_initial_belief_keeps_fractions(n_rooms):
    belief = FireSearch(n_rooms).initial_belief()
    assert belief[0] == 0.5
    np.testing.assert_allclose(belief[1:], 0.5 / n_rooms)
    assert abs(belief.sum() - 1.0) < 1e-12


def test_transition_matrix_at_ten_rooms():
    matrix = FireSearch(10).transition_matrix()
    assert matrix[0, 0] == 0.7
    np.testing.assert_allclose(matrix[0, 1:], 0.03)
    np.testing.assert_array_equal(matrix[1:], np.eye(11)[1:])


@given(st.integers(1, 40))
@FAST
def test_transition_rows_sum_to_one(n_rooms):
    np.testing.assert_allclose(FireSearch(n_rooms).transition_matrix().sum(axis=1), 1.0)


@given(models_and_beliefs())
@FAST
def test_predict_equals_matrix_product(case):
    model, belief = case
    np.testing.assert_allclose(model.predict(belief), belief @ model.transition_matrix(), rtol=0, atol=1e-15)


def test_one_update_at_ten_rooms():
    model = FireSearch(10)
    # Prediction from (0.5, 0.05 × 10): u = 0.7·0.5 = 0.35; each room 0.05 + 0.03·0.5 = 0.065.
    np.testing.assert_allclose(model.predict(model.initial_belief()), [0.35] + [0.065] * 10)
    # Scout room 0 (action 1) and see video: likelihood 0.45 for room 0, 0.045 for u and the rest.
    # Joint: u 0.35·0.045 = 63/4000, room 0 0.065·0.45 = 117/4000, others 0.065·0.045 = 11.7/4000;
    # total 285.3/4000, so the posterior is (70, 130, 13 × 9) / 317.
    posterior = model.belief_update(model.initial_belief(), 1, 0)
    np.testing.assert_allclose(posterior, np.array([70, 130] + [13] * 9) / 317, rtol=1e-13)


def test_update_after_none_lowers_the_scouted_room():
    model = FireSearch(10)
    # Joint after "none" at room 0: u 0.35·0.9, room 0 0.065·0.09, others 0.065·0.9.
    joint = np.array([0.35 * 0.9, 0.065 * 0.09] + [0.065 * 0.9] * 9)
    np.testing.assert_allclose(
        model.belief_update(model.initial_belief(), 1, 2), joint / joint.sum(), rtol=1e-13
    )


def test_end_leaves_the_belief_unchanged():
    model = FireSearch(4)
    belief = np.array([0.1, 0.2, 0.3, 0.4, 0.0])
    np.testing.assert_allclose(model.belief_update(belief, END, UNKNOWN), belief, rtol=0, atol=1e-15)


@pytest.mark.parametrize("observation", [0, 1, 2])
def test_end_with_a_reading_has_probability_zero(observation):
    model = FireSearch(4)
    with pytest.raises(ValueError, match=rf"observation={observation}: has probability 0 after action=0"):
        model.belief_update(model.initial_belief(), END, observation)


@given(models_and_beliefs(), st.data())
@FAST
def test_belief_update_agrees_with_tabular_pomdp(case, data):
    model, belief = case
    action = data.draw(st.integers(0, model.n_rooms), label="action")
    observation = data.draw(st.integers(0, UNKNOWN), label="observation")
    pomdp = model.to_pomdp()
    if action == END and observation != UNKNOWN:
        for update in (model.belief_update, lambda b, a, o: belief_update(b, a, o, pomdp)):
            with pytest.raises(ValueError, match="has probability 0"):
                update(belief, action, observation)
        return
    np.testing.assert_allclose(
        model.belief_update(belief, action, observation),
        belief_update(belief, action, observation, pomdp),
        rtol=1e-12,
        atol=1e-15,
    )


def test_to_pomdp_layout():
    pomdp = FireSearch(3).to_pomdp()
    assert pomdp.states == ("u", "f1", "f2", "f3")
    assert pomdp.actions == ("end", "scout_1", "scout_2", "scout_3")
    assert pomdp.observations == ("video", "thermal", "none", "unknown")
    assert pomdp.R is None
    np.testing.assert_array_equal(pomdp.T[END], np.eye(4))
    np.testing.assert_allclose(pomdp.T[2, 0], [0.7, 0.1, 0.1, 0.1])
    np.testing.assert_array_equal(pomdp.O[2, 2], DETECTION)
    np.testing.assert_array_equal(pomdp.O[2, 1], NO_FIRE)
    np.testing.assert_array_equal(pomdp.O[END, 3], END_OBSERVATION)
    # the fire variable's row depends on s, so the tabular model is not absolute.
    assert not is_absolute(pomdp)


@given(models_and_beliefs(max_rooms=30), st.lists(st.tuples(st.integers(0), st.integers(0, 3))))
@FAST
def test_updates_stay_on_the_simplex(case, steps):
    model, belief = case
    for seed, observation in steps:
        belief = model.belief_update(belief, 1 + seed % model.n_rooms, observation)
        assert np.all(belief >= 0)
        assert abs(belief.sum() - 1.0) < 1e-12


# --- observations --------------------------------------------------------------------------------


@given(st.integers(1, 15), st.data())
@FAST
def test_observation_probabilities_sum_to_one(n_rooms, data):
    model = FireSearch(n_rooms)
    state = data.draw(st.integers(0, n_rooms))
    action = data.draw(st.integers(0, n_rooms))
    probabilities = model.observation_probabilities(state, action)
    assert probabilities.shape == (4,)
    assert probabilities.sum() == 1.0


def test_observation_probabilities_values():
    model = FireSearch(10)
    np.testing.assert_array_equal(model.observation_probabilities(3, 3), DETECTION)
    np.testing.assert_array_equal(model.observation_probabilities(3, 4), NO_FIRE)
    np.testing.assert_array_equal(model.observation_probabilities(0, 4), NO_FIRE)
    np.testing.assert_array_equal(model.observation_probabilities(3, END), END_OBSERVATION)


@pytest.mark.parametrize("table", [DETECTION, NO_FIRE, END_OBSERVATION])
def test_cumulative_probabilities_end_exactly_at_one(table):
    # Makes every u in [0, 1) land on a valid observation index.
    assert np.cumsum(table)[-1] == 1.0


@pytest.mark.parametrize(("state", "action"), [(2, 2), (0, 2), (1, 2)])
def test_sampling_at_interval_edges(state, action):
    # Interval i is [cum[i-1], cum[i]): just below an edge gives i, the edge itself i + 1.
    model = FireSearch(5)
    edges = np.cumsum(model.observation_probabilities(state, action))
    assert model.sample_observation(state, action, 0.0) == 0
    for index, edge in enumerate(edges[:-1]):
        assert model.sample_observation(state, action, np.nextafter(edge, 0.0)) == index
        assert model.sample_observation(state, action, edge) == index + 1
    assert model.sample_observation(state, action, np.nextafter(1.0, 0.0)) == UNKNOWN


@pytest.mark.parametrize("u", [0.0, 0.5, np.nextafter(1.0, 0.0)])
def test_sampling_after_end_is_unknown(u):
    # Zero-probability observations have empty intervals and are never drawn.
    assert FireSearch(5).sample_observation(2, END, u) == UNKNOWN


def test_sampling_fire_room_intervals():
    # Fire in the scouted room: [0, .45) video, [.45, .9) thermal, [.9, .99) none, [.99, 1) unknown.
    model = FireSearch(5)
    draws = [0.0, 0.4499, 0.45, 0.8999, 0.9, 0.9899, 0.99, 0.9999]
    assert [model.sample_observation(1, 1, u) for u in draws] == [0, 0, 1, 1, 2, 2, 3, 3]


@pytest.mark.parametrize("bad", [1.0, -0.1, 2])
def test_sample_observation_u_range(bad):
    with pytest.raises(ValueError, match=rf"u={bad!r}: must lie in \[0, 1\)"):
        FireSearch(3).sample_observation(0, 1, bad)


def test_sample_observation_u_finite_and_real():
    with pytest.raises(ValueError, match=r"u=nan: must contain only finite numbers"):
        FireSearch(3).sample_observation(0, 1, float("nan"))
    with pytest.raises(TypeError, match=r"u='0.5': must be an array of real numbers"):
        FireSearch(3).sample_observation(0, 1, "0.5")
    with pytest.raises(ValueError, match=r"u=.*: must be 0-dimensional"):
        FireSearch(3).sample_observation(0, 1, [0.5])


# --- policy input ----------------------------------------------------------------------------------


def test_input_vector_layout():
    model = FireSearch(10)
    belief = model.initial_belief()
    vector = model.input_vector(model.home, belief)
    assert vector.shape == (22,)
    np.testing.assert_array_equal(vector[:11], np.eye(11)[10])
    np.testing.assert_array_equal(vector[11:], belief)
    np.testing.assert_array_equal(model.input_vector(3, belief)[:11], np.eye(11)[3])


def test_input_vector_padding():
    model = FireSearch(5)
    belief = np.array([0.5, 0.1, 0.1, 0.1, 0.1, 0.1])
    at_home = model.input_vector(model.home, belief, size=10)
    assert at_home.shape == (22,)
    np.testing.assert_array_equal(at_home[:11], np.eye(11)[10])  # home keeps slot `size`
    np.testing.assert_array_equal(at_home[11:17], belief)
    np.testing.assert_array_equal(at_home[17:], 0.0)  # absent rooms 5 … 9
    np.testing.assert_array_equal(model.input_vector(4, belief, size=10)[:11], np.eye(11)[4])


def test_input_vector_size_too_small():
    model = FireSearch(5)
    with pytest.raises(ValueError, match=r"size=4: must be >= 5"):
        model.input_vector(0, model.initial_belief(), size=4)


# --- tour table -------------------------------------------------------------------------------------


def test_tour_table_ten_rooms_agents_0_1_2():
    model = FireSearch(10)
    first, second, third = (model.tour_table(agent, 3) for agent in range(3))
    assert first.shape == (11, 10)
    for room in range(10):
        # note: agent 0 from room k scores k+1 … k+4 as 6, 3, 2, 1; agent 1 tours the other way.
        expected_first = np.zeros(10, dtype=int)
        expected_second = np.zeros(10, dtype=int)
        for step, score in zip(range(1, 5), (6, 3, 2, 1), strict=True):
            expected_first[(room + step) % 10] = score
            expected_second[(room - step) % 10] = score
        np.testing.assert_array_equal(first[room], expected_first)
        np.testing.assert_array_equal(second[room], expected_second)
    np.testing.assert_array_equal(third[:10], first[:10])  # even agents tour like agent 0
    np.testing.assert_array_equal(first[10], [6, 3, 2, 1, 0, 0, 0, 0, 0, 0])  # start 0
    np.testing.assert_array_equal(second[10], [1, 2, 3, 6, 0, 0, 0, 0, 0, 0])  # start 10 // 3 = 3
    np.testing.assert_array_equal(third[10], [0, 0, 0, 0, 0, 0, 6, 3, 2, 1])  # start 20 // 3 = 6


@pytest.mark.parametrize(
    ("n_rooms", "agent", "expected"),
    [
        (1, 0, [[0], [6]]),
        (1, 1, [[0], [6]]),
        (2, 0, [[0, 6], [6, 0], [6, 3]]),
        (2, 1, [[0, 6], [6, 0], [3, 6]]),
        (3, 0, [[0, 6, 3], [3, 0, 6], [6, 3, 0], [6, 3, 2]]),
        (3, 1, [[0, 3, 6], [6, 0, 3], [3, 6, 0], [3, 6, 2]]),
        (
            5,
            0,
            [
                [0, 6, 3, 2, 1],
                [1, 0, 6, 3, 2],
                [2, 1, 0, 6, 3],
                [3, 2, 1, 0, 6],
                [6, 3, 2, 1, 0],
                [6, 3, 2, 1, 0],  # home: start 0
            ],
        ),
        (
            5,
            1,
            [
                [0, 1, 2, 3, 6],
                [6, 0, 1, 2, 3],
                [3, 6, 0, 1, 2],
                [2, 3, 6, 0, 1],
                [1, 2, 3, 6, 0],
                [2, 3, 6, 0, 1],  # home: start 5 // 2 = 2, downwards
            ],
        ),
    ],
)
def test_tour_table_small_rooms_two_agents(n_rooms, agent, expected):
    # Collisions keep the higher score (Δ = 2: room k+3 = k+1 keeps 6); the own room scores 0.
    np.testing.assert_array_equal(FireSearch(n_rooms).tour_table(agent, 2), expected)


@pytest.mark.parametrize(
    ("agent", "n_agents", "message"),
    [(3, 3, "agent=3: must be <= 2"), (-1, 3, "agent=-1: must be >= 0"), (0, 0, "n_agents=0: must be >= 1")],
)
def test_tour_team_validation(agent, n_agents, message):
    with pytest.raises(ValueError, match=message):
        FireSearch(4).tour_table(agent, n_agents)


# --- ranks and cases ------------------------------------------------------------------------------


def test_ranks_are_dense():
    model = FireSearch(5)
    ranks = model.room_ranks([0.0, 0.4, 0.4, 0.1, 0.05, 0.05])
    np.testing.assert_array_equal(ranks, [1, 1, 2, 3, 3])


def test_ranks_anchor_on_the_first_value():
    # Neighbours are 6e-5 apart, but 0.3 - 0.29988 = 1.2e-4 > 1e-4 opens rank 2 (not chained).
    model = FireSearch(4)
    belief = [0.1, 0.3, 0.29994, 0.29988, 0.00018]
    np.testing.assert_array_equal(model.room_ranks(belief), [1, 1, 2, 3])


def test_ranks_tolerance_is_inclusive():
    # 1e-4 − 0 is exactly 1e-4, which is not *more* than 1e-4 below: the same rank.
    np.testing.assert_array_equal(FireSearch(3).room_ranks([0.9999, 1e-4, 0.0, 0.0]), [1, 1, 1])
    np.testing.assert_array_equal(FireSearch(2).room_ranks([0.99989, 1.1e-4, 0.0]), [1, 2])


def test_ranks_ignore_u_and_stop_after_three():
    model = FireSearch(6)
    belief = [0.4, 0.2, 0.15, 0.1, 0.08, 0.05, 0.02]
    np.testing.assert_array_equal(model.room_ranks(belief), [1, 2, 3, 0, 0, 0])


@given(models_and_beliefs(max_rooms=15))
@FAST
def test_ranks_match_loop_version(case):
    model, belief = case
    assert model.room_ranks(belief).tolist() == _naive_ranks(belief[1:].tolist())


def test_case_u_leads_includes_ties_with_rooms():
    model = FireSearch(3)
    tie = [0.4, 0.4, 0.2, 0.0]
    assert model.u_leads(tie)
    assert model.reward_case(tie) is U_LEADS
    assert not model.u_leads([0.39, 0.4, 0.21, 0.0])


def test_case_thresholds():
    model = FireSearch(5)
    c_2001 = [0.0, 0.50025, 0.25, 0.1, 0.1, 0.04975]
    assert 0.50025 / 0.25 == 2.001 < LOW_CONFIDENCE  # 0.667 * 3 is 2.0010000000000003
    assert model.reward_case(c_2001) is SEARCH
    assert model.reward_case([0.0, 0.5003, 0.25, 0.1, 0.1, 0.0497]) is NEARLY_SURE
    assert model.reward_case([0.0, 0.74, 0.25, 0.01, 0.0, 0.0]) is NEARLY_SURE
    assert model.reward_case([0.0, 0.75, 0.25, 0.0, 0.0, 0.0]) is SURE  # c = 3 exactly
    assert model.reward_case([0.1, 0.4, 0.4, 0.1, 0.0, 0.0]) is SEARCH  # equal top entries: c = 1
    assert model.reward_case([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]) is SURE  # second largest 0: c = inf


# --- reward ----------------------------------------------------------------------------------------


def test_reward_u_leads_at_home():
    model = FireSearch(5)
    belief = [0.4, 0.3, 0.1, 0.1, 0.05, 0.05]  # room ranks 1, 2, 2, 3, 3
    # Rank values 20, 15, 15, 10, 10; agent 0 of 2 from home tours rooms 0 … 3 as 6, 3, 2, 1:
    # +60, +30, +20, +10, and room 4 (score 0) −10. end −500.
    np.testing.assert_array_equal(model.reward(belief, model.home, 0, 2), [-500, 80, 45, 35, 20, 0])
    assert model.greedy_action(belief, model.home, 0, 2) == 1


def test_reward_u_leads_own_room_and_reverse_tour():
    model = FireSearch(5)
    belief = [0.4, 0.3, 0.1, 0.1, 0.05, 0.05]
    # Agent 1 of 2 in room 1 tours 0, 4, 3, 2 as 6, 3, 2, 1: terms 60, −10 (own), 10, 20, 30.
    # Room 1: 15 − 10 − 500 = −495.
    np.testing.assert_array_equal(model.reward(belief, 1, 1, 2), [-500, 80, -495, 25, 30, 40])


def test_reward_search_case():
    model = FireSearch(5)
    belief = [0.1, 0.4, 0.3, 0.1, 0.05, 0.05]  # c = 4/3; ranks 1, 2, 3, 0, 0; no tour term
    np.testing.assert_array_equal(model.reward(belief, 0, 0, 2), [-100, -300, 160, 120, -100, -100])
    assert model.greedy_action(belief, 0, 0, 2) == 2


def test_reward_nearly_sure_case():
    model = FireSearch(5)
    belief = [0.1, 0.5, 0.2, 0.1, 0.1, 0.0]  # c = 2.5; ranks 1, 2, 3, 3, 0
    np.testing.assert_array_equal(model.reward(belief, model.home, 1, 3), [100, 200, 160, 120, 120, -100])


def test_reward_sure_case():
    model = FireSearch(5)
    belief = [0.05, 0.8, 0.1, 0.05, 0.0, 0.0]  # c = 8; rank 3 (0.05) falls to "other"
    np.testing.assert_array_equal(model.reward(belief, 0, 0, 1), [200, -380, 100, -100, -100, -100])
    assert model.greedy_action(belief, 0, 0, 1) == END


def test_reward_initial_belief_ten_rooms_three_agents():
    model = FireSearch(10)
    belief = model.initial_belief()  # u leads; all rooms share rank 1 (+20)
    rewards = [model.reward(belief, model.home, agent, 3) for agent in range(3)]
    np.testing.assert_array_equal(rewards[0], [-500, 80, 50, 40, 30] + [10] * 6)
    assert [model.greedy_action(belief, model.home, a, 3) for a in range(3)] == [1, 4, 7]


def test_greedy_ties_go_to_the_lowest_action():
    model = FireSearch(3)
    belief = [0.1, 0.3, 0.3, 0.3]  # c = 1: every room 200
    assert model.greedy_action(belief, model.home, 0, 1) == 1
    assert model.greedy_action(belief, 0, 0, 1) == 2  # own room −500


@given(models_and_beliefs(), st.data())
@FAST
def test_greedy_is_first_maximum(case, data):
    model, belief = case
    location = data.draw(st.integers(0, model.home))
    n_agents = data.draw(st.integers(1, 6))
    agent = data.draw(st.integers(0, n_agents - 1))
    rewards = model.reward(belief, location, agent, n_agents)
    assert rewards.shape == (model.n_actions,)
    action = model.greedy_action(belief, location, agent, n_agents)
    assert rewards[action] == rewards.max()
    assert np.all(rewards[:action] < rewards.max())


def test_reward_large_environment():
    model = FireSearch(100_000)
    belief = model.initial_belief()
    rewards = model.reward(belief, 500, 1, 8)
    assert rewards.shape == (100_001,)
    assert model.greedy_action(belief, 500, 1, 8) == 500  # room 499 (tour score 6)


# --- confidence and claim ------------------------------------------------------------------------


def test_confidence_and_claim():
    model = FireSearch(4)
    assert model.confidence([0.1, 0.4, 0.3, 0.1, 0.1]) == pytest.approx(4 / 3)
    assert model.claimed_room([0.1, 0.4, 0.3, 0.1, 0.1]) == 0
    assert model.confidence([0.0, 0.0, 1.0, 0.0, 0.0]) == float("inf")
    assert model.claimed_room([0.0, 0.0, 1.0, 0.0, 0.0]) == 1
    assert model.confidence([0.2, 0.0, 0.4, 0.4, 0.0]) == 1.0
    assert model.claimed_room([0.2, 0.0, 0.4, 0.4, 0.0]) == 1  # ties: lowest room
    for u_led in ([0.5, 0.2, 0.1, 0.1, 0.1], [0.4, 0.4, 0.2, 0.0, 0.0]):
        assert model.confidence(u_led) == 0.0
        assert model.claimed_room(u_led) is None


# --- argument checks -------------------------------------------------------------------------------

GOOD = FireSearch(10).initial_belief()


@pytest.mark.parametrize(
    ("belief", "kind", "message"),
    [
        (
            FireSearch(9).initial_belief(),
            ValueError,
            r"belief=.*: must have length n_rooms \+ 1 = 11, got 10",
        ),
        (np.append(GOOD[:-1], np.nan), ValueError, r"belief=.*: must contain only finite numbers"),
        (np.r_[1.1, -0.1, GOOD[2:] * 0], ValueError, r"belief=.*: entries must be >= 0"),
        (GOOD * 2, ValueError, r"belief=.*: must sum to 1"),
        (np.full(11, 1.7e308), ValueError, r"belief=.*: must sum to 1 .*, sums to inf"),  # no warning
        ([[0.5, 0.5]], ValueError, r"belief=.*: must be 1-dimensional"),
        (["a"] * 11, TypeError, r"belief=.*: must be an array of real numbers"),
    ],
)
@pytest.mark.filterwarnings("error")
def test_belief_checks(belief, kind, message):
    model = FireSearch(10)
    calls = [
        lambda: model.predict(belief),
        lambda: model.belief_update(belief, 1, 0),
        lambda: model.input_vector(0, belief),
        lambda: model.room_ranks(belief),
        lambda: model.reward(belief, 0, 0, 1),
        lambda: model.greedy_action(belief, 0, 0, 1),
        lambda: model.confidence(belief),
        lambda: model.claimed_room(belief),
        lambda: model.u_leads(belief),
        lambda: model.reward_case(belief),
    ]
    for call in calls:
        with pytest.raises(kind, match="(?s)" + message):  # long reprs wrap
            call()


@pytest.mark.parametrize(
    ("call", "kind", "message"),
    [
        (lambda m: m.reward(GOOD, 11, 0, 1), ValueError, r"location=11: must be <= 10"),
        (lambda m: m.reward(GOOD, -1, 0, 1), ValueError, r"location=-1: must be >= 0"),
        (lambda m: m.input_vector(1.0, GOOD), TypeError, r"location=1.0: must be an integer"),
        (lambda m: m.reward(GOOD, 0, 2, 2), ValueError, r"agent=2: must be <= 1"),
        (lambda m: m.reward(GOOD, 0, 0, 0), ValueError, r"n_agents=0: must be >= 1"),
        (lambda m: m.greedy_action(GOOD, 0, 0.0, 1), TypeError, r"agent=0.0: must be an integer"),
        (lambda m: m.tour_row(12, 0, 1), ValueError, r"location=12: must be <= 10"),
        (lambda m: m.belief_update(GOOD, 11, 0), ValueError, r"action=11: must be <= 10"),
        (lambda m: m.belief_update(GOOD, 1, 4), ValueError, r"observation=4: must be <= 3"),
        (lambda m: m.belief_update(GOOD, 1, -1), ValueError, r"observation=-1: must be >= 0"),
        (lambda m: m.observation_probabilities(11, 1), ValueError, r"true_state=11: must be <= 10"),
        (lambda m: m.observation_probabilities(0, 12), ValueError, r"action=12: must be <= 10"),
        (lambda m: m.sample_observation(0, True, 0.5), TypeError, r"action=True: must be an integer"),
        (lambda m: m.input_vector(0, GOOD, size=2.5), TypeError, r"size=2.5: must be an integer"),
    ],
)
def test_index_checks(call, kind, message):
    with pytest.raises(kind, match=message):
        call(FireSearch(10))
