"""The mission loop: §III over the case study, checked step by step."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from refimpl.baselines import Greedy
from refimpl.completion import EQ12_READINGS
from refimpl.fast.mission import BatchedMissions, batched_scenario
from refimpl.firesearch import END
from refimpl.mission import Mission, replay_mission, run_mission
from refimpl.options import CONSENSUS_RULES, MissionOptions
from refimpl.policies import PolicyError, QPolicy
from refimpl.records import NOT_ACTING
from refimpl.subenvironments import num_subenvironments
from tests.test_fast import twin_values


def random_q_function(pse_rooms, seed):
    """A fixed random linear map input -> action values: a stand-in for a trained network."""
    weights = np.random.default_rng(seed).normal(size=(2 * (pse_rooms + 1), pse_rooms + 1))
    return lambda x: x @ weights


def team_of(kind, pse_rooms, seed):
    if kind == "greedy":
        return [Greedy()]
    return [random_q_function(pse_rooms, seed + j) for j in range(3)]


class MissionMachine(RuleBasedStateMachine):
    """Drives Mission.step(), by the team or with caller-chosen actions, and checks the invariants of §III
    after every step. The model is the twin (refimpl.fast.mission), stepped in lockstep: every StepRecord
    and the agents' state must equal it (A-090). The twin runs no message loss, so with loss only the
    invariants and the replay are checked."""

    @initialize(
        pse_rooms=st.integers(1, 10),
        extra_rooms=st.integers(0, 25),
        extra_agents=st.integers(0, 4),
        kind=st.sampled_from(["greedy", "q"]),
        reading=st.sampled_from(EQ12_READINGS),
        l=st.integers(1, 3),
        consensus=st.sampled_from(CONSENSUS_RULES),
        max_steps=st.integers(1, 12),
        message_loss=st.sampled_from([0.0, 0.0, 0.4]),
        seed=st.integers(0, 2**32 - 1),
        readings=st.fixed_dictionaries({name: st.sampled_from(v) for name, v in twin_values().items()}),
    )
    def start(
        self,
        pse_rooms,
        extra_rooms,
        extra_agents,
        kind,
        reading,
        l,
        consensus,
        max_steps,
        message_loss,
        seed,
        readings,
    ):
        n_rooms = pse_rooms + extra_rooms
        n_agents = num_subenvironments(n_rooms, pse_rooms) + extra_agents
        self.team = team_of(kind, pse_rooms, seed)
        self.options = MissionOptions(
            pse_rooms=pse_rooms,
            l=l,
            reading=reading,
            consensus=consensus,
            max_steps=max_steps,
            message_loss=message_loss,
            allow_fixed_outcome=True,  # the machine explores degenerate layouts too
            **readings,  # the readings of the sources the twin runs
        )
        self.mission = Mission(
            n_rooms, n_agents, self.team, rng=np.random.default_rng(seed), options=self.options
        )
        self.twin = None
        if message_loss == 0.0:
            scenario = batched_scenario(n_rooms, n_agents, self.team, {"options": self.options})
            self.twin = BatchedMissions(scenario, [np.random.default_rng(seed)])
        self.ended = np.zeros(n_agents, dtype=bool)
        self.seed, self.caller_chose = seed, False

    def _check(self, record):
        m = self.mission
        actions = np.array(record.actions)
        assert np.all(actions[self.ended] == NOT_ACTING), "an agent acted after it ended"
        for i in np.flatnonzero(actions != NOT_ACTING):
            assert actions[i] < m.e(i), "an action index reached e (eq. (7))"
        self.ended |= actions == END
        assert np.all(~m.active[self.ended])
        assert np.all(m.steps_taken <= m.options.max_steps)
        if self.twin is not None:  # the model, in lockstep
            assert self.twin.traces[0][-1] == record
            assert np.array_equal(self.twin.active[0], m.active)
            assert np.array_equal(self.twin.steps_taken[0], m.steps_taken)
            assert self.twin.locations[0].tolist() == m.locations

    @precondition(lambda self: not self.mission.done)
    @rule()
    def step(self):
        record = self.mission.step()
        if self.twin is not None:
            self.twin.step()
        self._check(record)

    @precondition(lambda self: not self.mission.done)
    @rule(data=st.data())
    def step_with_chosen_actions(self, data):
        """The RL-environment path: the caller chooses every active agent's action (eq. (12) still
        overrides them)."""
        m = self.mission
        active = np.flatnonzero(m.active).tolist()
        chosen = {i: data.draw(st.integers(0, m.e(i) - 1), label=f"action of agent {i}") for i in active}
        record = m.step(chosen)
        self.caller_chose = True
        if self.twin is not None:
            given = np.zeros((1, m.layout.n_agents), dtype=np.int64)
            given[0, active] = [chosen[i] for i in active]
            self.twin.step(given)
        self._check(record)

    @invariant()
    def agents_sit_in_one_subenvironment(self):
        m = self.mission
        assert np.all(m.D.sum(axis=1) <= 1)
        active = np.flatnonzero(m.active)
        assert np.all(m.D[active, m.layout.subenv[active]] == 1)
        per_subenv = np.bincount(m.layout.subenv[active], minlength=m.layout.eta)
        assert np.array_equal(m.counts, per_subenv)  # eq. (10) of the current D

    @invariant()
    def beliefs_stay_on_the_simplex(self):
        for belief in self.mission.beliefs:
            assert np.all(belief >= 0) and abs(belief.sum() - 1) < 1e-9

    @precondition(lambda self: self.mission.done)
    @rule()
    def replay(self):
        record = self.mission.record()
        assert record.iterations <= record.options.max_steps
        if self.twin is not None:
            assert self.twin.records() == [record]
        if not self.caller_chose:  # the team chose every action: the record replays and reruns exactly
            assert replay_mission(record, self.team) == record
            again = run_mission(
                record.n_rooms,
                record.n_agents,
                self.team,
                rng=np.random.default_rng(self.seed),
                options=record.options,
            )
            assert again == record


TestMissionMachine = MissionMachine.TestCase
TestMissionMachine.settings = settings(max_examples=60, stateful_step_count=35, deadline=None)


@pytest.mark.parametrize(("rooms", "agents"), [(10, 3), (18, 5), (25, 8)])
def test_same_seed_same_record_bytes(rooms, agents):
    team = team_of("q", 10, 7)
    a = run_mission(rooms, agents, team, rng=np.random.default_rng(3))
    b = run_mission(rooms, agents, team, rng=np.random.default_rng(3))
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())


def test_single_environment_is_eta_one():
    m = Mission(7, 3, [Greedy()], rng=np.random.default_rng(0), pse_rooms=10)
    assert len(m.layout.blocks) == 1 and m.D.shape == (3, 1)
    assert [model.n_rooms for model in m.layout.models] == [7]


def test_extended_building_layout():
    m = Mission(25, 8, team_of("q", 10, 0), rng=np.random.default_rng(0))
    assert [len(b) for b in m.layout.blocks] == [10, 10, 5]
    assert m.counts.tolist() == [3, 3, 2]
    assert [m.e(i) for i in range(8)] == [11, 11, 6, 11, 11, 6, 11, 11]
    assert m.layout.local.tolist() == [0, 0, 0, 1, 1, 1, 2, 2]


def test_coordinated_end_in_18x5():
    """18 rooms x 5 agents: the second sub-environment holds agents 1 and 3; once one of them ends,
    the equation reading of eq. (12) ends everyone at the next step."""

    class EndsAtOnce:
        def act(self, model, location, belief, agent, n_agents):
            return END if model.n_rooms == 8 and agent == 0 else 1

    m = Mission(18, 5, [EndsAtOnce()], rng=np.random.default_rng(0))
    first = m.step()
    assert first.actions == (1, END, 1, 1, 1)
    second = m.step()
    assert second.actions == (END, NOT_ACTING, END, END, END)
    assert m.done and m.record().iterations == 2


def test_step_cap_retires_agents():
    class NeverEnds:
        def act(self, model, location, belief, agent, n_agents):
            return 1 + (location + 1) % model.n_rooms

    record = run_mission(10, 3, [NeverEnds()], rng=np.random.default_rng(0), max_steps=4)
    assert record.iterations == 4
    assert all(a != END for step in record.trace for a in step.actions)


def test_a_failing_policy_names_agent_and_step():
    def broken(x):
        raise ZeroDivisionError("boom")

    with pytest.raises(PolicyError, match=r"agent 0 at step 1: its policy failed: boom"):
        run_mission(10, 3, [broken], rng=np.random.default_rng(0))


def test_a_nan_policy_fails_loudly():
    with pytest.raises(PolicyError, match=r"agent 0 at step 1: .*finite action values"):
        run_mission(10, 3, [lambda x: np.full(11, np.nan)], rng=np.random.default_rng(0))


@pytest.mark.parametrize("mission_pse", [5, 12, 25])
def test_a_policy_of_another_pse_is_refused_at_construction(mission_pse):
    """Δ_S has one owner (A-120): a 10-room policy never drives sub-environments of another size."""
    team = [QPolicy(random_q_function(10, 0), 10)] * 3
    rule = rf"team\[0\].pse_rooms=10: must equal the mission's pse_rooms = {mission_pse}: .*\(A-120\)"
    with pytest.raises(ValueError, match=rule):
        Mission(25, 8, team, rng=np.random.default_rng(0), pse_rooms=mission_pse)
    with pytest.raises(ValueError, match=rule):
        run_mission(25, 8, team, rng=np.random.default_rng(0), pse_rooms=mission_pse)


def test_rules_without_a_pse_take_the_missions():
    """BM and plain callables carry no Δ_S of their own: the mission's applies (A-120)."""
    team = [Greedy(), random_q_function(5, 0)]
    m = Mission(25, 8, team, rng=np.random.default_rng(0), pse_rooms=5, allow_fixed_outcome=True)
    assert m.rules[5].pse_rooms == 5 and m.layout.eta == 5  # agent 5: the second of sub-environment 0


