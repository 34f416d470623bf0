"""The mission-level readings (A-180 …): each changes what it should and nothing else; the twin refuses
the ones it does not run; a mission fixed before its first step is refused (A-192)."""

from __future__ import annotations

import numpy as np
import pytest

from refimpl.baselines import Greedy
from refimpl.evaluation import mission_generators, summarise
from refimpl.fast import run_mission_batched, twin_runs
from refimpl.mission import Mission, run_mission
from refimpl.options import MissionOptions
from refimpl.readings import PROFILES, READINGS
from tests.test_fast import scouting_network

SEEDS = range(12)


def _runs(n_rooms, n_agents, team, **options):
    return [run_mission(n_rooms, n_agents, team, rng=np.random.default_rng(s), **options) for s in SEEDS]


def _steps(record):
    return [(s.actions, s.observations) for s in record.trace]


def test_same_step_timing_changes_missions_only_from_their_first_end():
    team, options = [Greedy()], {"pse_rooms": 10, "reading": "half"}
    for a, b in zip(
        _runs(18, 5, team, **options), _runs(18, 5, team, timing="same-step", **options), strict=True
    ):
        first_end = next(k for k, s in enumerate(a.trace) if 0 in s.actions)
        assert _steps(a)[:first_end] == _steps(b)[:first_end]
        assert b.iterations <= a.iterations


def test_uncoordinated_single_environment_only_drops_the_coordinated_end():
    team = [scouting_network(10, 3)]
    paper, free = _runs(10, 3, team), _runs(10, 3, team, single="uncoordinated")
    assert any(a != b for a, b in zip(paper, free, strict=True))
    for a, b in zip(paper, free, strict=True):
        assert b.iterations >= a.iterations
    assert [r.trace for r in _runs(18, 5, team)] == [
        r.trace for r in _runs(18, 5, team, single="uncoordinated")
    ]


@pytest.mark.parametrize(("name", "value"), [("alignment", "shifted"), ("all_on_one", "scaled")])
def test_nb_readings_change_nothing_without_nb(name, value):
    team = [Greedy()]
    for consensus in ("none", "average"):
        a = _runs(10, 3, team, consensus=consensus)
        b = _runs(10, 3, team, consensus=consensus, **{name: value})
        assert [r.trace for r in a] == [r.trace for r in b]
    if name == "all_on_one":  # a team that always scouts room 1: every observer stands on one component
        team = [lambda x: np.r_[0.0, 1.0, np.zeros(9)]]
    assert [r.trace for r in _runs(10, 3, team)] != [r.trace for r in _runs(10, 3, team, **{name: value})]


def test_success_rule_changes_only_the_claim():
    team = [scouting_network(10, 3)]
    for value in ("unanimous", "unanimous-u", "scaled", "by-script"):
        for a, b in zip(_runs(18, 5, team), _runs(18, 5, team, success_rule=value), strict=True):
            assert a.trace == b.trace and a.fire_room == b.fire_room


def test_count_out_step_cap_matters_only_with_same_step_timing():
    team, options = [Greedy()], {"max_steps": 2, "pse_rooms": 10, "reading": "half"}
    a, b = _runs(18, 5, team, **options), _runs(18, 5, team, step_cap="count-out", **options)
    assert [r.trace for r in a] == [r.trace for r in b]
    c = _runs(18, 5, team, timing="same-step", **options)
    d = _runs(18, 5, team, timing="same-step", step_cap="count-out", **options)
    assert [r.trace for r in c] != [r.trace for r in d]


def test_fire_by_subenvironment_favours_the_small_block():
    fires = [
        Mission(25, 8, [Greedy()], pse_rooms=10, reading="half", fire="subenvironment", rng=g).fire_room
        for g in mission_generators(0, 600)
    ]
    assert np.mean(np.array(fires) >= 20) == pytest.approx(1 / 3, abs=0.06)  # 5 of 25 rooms, one of 3 blocks


def test_population_spread_changes_only_the_spread():
    team = [Greedy()]
    a, b = summarise(_runs(10, 3, team)), summarise(_runs(10, 3, team, spread="population"))
    assert a.iterations_mean == b.iterations_mean and a.successes == b.successes
    n = a.missions
    assert b.iterations_std == pytest.approx(a.iterations_std * np.sqrt((n - 1) / n))
    with pytest.raises(ValueError, match="spread"):
        summarise(_runs(10, 3, team)[:2] + _runs(10, 3, team, spread="population")[:2])


@pytest.mark.parametrize("name", ["rank_ties", "home_tours", "end_tour", "model_20", "bm_ties"])
def test_reward_readings_leave_a_learned_policy_alone(name):
    reading = next(r for r in READINGS if r.name == name)
    team = [scouting_network(10, 3)]
    a, b = _runs(20, 6, team), _runs(20, 6, team, **{name: reading.companion})
    assert [r.trace for r in a] == [r.trace for r in b]


def test_bm_sees_the_model_readings():
    for name in ("home_tours", "drift", "model_20"):
        value = PROFILES["companion"][name]
        rooms = 20 if name == "model_20" else 10
        a, b = (
            _runs(rooms, 3, [Greedy()], pse_rooms=rooms),
            _runs(rooms, 3, [Greedy()], pse_rooms=rooms, **{name: value}),
        )
        assert [r.trace for r in a] != [r.trace for r in b], name


def test_records_carry_the_changed_readings_and_replay():
    record = run_mission(10, 3, [Greedy()], rng=np.random.default_rng(3), **PROFILES["companion"])
    assert record.to_dict()["readings"]["drift"] == "per-room"
    assert "readings" not in run_mission(10, 3, [Greedy()], rng=np.random.default_rng(3)).to_dict()
    from refimpl.mission import replay_mission

    assert replay_mission(record, [Greedy()]) == record


def test_the_twin_refuses_a_reading_it_does_not_run(monkeypatch):
    monkeypatch.setattr("refimpl.fast.mission.TWIN_READINGS", {})  # as if the twin ran none beyond paper
    assert twin_runs(MissionOptions()) and not twin_runs(MissionOptions(drift="per-room"))
    with pytest.raises(ValueError, match=r"drift=.per-room.*twin"):
        run_mission_batched(10, 3, [Greedy()], mission_generators(0, 2), drift="per-room")


def test_a_fixed_outcome_is_refused_in_both_loops_unless_asked():
    team = [scouting_network(10, 3)]
    for run in (
        lambda **o: run_mission(15, 3, team, rng=np.random.default_rng(0), **o),
        lambda **o: run_mission_batched(15, 3, team, mission_generators(0, 2), **o),
    ):
        with pytest.raises(ValueError, match=r"N_w\(0\) = 1 < l = 2.*'example'.*at least 4 agents"):
            run()
        run(allow_fixed_outcome=True)
        run(reading="half")
        run(l=1)
