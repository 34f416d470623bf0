"""The mission loop of the extended Co-RL-POMDP: §III run over the fire-search case study of §IV.

One mission, step by step, written for reading next to the paper:

1. partition the building into η sub-environments of at most Δ_S rooms (eq. (5));
2. distribute the r agents (eqs. (8)–(9)): agent i goes to sub-environment i mod η and is the
   ``i // η``-th agent there; it uses the team's decision rule ``i // η`` (cyclically, A-060);
3. every step, before acting, the counts N_w of eq. (10) decide the coordinated end (eq. (12), A-061);
   otherwise each active agent asks its decision rule (with ASRP in smaller sub-environments, eq. (7));
4. scouting agents move, observe and update their own belief (Bayes filter); agents that chose ``end``
   are recorded in D (eq. (11));
5. the scouting agents of each sub-environment agree on a belief (consensus, §II-C, A-063);
6. an agent that has taken ``max_steps`` steps retires as if it had ended (A-064).

The mission ends when no agent is active; it succeeds when the most confident agent names the fire's
room (A-062). ``readings`` selects the other readings of the sources (A-180, :mod:`refimpl.readings`):
each default is the ``paper`` profile's; a mission whose eq. (12) holds before its first step is refused
unless ``allow_fixed_outcome`` (A-192). Randomness: the fire's room, one uniform number per (step, agent)
and, with message loss, the deliveries of every (step, receiver, sender) are drawn up front from the
mission's generator, so a mission is a pure function of its seed, and the trace (the realised
observations and deliveries) replays
it exactly without any generator.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ._validation import check_int, fail
from .completion import READINGS, Reading, coordination_applies, fixed_outcome, mission_complete, record_end
from .consensus import average_consensus, novelty_biased_consensus
from .distribution import counts_from_matrix, distribution_matrix
from .firesearch import END, FireSearch
from .policies import DecisionRule, PolicyError, as_decision_rule
from .readings import PROFILES, model_readings, profile
from .subenvironments import partition_states
from .success import claim

__all__ = [
    "CONSENSUS_RULES",
    "Mission",
    "MissionRecord",
    "StepRecord",
    "check_rules",
    "decide",
    "replay_mission",
    "run_mission",
    "team_rules",
]

Consensus = Literal["nb", "average", "none"]
CONSENSUS_RULES: tuple[Consensus, ...] = ("nb", "average", "none")
NOT_ACTING = -1  # action / observation entry of an agent that did not act or observe in a step


@dataclass(frozen=True)
class StepRecord:
    """What happened in one global step: per agent the executed action and the observation (or -1),
    and, when kept, every agent's belief after the step (over its own sub-environment)."""

    actions: tuple[int, ...]
    observations: tuple[int, ...]
    beliefs: tuple[tuple[float, ...], ...] | None
    received: tuple[tuple[bool, ...], ...] | None = None
    """With message loss: ``received[i][j]`` is True when agent i got agent j's belief this step."""