@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=20)
def test_success_rule(seed):
    record = run_mission(20, 6, [Greedy()], rng=np.random.default_rng(seed))
    assert record.success == (record.claimed_room == record.fire_room)
    if record.claimant is None:
        assert not record.success


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"n_rooms": 0}, ValueError, r"n_rooms=0: must be >= 1"),
        ({"n_agents": 2, "n_rooms": 25}, ValueError, r"r=2: must be >= eta = 3"),
        ({"l": 0}, ValueError, r"l=0"),
        ({"max_steps": 0}, ValueError, r"max_steps=0"),
        ({"reading": "vote"}, ValueError, r"reading='vote'"),
        ({"consensus": "majority"}, ValueError, r"consensus='majority'"),
        ({"team": []}, TypeError, r"team=\[\]"),
        ({"team": [3]}, TypeError, r"policy=3"),
        ({"rng": None}, ValueError, r"exactly one of rng"),
        ({"rng": 7}, TypeError, r"rng=7: must be a numpy.random.Generator"),
    ],
)
def test_mission_rejects_bad_input(kwargs, exc, match):
    args = {"n_rooms": 10, "n_agents": 3, "team": [Greedy()], "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(exc, match=match):
        Mission(args.pop("n_rooms"), args.pop("n_agents"), args.pop("team"), **args)


def test_no_message_loss_draws_nothing_extra():
    team = team_of("q", 10, 1)
    plain = run_mission(18, 5, team, rng=np.random.default_rng(4))
    assert run_mission(18, 5, team, rng=np.random.default_rng(4), message_loss=0.0) == plain
    assert all(step.received is None for step in plain.trace) and plain.received_table is None


@pytest.mark.parametrize("consensus", ["nb", "average"])
def test_missions_survive_lost_messages(consensus):
    """Half of the consensus messages are lost: missions still finish, beliefs stay beliefs, the
    realised deliveries are in the trace and replay the mission exactly (A-067)."""
    successes = 0
    for seed in range(12):
        record = run_mission(
            20, 6, [Greedy()], rng=np.random.default_rng(seed), consensus=consensus, message_loss=0.5
        )
        table = record.received_table
        assert table.shape == (record.iterations, 6, 6)
        assert 0 < table.mean() < 1
        for step in record.trace:
            for belief in step.beliefs:
                assert abs(sum(belief) - 1) < 1e-9 and min(belief) >= 0
        assert replay_mission(record, [Greedy()]) == record
        successes += record.success
    assert successes >= 6  # BM without loss finds the fire in about 9 of 10 missions


def test_a_lost_message_leaves_the_receiver_alone():
    """With every message but the agents' own lost, NB changes nothing: each keeps its own belief."""
    lossy = Mission(10, 3, [Greedy()], rng=np.random.default_rng(0), message_loss=0.5)
    lossy._received[:] = False
    record = lossy.step()
    alone = Mission(10, 3, [Greedy()], rng=np.random.default_rng(0), consensus="none")
    assert record.beliefs == alone.step().beliefs


def test_caller_chosen_actions_and_the_coordinated_end():
    m = Mission(18, 5, [Greedy()], rng=np.random.default_rng(0))
    first = m.step({0: 1, 1: END, 2: 3, 3: 2, 4: 4})
    assert first.actions == (1, END, 3, 2, 4)
    second = m.step({0: 2, 2: 2, 3: 2, 4: 2})  # eq. (12): N_1 = 1 < l, so everyone ends
    assert second.actions == (END, NOT_ACTING, END, END, END) and m.done


@pytest.mark.parametrize(
    ("actions", "exc", "match"),
    [
        ({0: 1, 1: 1}, ValueError, r"actions=.*must name exactly the active agents \[0, 1, 2\]"),
        ({0: 1, 1: 1, 2: 11}, ValueError, r"actions\[2\]=11: must lie in 0..10"),
        ({0: 1, 1: 1, 2: 1.0}, TypeError, r"actions\[2\]=1.0: must be an integer"),
        ([1, 1, 1], TypeError, r"actions=\[1, 1, 1\]: must map"),
    ],
)
def test_caller_chosen_actions_are_checked(actions, exc, match):
    with pytest.raises(exc, match=match):
        Mission(10, 3, [Greedy()], rng=np.random.default_rng(0)).step(actions)


@pytest.mark.parametrize(
    ("loss", "exc", "match"),
    [(1.0, ValueError, r"message_loss=1.0: must lie in \[0, 1\)"), ("0.5", TypeError, r"message_loss='0.5'")],
)
def test_message_loss_is_checked(loss, exc, match):
    with pytest.raises(exc, match=match):
        Mission(10, 3, [Greedy()], rng=np.random.default_rng(0), message_loss=loss)
