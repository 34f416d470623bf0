"""The mission loop of the extended Co-RL-POMDP: §III run over the fire-search case study of §IV.

One mission, step by step, written for reading next to the paper:

1. partition the building into η sub-environments of at most Δ_S rooms (Eq. (5));
2. distribute the r agents (Eqs. (8)–(9)): agent i goes to sub-environment i mod η and is the
   ``i // η``-th agent there; it uses the team's decision rule ``i // η`` (cyclically, A-060);
3. every step, before acting, the counts N_w of Eq. (10) decide the coordinated end (Eq. (12), A-061);
   otherwise each active agent asks its decision rule (with ASRP in smaller sub-environments, Eq. (7));
4. scouting agents move, observe and update their own belief (Bayes filter); agents that chose ``end``
   are recorded in D (Eq. (11));
5. the scouting agents of each sub-environment agree on a belief (consensus, §II-C, A-063);
6. an agent that has taken ``max_steps`` steps retires as if it had ended (A-064).

The mission ends when no agent is active; it succeeds when the most confident agent names the fire's room
(A-062). The readings of the sources (A-180, :mod:`refimpl.readings`) are options too, the paper
profile's by default; a mission whose Eq. (12) holds before its first step is refused unless
``allow_fixed_outcome`` (A-192). Randomness: the fire's room, one uniform number per (step, agent) and,
with message loss, the deliveries of every (step, receiver, sender) are drawn up front from the mission's
generator, so a mission is a pure function of its seed, and the trace (the realised observations and
deliveries) replays it exactly without any generator.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._validation import check_int, fail
from .completion import coordination_applies, fixed_outcome, mission_complete, record_end
from .consensus import average_consensus, member_gain, novelty_biased_consensus
from .distribution import counts_from_matrix
from .firesearch import END
from .layout import Layout
from .options import MissionOptions
from .policies import DecisionRule, assign_team, decide
from .records import NOT_ACTING, MissionRecord, StepRecord
from .success import claim

__all__ = ["Mission", "draw_mission", "replay_mission", "run_mission"]


def draw_mission(
    rng: np.random.Generator, layout: Layout, options: MissionOptions, name: str = "rng"
) -> tuple[int, np.ndarray, np.ndarray | None]:
    """A mission's randomness, all drawn up front from its generator in this order — the draw schedule
    both engines share, and what makes a mission a pure function of its seed: the fire's room (uniform over
    the building, or under ``fire="subenvironment"`` a uniform sub-environment, then a room of it, A-065),
    one uniform per (step, agent), and with message loss p > 0 the deliveries of every (step, receiver,
    sender), drawn last (A-067). Returns (fire room, uniforms, deliveries or None)."""
    if not isinstance(rng, np.random.Generator):
        fail(name, rng, "must be a numpy.random.Generator", TypeError)
    if options.fire == "subenvironment":
        block = layout.blocks[int(rng.integers(layout.eta))]
        fire_room = block.start + int(rng.integers(len(block)))
    else:
        fire_room = int(rng.integers(layout.n_rooms))
    uniforms = rng.random((options.max_steps, layout.n_agents))
    links = (options.max_steps, layout.n_agents, layout.n_agents)
    received = rng.random(links) >= options.message_loss if options.message_loss > 0.0 else None
    return fire_room, uniforms, received


class Mission:
    """One mission in a building of ``n_rooms`` rooms with ``n_agents`` agents (the reference loop).

    ``team`` is a sequence of decision rules (or plain callables from the policy input to action values,
    wrapped as :class:`refimpl.policies.QPolicy`); the j-th agent of every sub-environment uses
    ``team[j % len(team)]`` (A-060). ``team=None`` makes a mission whose caller chooses every action
    (``step(actions)``), as an RL environment does.

    The options (Δ_S ``pse_rooms``, Eq. (12)'s ``l`` and ``reading``, ``max_steps``, ``consensus``,
    ``message_loss``, ``keep_beliefs``) are those of :class:`refimpl.options.MissionOptions`, given as
    keywords or as one ``options`` object; a team member made for another Δ_S is refused (A-120). With
    message loss p > 0 each directed consensus message of a step is dropped with probability p (A-067).
    Exactly one of ``rng`` (a fresh mission) and ``replay`` — ``(fire_room, observation_table)``, plus
    the ``received_table`` when p > 0, taken from a record — must be given.
    """

    def __init__(
        self,
        n_rooms: int,
        n_agents: int,
        team: Sequence[Any] | None,
        *,
        options: MissionOptions | None = None,
        rng: np.random.Generator | None = None,
        replay: tuple[Any, ...] | None = None,
        **keywords: Any,
    ) -> None:
        n_rooms, n_agents = Layout.check_sizes(n_rooms, n_agents)
        self.options = MissionOptions.of(options, **keywords)
        self.layout = Layout.of_mission(n_rooms, n_agents, self.options)
        self.D = self.layout.distribution_matrix()  # Eqs. (5), (8)-(9)
        self.coordinated = coordination_applies(self.layout.eta, self.options.single)
        self.rules: tuple[DecisionRule, ...] | None = (
            None if team is None else assign_team(team, self.options.pse_rooms, self.layout.local.tolist())
        )
        fixed = fixed_outcome(
            self.layout.initial_counts,
            self.options.l,
            reading=self.options.reading,
            single=self.options.single,
        )
        if fixed is not None and not self.options.allow_fixed_outcome:
            raise ValueError(fixed)
        self.fire_room, self._uniforms, self._replayed, self._received = self._randomness(rng, replay)
        self.true_states = self.layout.true_states(self.fire_room)
        self.locations = [self.layout.model_of(i).home for i in range(n_agents)]
        self.beliefs = [self.layout.model_of(i).initial_belief() for i in range(n_agents)]
        self.steps_taken = np.zeros(n_agents, dtype=np.int64)
        self.t = 0
        self.trace: list[StepRecord] = []

    def _randomness(
        self, rng: np.random.Generator | None, replay: tuple[Any, ...] | None
    ) -> tuple[int, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """Fire room, observation uniforms (or replayed observations) and message deliveries."""
        if (rng is None) == (replay is None):
            fail("rng", rng, "give exactly one of rng (a new mission) and replay (a recorded one)")
        loss, n_rooms, n_agents = self.options.message_loss, self.layout.n_rooms, self.layout.n_agents
        links = (self.options.max_steps, n_agents, n_agents)
        if rng is not None:
            fire_room, uniforms, received = draw_mission(rng, self.layout, self.options)
            return fire_room, uniforms, None, received
        if not isinstance(replay, tuple) or len(replay) != (3 if loss > 0.0 else 2):
            rule = "(fire_room, observation_table" + (", received_table)" if loss > 0.0 else ")")
            fail("replay", replay, f"must be the tuple {rule}", TypeError)
        fire_room = check_int("replay fire_room", replay[0], minimum=0)
        if fire_room >= n_rooms:
            fail("replay fire_room", fire_room, f"must be < n_rooms = {n_rooms}")
        table = np.asarray(replay[1])
        if table.ndim != 2 or table.shape[1] != n_agents or not np.issubdtype(table.dtype, np.integer):
            fail("replay observations", table, f"must be an integer (steps, {n_agents}) table")
        received = None
        if loss > 0.0:
            received = np.asarray(replay[2])
            if received.dtype != bool or received.ndim != 3 or received.shape[1:] != links[1:]:
                fail("replay received", received, f"must be a bool (steps, {n_agents}, {n_agents}) table")
        return fire_room, None, table, received

    # -- state ---------------------------------------------------------------------------------------
    @property
    def active(self) -> np.ndarray:
        """Agents still in the mission: those whose row of D holds a 1 (Eq. (11))."""
        return self.D.sum(axis=1) == 1

    @property
    def done(self) -> bool:
        return not self.active.any()

    @property
    def counts(self) -> np.ndarray:
        """N_w of Eq. (10) for the current D."""
        return counts_from_matrix(self.D)

    def e(self, agent: int) -> int:
        """Number of actions e of the agent's sub-environment (Eq. (6))."""
        return self.layout.model_of(agent).n_actions

    # -- one step ------------------------------------------------------------------------------------
    def step(self, actions: Mapping[int, int] | None = None) -> StepRecord:
        """Advance every active agent by one global step and return its record.

        By default each agent's decision rule chooses; ``actions`` (agent index → action, one entry for
        every active agent) lets a caller choose instead, e.g. an RL environment. Either way Eq. (12)
        overrides the choice when the mission is complete. The sub-steps are the module docstring's 3–6.
        """
        if self.done:
            raise RuntimeError("the mission is over: every agent has retired")
        active = np.flatnonzero(self.active)
        if actions is not None:
            self._check_given(actions, active)
        elif self.rules is None:
            fail("actions", actions, "are required: this mission has no team to choose them")
        executed = self._decide(active, actions)  # 3. Eq. (12), else each agent's decision rule
        observations = self._observe_and_update(active, executed)  # 4. move, observe, Bayes filter
        self._record_ends(executed)  # 4. the ends in D, Eq. (11)
        received = self._delivered()
        self._agree(observations != NOT_ACTING, received)  # 5. consensus per sub-environment
        self._cap(active)  # 6. the step cap
        return self._record(executed, observations, received)

    def _decide(self, active: np.ndarray, actions: Mapping[int, int] | None) -> np.ndarray:
        """Sub-step 3: every active agent's action — ``end`` when Eq. (12) holds on the D communicated at
        the end of the previous step (A-061), else its rule's (or the caller's). Under ``timing="same-step"``
        the agents act in (sub-environment, local index) order, each on the D the agents before it left,
        their ``end`` — and under ``step_cap="count-out"`` their last capped step — counted at once (A-190,
        A-193)."""
        options, layout = self.options, self.layout
        same_step = options.timing == "same-step"
        count_out = options.step_cap == "count-out"
        complete = self._complete()
        executed = np.full(layout.n_agents, NOT_ACTING, dtype=np.int64)
        order = sorted(active, key=lambda i: (layout.subenv[i], layout.local[i])) if same_step else active
        for i in (int(k) for k in order):
            if same_step:
                complete = self._complete()  # the D as the agents before i in this step left it
            if complete:
                executed[i] = END
            else:
                executed[i] = self._ask(i) if actions is None else actions[i]
            capped_now = count_out and self.steps_taken[i] + 1 >= options.max_steps
            if same_step and (executed[i] == END or capped_now):
                self.D = record_end(self.D, int(i))  # counted out of D at once
        return executed

    def _observe_and_update(self, active: np.ndarray, executed: np.ndarray) -> np.ndarray:
        """Sub-step 4: each scouting agent moves to the room it scouts, observes it and updates its own
        belief (the Bayes filter of its sub-environment's model); the observations, -1 where none."""
        observations = np.full(self.layout.n_agents, NOT_ACTING, dtype=np.int64)
        for i in active[executed[active] != END]:
            observations[i] = self._observe(i, int(executed[i]))
            model = self.layout.model_of(i)
            self.locations[i] = int(executed[i]) - 1
            self.beliefs[i] = model.belief_update(self.beliefs[i], int(executed[i]), int(observations[i]))
        return observations

    def _record_ends(self, executed: np.ndarray) -> None:
        """Sub-step 4: the agents that executed ``end`` leave D (Eq. (11))."""
        self.D = record_end(self.D, executed == END)

    def _cap(self, active: np.ndarray) -> None:
        """Sub-step 6: an agent that has taken ``max_steps`` steps retires like ``end`` (A-064)."""
        self.steps_taken[active] += 1
        self.D = record_end(self.D, self.active & (self.steps_taken >= self.options.max_steps))
        self.t += 1

    def _record(
        self, executed: np.ndarray, observations: np.ndarray, received: np.ndarray | None
    ) -> StepRecord:
        beliefs = tuple(tuple(b.tolist()) for b in self.beliefs) if self.options.keep_beliefs else None
        links = None if received is None else tuple(tuple(row) for row in received.tolist())
        record = StepRecord(tuple(executed.tolist()), tuple(observations.tolist()), beliefs, links)
        self.trace.append(record)
        return record

    def _complete(self) -> bool:
        """Eq. (12) on the current D, where it applies at all (A-005, A-191)."""
        options = self.options
        return self.coordinated and mission_complete(
            self.counts, options.l, reading=options.reading, initial_counts=self.layout.initial_counts
        )

    def _check_given(self, actions: Mapping[int, int], active: np.ndarray) -> None:
        if not isinstance(actions, Mapping):
            fail("actions", actions, "must map every active agent's index to its action", TypeError)
        if set(actions) != set(active.tolist()):
            fail("actions", actions, f"must name exactly the active agents {active.tolist()}")
        for i, action in actions.items():
            if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
                fail(f"actions[{i}]", action, "must be an integer action index", TypeError)
            if not 0 <= action < self.e(i):
                fail(f"actions[{i}]", action, f"must lie in 0..{self.e(i) - 1} (e of its sub-environment)")

    def _ask(self, i: int) -> int:
        """Agent i's decision rule on its own state (Eq. (2), with ASRP, Eq. (7))."""
        layout = self.layout
        assert self.rules is not None  # step() asks for actions when the mission has no team
        return decide(
            self.rules[i],
            layout.model_of(i),
            self.locations[i],
            self.beliefs[i],
            int(layout.local[i]),
            layout.n_local(i),
            agent=i,
            step=self.t + 1,
        )

    def _observe(self, i: int, action: int) -> int:
        if self._replayed is not None:
            if self.t >= self._replayed.shape[0]:
                fail("replay observations", self._replayed.shape, f"has no row for step {self.t + 1}")
            return int(self._replayed[self.t, i])
        w = self.layout.subenv[i]
        assert self._uniforms is not None  # a fresh mission (not a replay) drew them
        u = self._uniforms[self.t, i]
        return self.layout.models[w].sample_observation(self.true_states[w], action, u)

    def _delivered(self) -> np.ndarray | None:
        """This step's message deliveries (received[i, j]: i got j's belief), or None without loss."""
        if self._received is None:
            return None
        if self.t >= self._received.shape[0]:
            fail("replay received", self._received.shape, f"has no entry for step {self.t + 1}")
        return self._received[self.t]

    def _agree(self, observed: np.ndarray, received: np.ndarray | None) -> None:
        """Consensus among the agents of each sub-environment that observed this step (§II-C, A-063);
        with message loss each agent combines its own belief with the ones it received (A-067)."""
        if self.options.consensus == "none":
            return
        observers = np.flatnonzero(observed)
        for w in np.unique(self.layout.subenv[observers]):  # the sub-environments observed this step
            members = observers[self.layout.subenv[observers] == w]
            if members.size < 2:
                continue
            stacked = np.stack([self.beliefs[i] for i in members])
            heard = np.ones((members.size, members.size), dtype=bool)
            agreed: list[np.ndarray] | np.ndarray
            if received is not None:
                heard = received[np.ix_(members, members)] | np.eye(members.size, dtype=bool)
            if self.options.consensus == "nb":
                shift = 0 if self.options.alignment == "shifted" else 1
                components = np.array([shift + self.locations[i] for i in members])
                on_one = self.options.all_on_one
                if received is None:  # everyone heard everyone: one common belief
                    agreed = [novelty_biased_consensus(stacked, components, all_on_one=on_one)] * members.size
                else:
                    agreed = [
                        novelty_biased_consensus(
                            stacked[heard[row]], components[heard[row]], all_on_one=on_one
                        )
                        for row in range(members.size)
                    ]
            else:
                adjacency = heard & ~np.eye(members.size, dtype=bool)
                gain = member_gain(members.size)
                agreed = list(average_consensus(stacked, adjacency, gain=gain).beliefs)
            for row, i in enumerate(members):
                self.beliefs[i] = np.array(agreed[row])

    # -- outcome -------------------------------------------------------------------------------------
    def record(self) -> MissionRecord:
        """The finished mission's record (A-062 for the success rule)."""
        if not self.done:
            raise RuntimeError("the mission is still running")
        return MissionRecord.of(self.layout, self.options, self.fire_room, self._claim(), self.trace)

    def _claim(self) -> tuple[int | None, int | None]:
        """The room the team names under the success reading (A-062, A-187; :func:`refimpl.success.claim`):
        by default the most confident agent's, a `u`-led belief claiming none, ties (within a relative
        1e-6, A-300) to the lowest index."""
        layout = self.layout
        starts = layout.starts.tolist()
        rule = self.options.success_rule
        subenv, local = layout.subenv.tolist(), layout.local.tolist()
        return claim(rule, layout.models, starts, subenv, local, self.beliefs, self.fire_room)


def run_mission(
    n_rooms: int, n_agents: int, team: Sequence[Any], *, rng: np.random.Generator, **options: Any
) -> MissionRecord:
    """Run one mission to the end with the reference loop (§III over §IV); ``options`` as for
    :class:`Mission` (the keywords of :class:`refimpl.options.MissionOptions`, or ``options=``)."""
    mission = Mission(n_rooms, n_agents, team, rng=rng, **options)
    while not mission.done:
        mission.step()
    return mission.record()


def replay_mission(record: MissionRecord, team: Sequence[Any]) -> MissionRecord:
    """Re-run a recorded mission (§III over §IV) from its fire room and realised observations, without a
    generator."""
    if not isinstance(record, MissionRecord):
        fail("record", record, "must be a MissionRecord", TypeError)
    received = () if record.received_table is None else (record.received_table,)
    mission = Mission(
        record.n_rooms,
        record.n_agents,
        team,
        options=record.options,
        replay=(record.fire_room, record.observation_table, *received),
    )
    while not mission.done:
        mission.step()
    return mission.record()
