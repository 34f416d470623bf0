"""Tests of the model-level readings (A-180 …): each changes what it should and nothing else."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.completion import coordination_applies, fixed_outcome
from refimpl.consensus import novelty_biased_consensus
from refimpl.firesearch import END, FireSearch
from refimpl.firesearch20 import tour_row_20
from refimpl.readings import PROFILES, READINGS, check_reading, model_readings, profile
from refimpl.success import claim

FAST = settings(max_examples=60, deadline=None)


@st.composite
def beliefs(draw, n_rooms: int = 10):
    weights = draw(st.lists(st.integers(0, 30), min_size=n_rooms + 1, max_size=n_rooms + 1))
    if sum(weights) == 0:
        weights[0] = 1
    return np.array(weights, dtype=float) / sum(weights)


# --- the table and the profiles ------------------------------------------------------------------


def test_every_reading_has_a_paper_and_a_companion_value():
    for reading in READINGS:
        assert reading.paper == reading.values[0]
        assert reading.companion in reading.values
        assert len(set(reading.values)) == len(reading.values) >= 2
        assert reading.register.startswith("A-")
    assert PROFILES["paper"] == {r.name: r.values[0] for r in READINGS}
    assert all(PROFILES["companion"][r.name] != r.paper for r in READINGS)


def test_profile_overrides_and_rejections():
    assert profile("paper", {"drift": "per-room"})["drift"] == "per-room"
    assert profile("companion")["reading"] == "half"
    with pytest.raises(ValueError, match="profile"):
        profile("authors")
    with pytest.raises(ValueError, match="reading name"):
        check_reading("no_such", "x")
    with pytest.raises(ValueError, match="drift"):
        check_reading("drift", "sideways")


def test_model_readings_are_firesearch_fields():
    chosen = model_readings(PROFILES["companion"])
    assert FireSearch(10, **chosen).readings == chosen
    with pytest.raises(ValueError, match="rank_ties"):
        FireSearch(10, rank_ties="loose")


# --- drift (A-183) -------------------------------------------------------------------------------


def test_per_room_drift_is_the_companion_table():
    t = FireSearch(20, drift="per-room").transition_matrix()
    assert t[0, 0] == 0.7 and np.all(t[0, 1:] == 0.03)
    assert t[0].sum() == pytest.approx(1.3)  # the 20-room u row sums to 1.3: the filter normalises
    assert t[3, 3] == 1 - 1e-9 and t[3, 0] == 1e-9
    model = FireSearch(10, drift="per-room")
    b = model.initial_belief()
    assert np.allclose(model.predict(b), b @ model.transition_matrix(), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="A-183"):
        model.to_pomdp()


@FAST
@given(beliefs(), st.integers(1, 10), st.integers(0, 3))
def test_per_room_drift_changes_the_update_by_little_at_ten_rooms(b, action, observation):
    paper, companion = FireSearch(10), FireSearch(10, drift="per-room")
    assert (
        np.max(
            np.abs(
                paper.belief_update(b, action, observation) - companion.belief_update(b, action, observation)
            )
        )
        < 1e-7
    )
    assert np.array_equal(paper.belief_update(b, END, 3), companion.belief_update(b, END, 3))


def test_per_room_drift_differs_from_the_fractions_away_from_ten_rooms():
    b = FireSearch(20).initial_belief()
    assert not np.allclose(
        FireSearch(20).belief_update(b, 1, 2), FireSearch(20, drift="per-room").belief_update(b, 1, 2)
    )


# --- rank ties (A-184) ---------------------------------------------------------------------------


def test_chained_ranks_join_a_room_close_to_its_predecessor():
    b = np.array([0.1, 0.3, 0.29995, 0.29988, 0.00017])
    b = b / b.sum()
    assert FireSearch(4).room_ranks(b).tolist() == [1, 1, 2, 3]
    assert FireSearch(4, rank_ties="chained").room_ranks(b).tolist() == [1, 1, 1, 2]


@FAST
@given(beliefs())
def test_chained_and_anchored_agree_without_near_ties(b):
    # integer weights over a total <= 330: distinct values differ by more than 1e-4, so only exact ties join
    assert np.array_equal(FireSearch(10).room_ranks(b), FireSearch(10, rank_ties="chained").room_ranks(b))


# --- home tours and the end tour term (A-182) ------------------------------------------------


def test_companion_home_rows_are_the_pomdpx_tables_and_nothing_else_changes():
    paper, companion = FireSearch(10), FireSearch(10, home_tours="companion")
    expected = {0: {1: 6, 2: 3, 3: 2, 4: 1}, 1: {10: 6, 9: 3, 8: 2, 7: 1}, 2: {4: 6, 5: 3, 6: 2, 7: 1}}
    for agent, scores in expected.items():
        row = companion.tour_row(companion.home, agent, 3)
        assert {k + 1: int(v) for k, v in enumerate(row) if v} == scores
        assert np.array_equal(paper.tour_table(agent, 3)[:-1], companion.tour_table(agent, 3)[:-1])
    assert np.array_equal(
        FireSearch(8).tour_table(1, 3), FireSearch(8, home_tours="companion").tour_table(1, 3)
    )


@FAST
@given(beliefs(), st.integers(0, 10), st.integers(0, 2))
def test_end_tour_term_changes_only_end_while_u_leads(b, location, agent):
    paper, added = FireSearch(10), FireSearch(10, end_tour="added")
    r0, r1 = paper.reward(b, location, agent, 3), added.reward(b, location, agent, 3)
    assert np.array_equal(r0[1:], r1[1:])
    if paper.u_leads(b):
        assert r1[END] == (-1500.0 if location == paper.home else -510.0)
    else:
        assert r1[END] == r0[END]


# --- BM ties (A-185) -----------------------------------------------------------------------------


def test_bm_ties_last_picks_the_last_maximal_action():
    b = FireSearch(10).initial_belief()  # u leads, all rooms tie: the tour decides
    lowest, last = FireSearch(10), FireSearch(10, bm_ties="last")
    rewards = lowest.reward(b, 4, 0, 3)
    top = np.flatnonzero(rewards == rewards.max())
    assert lowest.greedy_action(b, 4, 0, 3) == top[0] and last.greedy_action(b, 4, 0, 3) == top[-1]
    b2 = np.array([0.1, 0.5, 0.2, 0.2])  # room 1 alone at the top: one maximal action
    assert FireSearch(3).greedy_action(b2, 3, 0, 1) == FireSearch(3, bm_ties="last").greedy_action(
        b2, 3, 0, 1
    )
    tie = np.array([0.0, 0.5, 0.5])  # rooms 1 and 2 tie at rank 1: end (sure case, c = 1) vs rooms
    assert FireSearch(2, bm_ties="last").greedy_action(tie, 2, 0, 1) == 2
    assert FireSearch(2).greedy_action(tie, 2, 0, 1) == 1


# --- the 20-room model (A-186) ---------------------------------------------------------------------


def test_twenty_room_model_applies_only_at_twenty_rooms():
    b = FireSearch(18).initial_belief()
    assert np.array_equal(
        FireSearch(18).reward(b, 18, 1, 5), FireSearch(18, model_20="companion").reward(b, 18, 1, 5)
    )
    model = FireSearch(20, model_20="companion")
    r = model.reward(FireSearch(20).initial_belief(), 20, 0, 6)
    assert r[END] == -10.0  # u leads: tour and own room only, end -10
    assert r[1:5].tolist() == [60.0, 30.0, 20.0, 10.0] and r[5] == -10.0
    sure = np.zeros(21)
    sure[[0, 3, 7]] = [0.05, 0.8, 0.15]
    assert model.reward(sure / sure.sum(), 0, 0, 6)[END] == 300.0


def test_twenty_room_tours_from_rooms_are_cyclic_and_home_keeps_the_source_offsets():
    assert tour_row_20(19, 0)[:4].tolist() == [6, 3, 2, 1]
    assert tour_row_20(0, 1)[16:].tolist() == [1, 2, 3, 6]
    home_backward = tour_row_20(20, 1)
    assert {k + 1 for k in np.flatnonzero(home_backward == 6)} == {10, 18}


# --- NB with every agent on one component (A-189) --------------------------------------------------


@FAST
@given(st.integers(2, 4), st.data())
def test_all_on_one_changes_only_a_component_every_agent_stands_on(n, data):
    rows = [data.draw(beliefs(4)) for _ in range(n)]
    stacked = np.array(rows)
    same = np.full(n, 2)
    mean, scaled = (novelty_biased_consensus(stacked, same, all_on_one=v) for v in ("mean", "scaled"))
    raw = stacked.mean(axis=0)
    raw_scaled = raw.copy()
    raw_scaled[2] *= 0.8
    assert np.allclose(scaled, raw_scaled / raw_scaled.sum())
    assert np.allclose(mean, raw / raw.sum())
    spread = np.arange(n) % 4  # never all on one component when n >= 2
    a = novelty_biased_consensus(stacked, spread)
    assert np.array_equal(a, novelty_biased_consensus(stacked, spread, all_on_one="scaled"))


# --- eq. (12): where it applies and outcomes fixed at the start (A-191, A-192) ---------------------------


def test_coordination_and_fixed_outcomes():
    assert coordination_applies(1) and coordination_applies(2, "uncoordinated")
    assert not coordination_applies(1, "uncoordinated")
    reason = fixed_outcome([2, 1], 2)
    assert "N_w(0) = 1 < l = 2" in reason and "'example'" in reason and "at least 4 agents" in reason
    assert fixed_outcome([2, 1], 2, reading="example") is None
    assert fixed_outcome([2, 1], 2, reading="half") is None
    assert fixed_outcome([2, 1], 1) is None
    assert fixed_outcome([3], 4) is not None and fixed_outcome([3], 4, single="uncoordinated") is None


# --- success rules (A-187) -----------------------------------------------------------------------


def _claims(rule, beliefs_, subenv, local, sizes, fire):
    models = [FireSearch(n) for n in sizes]
    starts = np.cumsum([0, *sizes[:-1]]).tolist()
    return claim(rule, models, starts, subenv, local, [np.array(b) for b in beliefs_], fire)


def test_success_rules_on_one_environment():
    agree = [[0.1, 0.8, 0.1], [0.2, 0.7, 0.1], [0.4, 0.5, 0.1]]
    split = [[0.1, 0.8, 0.1], [0.2, 0.1, 0.7], [0.6, 0.3, 0.1]]
    u_only = [[0.6, 0.3, 0.1]] * 3
    args = ([0, 0, 0], [0, 1, 2], [2])
    assert _claims("confident", agree, *args, 0) == (0, 0)
    assert _claims("unanimous", agree, *args, 0) == (None, 0)
    assert _claims("unanimous", split, *args, 0) == (None, None)
    assert _claims("confident", split, *args, 0) == (0, 0)
    u_and_room = [[0.1, 0.8, 0.1], [0.6, 0.3, 0.1], [0.1, 0.8, 0.1]]
    assert _claims("unanimous", u_and_room, *args, 0) == (None, None)
    assert _claims("unanimous-u", u_and_room, *args, 0) == (None, 0)
    assert _claims("unanimous-u", u_only, *args, 1) == (None, 1)  # the source's slip: all-u counts as right
    assert _claims("confident", u_only, *args, 1) == (None, None)


def test_scaled_rule_divides_u_ratios_and_breaks_ties_by_subenvironment():
    # agent 0 (sub-env 0) is u-led with ratio 8 -> 0.8; agent 1 (sub-env 1) names room 1 with ratio 2
    b = [[0.8, 0.1, 0.1], [0.25, 0.5, 0.25], [0.5, 0.25, 0.25], [0.6, 0.2, 0.2]]
    subenv, local = [0, 1, 0, 1], [0, 0, 1, 1]
    assert _claims("scaled", b, subenv, local, [2, 2], 2) == (1, 2)
    assert _claims("confident", b, subenv, local, [2, 2], 2) == (1, 2)
    tie = [[0.25, 0.5, 0.25], [0.25, 0.5, 0.25], [0.5, 0.25, 0.25], [0.5, 0.25, 0.25]]
    assert _claims("scaled", tie, subenv, local, [2, 2], 0) == (0, 0)
    assert _claims("by-script", tie, subenv, local, [2, 2], 0) == (0, 0)
    assert _claims("by-script", [[0.1, 0.8, 0.1]] * 2, [0, 0], [0, 1], [2], 0) == (None, 0)