@dataclass(frozen=True)
class MissionRecord:
    """The outcome of one mission and its trace; equal records mean identical missions."""

    n_rooms: int
    n_agents: int
    pse_rooms: int
    l: int
    reading: Reading
    max_steps: int
    consensus: Consensus
    fire_room: int
    claimed_room: int | None
    claimant: int | None
    iterations: int
    trace: tuple[StepRecord, ...]
    message_loss: float = 0.0
    readings: tuple[tuple[str, str], ...] = ()
    """The readings (A-180) other than ``reading`` that differ from the paper profile, as sorted
    (name, value) pairs."""

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (floats kept exact: Python's float repr round-trips); ``readings`` only when
        some reading differs from the paper profile."""
        out = {}
        for name in self.__dataclass_fields__:
            if name == "iterations":
                out["success"] = self.success  # derived, listed where a reader expects it
            if name == "readings":
                if self.readings:
                    out[name] = dict(self.readings)
            elif name != "trace":
                out[name] = getattr(self, name)
        out["trace"] = [
            {"actions": list(s.actions), "observations": list(s.observations)}
            | ({} if s.beliefs is None else {"beliefs": [list(b) for b in s.beliefs]})
            | ({} if s.received is None else {"received": [list(row) for row in s.received]})
            for s in self.trace
        ]
        return out

    @property
    def success(self) -> bool:
        """Whether the claimed room is the fire's room (A-062); derived, so it cannot disagree."""
        return self.claimed_room == self.fire_room

    @property
    def observation_table(self) -> np.ndarray:
        """Realised observations as an (iterations, r) int array, -1 where an agent did not observe."""
        return np.array([s.observations for s in self.trace], dtype=np.int64).reshape(-1, self.n_agents)

    @property
    def received_table(self) -> np.ndarray | None:
        """Realised message deliveries as an (iterations, r, r) bool array, or None without message loss."""
        if self.message_loss == 0.0:
            return None
        shape = (-1, self.n_agents, self.n_agents)
        return np.array([s.received for s in self.trace], dtype=bool).reshape(shape)


def check_rules(
    n_rooms: Any, n_agents: Any, pse_rooms: Any, l: Any, reading: Any, max_steps: Any, consensus: Any
) -> tuple[int, int, int, int, int]:
    """The checks every mission loop applies to its arguments; returns the sizes as ints."""
    n_rooms = check_int("n_rooms", n_rooms, minimum=1)
    n_agents = check_int("n_agents", n_agents, minimum=1)
    pse_rooms = check_int("pse_rooms", pse_rooms, minimum=1)
    l = check_int("l", l, minimum=1)
    max_steps = check_int("max_steps", max_steps, minimum=1)
    if reading not in READINGS:
        fail("reading", reading, f"must be one of {READINGS}")
    if consensus not in CONSENSUS_RULES:
        fail("consensus", consensus, f"must be one of {CONSENSUS_RULES}")
    return n_rooms, n_agents, pse_rooms, l, max_steps


def team_rules(team: Any, pse_rooms: int) -> list[DecisionRule]:
    """The team's members as decision rules (plain callables become :class:`QPolicy`)."""
    if isinstance(team, (str, bytes)) or not isinstance(team, Sequence) or len(team) == 0:
        fail("team", team, "must be a non-empty sequence of decision rules or callables", TypeError)
    return [as_decision_rule(member, pse_rooms) for member in team]


def decide(
    rule: DecisionRule,
    model: FireSearch,
    location: int,
    belief: np.ndarray,
    local: int,
    n_local: int,
    *,
    agent: int,
    step: int,
) -> int:
    """π_i of eq. (2) (with ASRP inside QPolicy) for agent ``agent`` at global step ``step``; a policy
    that raises or returns an invalid action fails the mission with a PolicyError naming both."""
    try:
        action = rule.act(model, location, belief, local, n_local)
    except Exception as exc:
        raise PolicyError(f"agent {agent} at step {step}: its policy failed: {exc}") from exc
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
        raise PolicyError(f"agent {agent} at step {step}: action {action!r} is not an integer")
    if not 0 <= action < model.n_actions:
        raise PolicyError(f"agent {agent} at step {step}: action {action} outside 0..{model.n_actions - 1}")
    return int(action)


class Mission:
    """One mission in a building of ``n_rooms`` rooms with ``n_agents`` agents (the reference loop).

    ``team`` is a sequence of decision rules (or plain callables from the policy input to action values,
    wrapped as :class:`refimpl.policies.QPolicy`); the j-th agent of every sub-environment uses
    ``team[j % len(team)]`` (A-060). ``team=None`` makes a mission whose caller chooses every action
    (``step(actions)``), as an RL environment does. ``pse_rooms`` is Δ_S, the PSE's number of rooms
    (eq. (4)); a building no larger than that is a single environment (η = 1). ``l`` and ``reading``
    select eq. (12) (A-005). ``readings`` maps reading names to values (the ``paper`` profile fills the
    rest; ``refimpl.readings.profile("companion")`` gives the companion's); ``allow_fixed_outcome=True``
    runs a mission whose eq. (12) already holds before the first step, which is refused otherwise (A-192).

    ``message_loss`` p ∈ [0, 1) drops each directed consensus message of a step independently with
    probability p (A-067). Exactly one of ``rng`` (a fresh mission) and ``replay`` — ``(fire_room,
    observation_table)``, plus the ``received_table`` when p > 0, taken from a record — must be given.
    """

    def __init__(
        self,
        n_rooms: int,
        n_agents: int,
        team: Sequence[Any] | None,
        *,
        pse_rooms: int = 10,
        l: int = 2,
        reading: Reading = "equation",
        max_steps: int = 30,
        consensus: Consensus = "nb",
        message_loss: float = 0.0,
        keep_beliefs: bool = True,
        readings: Mapping[str, str] | None = None,
        allow_fixed_outcome: bool = False,
        rng: np.random.Generator | None = None,
        replay: tuple[Any, ...] | None = None,
    ) -> None:
        sizes = check_rules(n_rooms, n_agents, pse_rooms, l, reading, max_steps, consensus)
        if readings is not None and not isinstance(readings, Mapping):
            fail("readings", readings, "must map reading names to values", TypeError)
        if readings is not None and "reading" in readings and readings["reading"] != reading:
            fail("readings", readings, "must not set 'reading' apart from the reading argument")
        self.readings = profile("paper", {**(readings or {}), "reading": reading})
        self.n_rooms, self.n_agents, self.pse_rooms, self.l, self.max_steps = sizes
        self.reading, self.consensus, self.keep_beliefs = reading, consensus, bool(keep_beliefs)
        if isinstance(message_loss, bool) or not isinstance(message_loss, (int, float)):
            fail("message_loss", message_loss, "must be a real number in [0, 1)", TypeError)
        if not 0.0 <= message_loss < 1.0:
            fail("message_loss", message_loss, "must lie in [0, 1): some messages must get through")
        self.message_loss = float(message_loss)

        self.blocks = partition_states(self.n_rooms, self.pse_rooms)  # eq. (5)
        self.models = [FireSearch(len(block), **model_readings(self.readings)) for block in self.blocks]
        eta = len(self.blocks)
        self.D = distribution_matrix(self.n_agents, eta)  # eqs. (8)-(9)
        self.initial_counts = counts_from_matrix(self.D)
        self.coordinated = coordination_applies(eta, self.readings["single"])
        fixed = fixed_outcome(self.initial_counts, self.l, reading=reading, single=self.readings["single"])
        if fixed is not None and not allow_fixed_outcome:
            raise ValueError(fixed)
        self.subenv = np.argmax(self.D, axis=1)  # i mod eta
        self.local = np.arange(self.n_agents) // eta  # index of the agent within its sub-environment
        self.rules = self._assign(team)

        self.fire_room, self._uniforms, self._replayed, self._received = self._randomness(rng, replay)
        self.true_states = [
            1 + self.fire_room - block.start if self.fire_room in block else 0 for block in self.blocks
        ]
        self.locations = [self.models[w].home for w in self.subenv]
        self.beliefs = [self.models[w].initial_belief() for w in self.subenv]
        self.steps_taken = np.zeros(self.n_agents, dtype=np.int64)
        self.t = 0
        self.trace: list[StepRecord] = []

    def _assign(self, team: Sequence[Any] | None) -> list[DecisionRule] | None:
        if team is None:
            return None
        rules = team_rules(team, self.pse_rooms)
        return [rules[j % len(rules)] for j in self.local]

    def _randomness(
        self, rng: np.random.Generator | None, replay: tuple[Any, ...] | None
    ) -> tuple[int, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """Fire room, observation uniforms (or replayed observations) and message deliveries."""
        if (rng is None) == (replay is None):
            fail("rng", rng, "give exactly one of rng (a new mission) and replay (a recorded one)")
        lossy = self.message_loss > 0.0
        links = (self.max_steps, self.n_agents, self.n_agents)
        if rng is not None:
            if not isinstance(rng, np.random.Generator):
                fail("rng", rng, "must be a numpy.random.Generator", TypeError)
            if self.readings["fire"] == "subenvironment":  # a uniform sub-environment, then a room
                block = self.blocks[int(rng.integers(len(self.blocks)))]
                fire_room = block.start + int(rng.integers(len(block)))
            else:
                fire_room = int(rng.integers(self.n_rooms))  # uniform over the building's rooms
            uniforms = rng.random((self.max_steps, self.n_agents))
            received = rng.random(links) >= self.message_loss if lossy else None  # drawn last
            return fire_room, uniforms, None, received
        if not isinstance(replay, tuple) or len(replay) != (3 if lossy else 2):
            rule = "(fire_room, observation_table" + (", received_table)" if lossy else ")")
            fail("replay", replay, f"must be the tuple {rule}", TypeError)
        fire_room = check_int("replay fire_room", replay[0], minimum=0)
        if fire_room >= self.n_rooms:
            fail("replay fire_room", fire_room, f"must be < n_rooms = {self.n_rooms}")
        table = np.asarray(replay[1])
        if table.ndim != 2 or table.shape[1] != self.n_agents or not np.issubdtype(table.dtype, np.integer):
            fail("replay observations", table, f"must be an integer (steps, {self.n_agents}) table")
        received = None
        if lossy:
            received = np.asarray(replay[2])
            if received.dtype != bool or received.ndim != 3 or received.shape[1:] != links[1:]:
                fail(
                    "replay received",
                    received,
                    f"must be a bool (steps, {self.n_agents}, {self.n_agents}) table",
                )
        return fire_room, None, table, received

    # -- state ---------------------------------------------------------------------------------------
    @property
    def active(self) -> np.ndarray:
        """Agents still in the mission: those whose row of D holds a 1 (eq. (11))."""
        return self.D.sum(axis=1) == 1

    @property
    def done(self) -> bool:
        return not self.active.any()

    @property
    def counts(self) -> np.ndarray:
        """N_w of eq. (10) for the current D."""
        return counts_from_matrix(self.D)

    def e(self, agent: int) -> int:
        """Number of actions e of the agent's sub-environment (eq. (6))."""
        return self.models[self.subenv[agent]].n_actions

    # -- one step ------------------------------------------------------------------------------------
    def step(self, actions: Mapping[int, int] | None = None) -> StepRecord:
        """Advance every active agent by one global step and return its record.

        By default each agent's decision rule chooses; ``actions`` (agent index → action, one entry for
        every active agent) lets a caller choose instead, e.g. an RL environment. Either way eq. (12)
        overrides the choice when the mission is complete.
        """
        if self.done:
            raise RuntimeError("the mission is over: every agent has retired")
        active = np.flatnonzero(self.active)
        if actions is not None:
            self._check_given(actions, active)
        elif self.rules is None:
            fail("actions", actions, "are required: this mission has no team to choose them")
        same_step = self.readings["timing"] == "same-step"
        count_out = self.readings["step_cap"] == "count-out"
        complete = self._complete()  # eq. (12), on the D communicated at the end of the previous step
        executed = np.full(self.n_agents, NOT_ACTING, dtype=np.int64)
        order = sorted(active, key=lambda i: (self.subenv[i], self.local[i])) if same_step else active
        for i in order:
            if same_step:
                complete = self._complete()  # the D as the agents before i in this step left it
            if complete:
                executed[i] = END
            else:
                executed[i] = self._decide(i) if actions is None else actions[i]
            if same_step and (
                executed[i] == END or (count_out and self.steps_taken[i] + 1 >= self.max_steps)
            ):
                self.D = record_end(self.D, int(i))  # counted out of D at once

        observations = np.full(self.n_agents, NOT_ACTING, dtype=np.int64)
        for i in active[executed[active] != END]:
            observations[i] = self._observe(i, int(executed[i]))
            model = self.models[self.subenv[i]]
            self.locations[i] = int(executed[i]) - 1
            self.beliefs[i] = model.belief_update(self.beliefs[i], int(executed[i]), int(observations[i]))
        self.D = record_end(self.D, executed == END)  # eq. (11)
        received = self._delivered()
        self._agree(observations != NOT_ACTING, received)

        self.steps_taken[active] += 1
        capped = self.active & (self.steps_taken >= self.max_steps)
        self.D = record_end(self.D, capped)  # the step cap retires an agent like `end`
        self.t += 1
        beliefs = tuple(tuple(b.tolist()) for b in self.beliefs) if self.keep_beliefs else None
        links = None if received is None else tuple(tuple(row) for row in received.tolist())
        record = StepRecord(tuple(executed.tolist()), tuple(observations.tolist()), beliefs, links)
        self.trace.append(record)
        return record

    def _complete(self) -> bool:
        """Eq. (12) on the current D, when it applies at all (A-005, A-191)."""
        return self.coordinated and mission_complete(
            self.counts, self.l, reading=self.reading, initial_counts=self.initial_counts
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

    def _decide(self, i: int) -> int:
        w = self.subenv[i]
        return decide(
            self.rules[i],
            self.models[w],
            self.locations[i],
            self.beliefs[i],
            int(self.local[i]),
            int(self.initial_counts[w]),
            agent=i,
            step=self.t + 1,
        )

    def _observe(self, i: int, action: int) -> int:
        w = self.subenv[i]
        if self._replayed is not None:
            if self.t >= self._replayed.shape[0]:
                fail("replay observations", self._replayed.shape, f"has no row for step {self.t + 1}")
            return int(self._replayed[self.t, i])
        return self.models[w].sample_observation(self.true_states[w], action, self._uniforms[self.t, i])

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
        if self.consensus == "none":
            return
        for w in range(len(self.blocks)):
            members = np.flatnonzero(observed & (self.subenv == w))
            if members.size < 2:
                continue
            stacked = np.stack([self.beliefs[i] for i in members])
            heard = np.ones((members.size, members.size), dtype=bool)
            if received is not None:
                heard = received[np.ix_(members, members)] | np.eye(members.size, dtype=bool)
            if self.consensus == "nb":
                shift = 0 if self.readings["alignment"] == "shifted" else 1
                components = np.array([shift + self.locations[i] for i in members])
                scaled = self.readings["all_on_one"]
                if received is None:  # everyone heard everyone: one common belief
                    agreed = [novelty_biased_consensus(stacked, components, all_on_one=scaled)] * members.size
                else:
                    agreed = [
                        novelty_biased_consensus(
                            stacked[heard[row]], components[heard[row]], all_on_one=scaled
                        )
                        for row in range(members.size)
                    ]
            else:
                adjacency = heard & ~np.eye(members.size, dtype=bool)
                gain = min(0.05, 0.5 / (members.size - 1))  # gain x degree < 1 for any team
                agreed = average_consensus(stacked, adjacency, gain=gain).beliefs
            for row, i in enumerate(members):
                self.beliefs[i] = np.array(agreed[row])

    # -- outcome -------------------------------------------------------------------------------------
    def record(self) -> MissionRecord:
        """The finished mission's record (A-062 for the success rule)."""
        if not self.done:
            raise RuntimeError("the mission is still running")
        claimant, claimed = self._claim()
        return MissionRecord(
            n_rooms=self.n_rooms,
            n_agents=self.n_agents,
            pse_rooms=self.pse_rooms,
            l=self.l,
            reading=self.reading,
            max_steps=self.max_steps,
            consensus=self.consensus,
            message_loss=self.message_loss,
            fire_room=self.fire_room,
            claimed_room=claimed,
            claimant=claimant,
            iterations=self.t,
            trace=tuple(self.trace),
            readings=tuple(
                sorted(
                    (k, v) for k, v in self.readings.items() if k != "reading" and v != PROFILES["paper"][k]
                )
            ),
        )

    def _claim(self) -> tuple[int | None, int | None]:
        """The room the team names under the success reading (A-062, A-187; :func:`refimpl.success.claim`):
        by default the most confident agent's, a `u`-led belief claiming none, ties to the lowest index."""
        starts = [block.start for block in self.blocks]
        rule = self.readings["success"]
        return claim(rule, self.models, starts, self.subenv, self.local, self.beliefs, self.fire_room)


def run_mission(
    n_rooms: int, n_agents: int, team: Sequence[Any], *, rng: np.random.Generator, **options: Any
) -> MissionRecord:
    """Run one mission to the end with the reference loop (§III over §IV); ``options`` as for
    :class:`Mission`."""
    mission = Mission(n_rooms, n_agents, team, rng=rng, **options)
    while not mission.done:
        mission.step()
    return mission.record()


def replay_mission(record: MissionRecord, team: Sequence[Any]) -> MissionRecord:
    """Re-run a recorded mission (§III over §IV) from its fire room and realised observations, without a
    generator."""
    if not isinstance(record, MissionRecord):
        fail("record", record, "must be a MissionRecord", TypeError)
    mission = Mission(
        record.n_rooms,
        record.n_agents,
        team,
        pse_rooms=record.pse_rooms,
        l=record.l,
        reading=record.reading,
        max_steps=record.max_steps,
        consensus=record.consensus,
        message_loss=record.message_loss,
        readings=dict(record.readings),
        allow_fixed_outcome=True,
        keep_beliefs=record.trace[0].beliefs is not None if record.trace else True,
        replay=(record.fire_room, record.observation_table)
        + (() if record.message_loss == 0.0 else (record.received_table,)),
    )
    while not mission.done:
        mission.step()
    return mission.record()
