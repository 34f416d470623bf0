"""The mission-level readings (A-180 …): each changes what it should and nothing else; the twin refuses
the ones it does not run; a mission fixed before its first step is refused (A-192)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import refimpl.sensitivity.study as study_module
from refimpl.baselines import Greedy
from refimpl.evaluation import evaluate, mission_generators, summarise
from refimpl.experiments import table_one
from refimpl.fast import evaluate_batched, run_mission_batched, twin_can_run
from refimpl.mission import Mission, run_mission
from refimpl.options import MissionOptions
from refimpl.policies import PolicyError, QPolicy
from refimpl.policy_store import load_policies
from refimpl.readings import PROFILES, READINGS
from refimpl.readings import READINGS as SOURCE_READINGS
from refimpl.sensitivity import sensitivity
from tests.test_fast import scouting_network

CHANGED_VALUES = {
    r.name: r.values[1:] for r in SOURCE_READINGS if r.name != "reading"
}  # every reading value beyond the paper profile's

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


def test_the_twin_refuses_message_loss():
    """Message loss runs in the reference loop alone; every reading runs in the twin too
    (tests/test_twin_coverage.py)."""
    assert twin_can_run(MissionOptions(alignment="shifted"))
    assert not twin_can_run(MissionOptions(message_loss=0.2))
    with pytest.raises(ValueError, match=r"message_loss=0.2: must be 0 in the twin"):
        run_mission_batched(10, 3, [Greedy()], mission_generators(0, 2), message_loss=0.2)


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


# --- the twin runs every mission reading, bitwise (A-090) ---------------------------------------------------


@pytest.fixture(scope="module")
def teams():
    """name -> (team, Δ_S): BM over the whole building, the shipped 10Lx3A team extended, and the shipped
    dedicated 20Lx6A team."""
    policies = load_policies()
    return {
        "BM": ([Greedy()], None),
        "extended": ([QPolicy(n, 10) for n in policies["10Lx3A"].networks], 10),
        "20Lx6A": ([QPolicy(n, 20) for n in policies["20Lx6A"].networks], 20),
    }


def _outcome(record):
    """What a mission did, apart from the options it records."""
    return record.fire_room, record.claimant, record.claimed_room, record.trace


def _both_engines(n_rooms, n_agents, team, missions, **options):
    """The reference loop's records, after checking that the twin's equal them record for record."""
    reference = [
        run_mission(n_rooms, n_agents, team, rng=g, **options) for g in mission_generators(1, missions)
    ]
    assert (
        run_mission_batched(n_rooms, n_agents, team, mission_generators(1, missions), **options) == reference
    )
    return reference


CHANGING = [
    # (reading, value, rooms, agents, team, options, missions): a scenario where the reading changes missions
    ("timing", "same-step", 10, 3, "BM", {"consensus": "none"}, 12),  # η = 1, Greedy
    ("timing", "same-step", 18, 5, "BM", {"pse_rooms": 10}, 12),  # η = 2, Greedy
    ("timing", "same-step", 10, 3, "extended", {}, 12),  # η = 1, QPolicy
    ("timing", "same-step", 25, 8, "extended", {}, 12),  # η = 3, QPolicy
    ("timing", "same-step", 15, 3, "extended", {"l": 1}, 12),  # N = [2, 1]
    ("single", "uncoordinated", 10, 3, "extended", {}, 12),
    ("alignment", "shifted", 10, 3, "BM", {}, 12),
    ("alignment", "shifted", 18, 5, "extended", {}, 12),
    ("all_on_one", "scaled", 20, 6, "BM", {}, 12),
    ("all_on_one", "scaled", 25, 8, "extended", {}, 12),
    ("success_rule", "unanimous", 18, 5, "extended", {}, 12),
    ("success_rule", "unanimous", 10, 3, "extended", {}, 12),
    ("success_rule", "unanimous-u", 20, 6, "20Lx6A", {}, 40),
    ("success_rule", "unanimous-u", 25, 8, "extended", {}, 12),
    ("success_rule", "scaled", 18, 5, "extended", {"max_steps": 3}, 12),
    ("success_rule", "scaled", 20, 6, "extended", {"max_steps": 3}, 12),
    ("success_rule", "by-script", 20, 6, "20Lx6A", {}, 40),
    ("success_rule", "by-script", 10, 3, "extended", {}, 12),
    ("step_cap", "count-out", 18, 5, "BM", {"pse_rooms": 10, "max_steps": 2, "timing": "same-step"}, 12),
    ("step_cap", "count-out", 10, 3, "extended", {"max_steps": 3, "timing": "same-step"}, 12),
    ("fire", "subenvironment", 25, 8, "extended", {}, 12),
]


@pytest.mark.parametrize(("name", "value", "rooms", "agents", "team", "options", "missions"), CHANGING)
def test_the_twin_runs_the_reading_bitwise_where_it_changes_missions(
    teams, name, value, rooms, agents, team, options, missions
):
    members, pse_rooms = teams[team]
    options = {"pse_rooms": pse_rooms or rooms, **options}
    paper = _both_engines(rooms, agents, members, missions, **options)
    changed = _both_engines(rooms, agents, members, missions, **options, **{name: value})
    assert [_outcome(r) for r in changed] != [_outcome(r) for r in paper]  # the reading matters here


def test_the_twin_runs_the_population_spread():
    team = [Greedy()]
    paper, population = evaluate_batched(18, 5, team), evaluate_batched(18, 5, team, spread="population")
    assert population == evaluate(18, 5, team, spread="population")
    assert population.iterations_std < paper.iterations_std


@pytest.mark.parametrize(("name", "value"), [(n, v) for n, values in CHANGED_VALUES.items() for v in values])
@pytest.mark.parametrize("l", [2, 1])
def test_the_twin_runs_every_reading_on_15_rooms_and_3_agents(teams, name, value, l):
    """N_w(0) = [2, 1]: with l = 2 the outcome is fixed before the first step (run only when asked, A-192)."""
    members, _ = teams["extended"]
    _both_engines(15, 3, members, 8, pse_rooms=10, l=l, allow_fixed_outcome=l == 2, **{name: value})


@pytest.mark.parametrize(
    ("rooms", "agents", "team"), [(10, 3, "extended"), (25, 8, "extended"), (20, 6, "BM")]
)
def test_the_twin_runs_the_companions_mission_readings_together(teams, rooms, agents, team):
    members, pse_rooms = teams[team]
    chosen = {
        name: value
        for name, value in PROFILES["companion"].items()
        if twin_can_run(MissionOptions(**{name: value}))
    }
    assert {"timing", "single", "alignment", "all_on_one", "success_rule", "step_cap", "fire"} <= set(chosen)
    _both_engines(rooms, agents, members, 12, pse_rooms=pse_rooms or rooms, **chosen)


class _Asked:
    """A decision rule without a batched form that notes every question: which agent, with what belief."""

    def __init__(self, calls):
        self.calls, self.greedy = calls, Greedy()

    def act(self, model, location, belief, agent, n_agents):
        self.calls.append((model.n_rooms, agent, location, belief.tobytes()))
        return self.greedy.act(model, location, belief, agent, n_agents)


@pytest.mark.parametrize("step_cap", ["retire", "count-out"])
def test_same_step_asks_each_rule_only_where_the_reference_asks_it(step_cap):
    reference, twin = [], []
    options = {
        "pse_rooms": 10,
        "timing": "same-step",
        "step_cap": step_cap,
        "max_steps": 4,
        "consensus": "none",
    }
    expected = [run_mission(25, 8, [_Asked(reference)], rng=g, **options) for g in mission_generators(2, 10)]
    assert run_mission_batched(25, 8, [_Asked(twin)], mission_generators(2, 10), **options) == expected
    assert sorted(twin) == sorted(reference) and len(reference) < 10 * 8 * 4  # some turns were ended


class _FailsIn:
    """A rule that fails in sub-environments of ``rooms`` rooms and plays Greedy elsewhere."""

    def __init__(self, rooms):
        self.rooms = rooms

    def act(self, model, location, belief, agent, n_agents):
        if model.n_rooms == self.rooms:
            raise RuntimeError(f"no rule for {self.rooms} rooms")
        return Greedy().act(model, location, belief, agent, n_agents)


@pytest.mark.parametrize(("timing", "agent"), [("next-step", 2), ("same-step", 3)])
def test_the_twin_reports_the_reference_failure_in_its_turn_order(timing, agent):
    """10 rooms, Δ_S = 4: blocks of 4, 4, 2; agent i in block i mod 3 uses rule i // 3 mod 2, so agents 2 and
    8 fail (block of 2, rule 0) and 3 and 4 (blocks of 4, rule 1). Ascending order meets agent 2 first; the
    same-step order (block, then local index: 0, 3, …) meets agent 3 first (A-092, A-235)."""
    team, options = [_FailsIn(2), _FailsIn(4)], {"pse_rooms": 4, "timing": timing}
    with pytest.raises(PolicyError, match=rf"^agent {agent} at step 1") as reference:
        run_mission(10, 9, team, rng=mission_generators(0, 1)[0], **options)
    with pytest.raises(PolicyError) as twin:
        run_mission_batched(10, 9, team, mission_generators(0, 3), **options)
    assert str(twin.value) == f"mission 0: {reference.value}"


def test_reproduce_takes_the_twin_for_the_mission_readings_with_the_same_table():
    chosen = {name: PROFILES["companion"][name] for name in CHANGED_VALUES}
    assert twin_can_run(MissionOptions(**chosen))  # so refimpl reproduce picks engine="fast"
    policies = load_policies()
    scenarios = ((10, 3), (25, 8))
    fast = table_one(policies, missions=10, seed=3, scenarios=scenarios, engine="fast", **chosen)
    assert fast == table_one(policies, missions=10, seed=3, scenarios=scenarios, engine="reference", **chosen)


def test_the_sensitivity_study_takes_the_twin_with_the_same_effects(monkeypatch):
    policies, serial = load_policies(), ThreadPoolExecutor(1)
    small = {"seeds": (0, 1), "missions": 6, "scenarios": ((18, 5),), "companion": False}
    study = sensitivity(policies, readings=tuple(CHANGED_VALUES), executor=serial, **small)
    engines = {e.variant: e.engine for e in study.effects if e.status == "run"}  # not "needs retrained …"
    assert set(engines.values()) == {"fast", "summary"} and engines["spread=population"] == "summary"
    monkeypatch.setattr(study_module, "engine_for", lambda options: "reference")  # every variant by the loop
    reference = sensitivity(policies, readings=tuple(CHANGED_VALUES), executor=serial, **small)
    assert {e.engine for e in reference.effects if e.status == "run"} == {"reference", "summary"}
    fields = [{k: v for k, v in e.to_dict().items() if k != "engine"} for e in study.effects]
    assert fields == [{k: v for k, v in e.to_dict().items() if k != "engine"} for e in reference.effects]
