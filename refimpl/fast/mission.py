"""The mission loop of §III over §IV for many missions at once: the twin of :mod:`refimpl.mission`.

:func:`run_mission_batched` returns, mission by mission, the records of :func:`refimpl.mission.run_mission`
(A-090): the twin keeps the loop's order of operations and draws each mission's randomness from its own
generator as the loop does. Which decision rules it can evaluate in a batch is said once, in
:data:`refimpl.fast.rules.BATCHED`; every other rule is asked agent by agent, as the loop asks it. It
runs every value of every reading of the catalogue (A-180; tests/test_twin_coverage.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import fail
from ..completion import coordination_applies, fixed_outcome
from ..consensus import FOCUS_WEIGHT, average_consensus, member_gain
from ..evaluation import Evaluation, mission_generators, summarise
from ..firesearch import END, FireSearch
from ..layout import Layout
from ..mission import draw_mission
from ..options import MissionOptions
from ..policies import DecisionRule, PolicyError, assign_team, decide
from ..records import NOT_ACTING, MissionRecord, StepRecord
from ..success import claim, first_of_largest
from .kernels import (
    belief_update_rows,
    confidence_rows,
    novelty_biased_rows,
    sample_observation_rows,
)
from .rules import BATCHED

__all__ = ["evaluate_batched", "run_mission_batched", "twin_can_run"]


# --- the scenario -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _SizeGroup:
    """The agents whose sub-environments have one size: their model and layouts (fixed per scenario).

    ``agents`` are global agent indices (ascending); ``slots[k]`` lists, in agent order, the positions
    (within ``agents``) of sub-environment ``subenvs[k]``'s agents, padded where ``filled`` is False.
    """

    model: FireSearch
    agents: np.ndarray
    subenvs: np.ndarray
    slots: np.ndarray
    filled: np.ndarray


@dataclass(frozen=True)
class _Scenario:
    """What every mission of a run shares: the checked options, the layout (Eqs. (5), (8)-(9)) and each
    agent's decision rule (A-060). D itself is not stored: an agent's row is its sub-environment plus an
    active flag (A-094)."""

    options: MissionOptions
    layout: Layout
    rules: tuple[DecisionRule, ...]


def batched_scenario(n_rooms: Any, n_agents: Any, team: Any, options: dict[str, Any]) -> _Scenario:
    """Check the arguments as :class:`refimpl.mission.Mission` does and lay out the scenario."""
    n_rooms, n_agents = Layout.check_sizes(n_rooms, n_agents)
    chosen = MissionOptions.of(options.pop("options", None), **options)
    if chosen.message_loss != 0.0:
        rule = "must be 0 in the twin: message loss runs in the reference loop (refimpl.mission.run_mission)"
        fail("message_loss", chosen.message_loss, rule)
    layout = Layout.of_mission(n_rooms, n_agents, chosen)
    rules = assign_team(team, chosen.pse_rooms, layout.local.tolist())
    fixed = fixed_outcome(layout.initial_counts, chosen.l, reading=chosen.reading, single=chosen.single)
    if fixed is not None and not chosen.allow_fixed_outcome:
        raise ValueError(fixed)  # as the reference loop
    return _Scenario(chosen, layout, rules)


def twin_can_run(options: MissionOptions) -> bool:
    """Whether the twin runs these options: every reading (A-180) and no message loss, which runs in the
    reference loop alone (A-067)."""
    return options.message_loss == 0.0


def _groups(scenario: _Scenario) -> list[_SizeGroup]:
    """One group per sub-environment size (at most two: Δ_S and the remainder of Eq. (5))."""
    layout, groups = scenario.layout, []
    sizes = layout.sizes
    for size in np.unique(sizes):
        agents = np.flatnonzero(sizes[layout.subenv] == size)
        subenvs = np.flatnonzero(sizes == size)
        of_agent = np.searchsorted(subenvs, layout.subenv[agents])  # index into subenvs
        order = np.argsort(of_agent, kind="stable")  # positions grouped by sub-environment, agent order
        counts = np.bincount(of_agent, minlength=len(subenvs))
        width = int(counts.max())
        rank = np.arange(len(agents)) - np.repeat(np.cumsum(counts) - counts, counts)
        slots = np.zeros((len(subenvs), width), dtype=np.int64)
        filled = np.zeros((len(subenvs), width), dtype=bool)
        slots[of_agent[order], rank], filled[of_agent[order], rank] = order, True
        groups.append(_SizeGroup(layout.models[subenvs[0]], agents, subenvs, slots, filled))
    return groups


# --- many missions, one step at a time ----------------------------------------------------------------


class BatchedMissions:
    """The state of M missions of one scenario, advanced one global step at a time (the twin of
    :class:`refimpl.mission.Mission`, same order of operations: decide, observe and update, record the
    ends, agree, cap)."""

    def __init__(self, scenario: _Scenario, rngs: Sequence[np.random.Generator]) -> None:
        self.scenario, self.groups = scenario, _groups(scenario)
        seats = sorted((a, g, k) for g, group in enumerate(self.groups) for k, a in enumerate(group.agents))
        self.seats = [(g, k) for _, g, k in seats]  # agent i's group g and its position k there
        layout = scenario.layout
        self.coordinated = coordination_applies(layout.eta, scenario.options.single)
        same_step = scenario.options.timing == "same-step"  # turns by (sub-environment, local index)
        self.turns = np.lexsort((layout.local, layout.subenv)) if same_step else np.arange(layout.n_agents)
        self.turn_of = np.argsort(self.turns)
        self.fires, self.uniforms = _draw(scenario, rngs)
        starts = scenario.layout.starts
        fire_subenv = np.searchsorted(starts, self.fires, side="right") - 1
        self.true_states = np.zeros((len(rngs), len(starts)), dtype=np.int64)
        self.true_states[np.arange(len(rngs)), fire_subenv] = 1 + self.fires - starts[fire_subenv]
        shape = (len(rngs), scenario.layout.n_agents)
        self.active = np.ones(shape, dtype=bool)
        self.steps_taken = np.zeros(shape, dtype=np.int64)
        self.locations = np.tile(layout.sizes[layout.subenv], (len(rngs), 1))  # home h = Δ of each
        self.beliefs = [np.tile(g.model.initial_belief(), (len(rngs), len(g.agents), 1)) for g in self.groups]
        self.t = np.zeros(len(rngs), dtype=np.int64)
        self.traces: list[list[StepRecord]] = [[] for _ in rngs]

    # -- one step ------------------------------------------------------------------------------------------
    def step(self, given: np.ndarray | None = None) -> None:
        """One global step of every running mission, in the reference's sub-steps and names
        (:meth:`refimpl.mission.Mission.step`). ``given`` (M, r), the twin of ``Mission.step(actions)``,
        holds caller-chosen actions that take the rules' place; Eq. (12) overrides them as it does the
        rules'."""
        running = np.flatnonzero(self.active.any(axis=1))  # the missions still running
        acted = self.active.copy()
        actions = self._decide(given)  # 3. Eq. (12), else each agent's decision rule
        observations = self._observe_and_update(actions)  # 4. move, observe, Bayes filter
        scouting = self.active & (actions != END)
        self._record_ends(actions)  # 4. the ends, Eq. (11)
        self._agree(scouting)  # 5. consensus per sub-environment
        self._cap(acted, running)  # 6. the step cap
        self._record(running, actions, observations)

    def _decide(self, given: np.ndarray | None) -> np.ndarray:
        """Sub-step 3 for every mission: ``end`` where Eq. (12) holds, else the rules' (or the given)
        actions; in turn under ``timing="same-step"`` (A-190)."""
        actions = np.where(self.active, END, NOT_ACTING)
        if self.scenario.options.timing == "same-step":
            self._decide_in_turn(actions, given)
            return actions
        deciding = self.active & ~self._complete(self._counts())[:, None]
        if given is None:
            self._ask(deciding, actions)
        else:
            actions[deciding] = given[deciding]
        return actions

    def _observe_and_update(self, actions: np.ndarray) -> np.ndarray:
        """Sub-step 4: the scouting agents move, observe and update their beliefs, group by group."""
        observations = np.full(actions.shape, NOT_ACTING, dtype=np.int64)
        scouting = self.active & (actions != END)
        for g, group in enumerate(self.groups):
            self._observe_group(g, group, scouting, actions, observations)
        return observations

    def _record_ends(self, actions: np.ndarray) -> None:
        """Sub-step 4: the agents that executed ``end`` leave (Eq. (11); D as active flags, A-094)."""
        self.active &= actions != END

    def _cap(self, acted: np.ndarray, running: np.ndarray) -> None:
        """Sub-step 6: an agent that has taken ``max_steps`` steps retires like ``end`` (A-064)."""
        self.steps_taken[acted] += 1
        self.active &= self.steps_taken < self.scenario.options.max_steps
        self.t[running] += 1

    def _counts(self) -> np.ndarray:
        """N_w of Eq. (10) per mission, (M, η): the active agents of each sub-environment (A-094)."""
        eta, subenv = self.scenario.layout.eta, self.scenario.layout.subenv
        cells = (np.arange(len(self.active))[:, None] * eta + subenv)[self.active]
        return np.bincount(cells, minlength=len(self.active) * eta).reshape(-1, eta)

    def _complete(self, counts: np.ndarray) -> np.ndarray:
        """Eq. (12) per mission on the counts N_w (A-005, A-061), where it applies at all (A-191)."""
        options, initial = self.scenario.options, self.scenario.layout.initial_counts
        if not self.coordinated:
            return np.zeros(len(counts), dtype=bool)
        if options.reading == "equation":
            return np.any(counts < options.l, axis=1)
        if options.reading == "example":
            return np.any(initial - counts >= options.l, axis=1)
        return np.any(2 * counts < initial, axis=1)

    def _ask(self, deciding: np.ndarray, actions: np.ndarray) -> None:
        """π_i of Eq. (2) for every deciding agent, batched per (group, team member); the earliest
        failing (mission, agent) raises as the reference loop would."""
        failures: list[tuple[int, int, PolicyError]] = []
        for g, group in enumerate(self.groups):
            rules = self.scenario.rules
            for rule_agents in _by_rule(group.agents, rules):
                positions = np.searchsorted(group.agents, rule_agents)
                missions, k = np.nonzero(deciding[:, rule_agents])
                if missions.size == 0:
                    continue
                agents = rule_agents[k]
                chosen, failed = self._act(rules[agents[0]], group, g, missions, positions[k], agents)
                actions[missions, agents] = chosen
                failures.extend(failed)
        self._raise_first(failures)

    def _decide_in_turn(self, actions: np.ndarray, given: np.ndarray | None) -> None:
        """Same-step timing (Eq. (12), §III-C, A-190): the agents decide one after another in
        (sub-environment, local index) order, each on the D the agents before it left — an ``end``, and
        under ``step_cap="count-out"`` an agent's last step (A-193), is counted at once. One turn at a
        time, batched over the missions; a rule is asked only where the reference asks it, and a mission
        whose rule failed takes no further turn (A-235)."""
        options, subenv = self.scenario.options, self.scenario.layout.subenv
        counts = self._counts()
        last = (self.steps_taken + 1 >= options.max_steps) & (options.step_cap == "count-out")
        failed = np.zeros(len(actions), dtype=bool)
        failures: list[tuple[int, int, PolicyError]] = []
        for i in self.turns.tolist():
            taking = self.active[:, i] & ~failed
            missions = np.flatnonzero(taking & ~self._complete(counts))
            if missions.size and given is not None:
                actions[missions, i] = given[missions, i]
            elif missions.size:
                g, k = self.seats[i]
                repeat = np.full(missions.size, k), np.full(missions.size, i)
                chosen, failed_here = self._act(self.scenario.rules[i], self.groups[g], g, missions, *repeat)
                actions[missions, i] = chosen
                failures.extend(failed_here)
                failed[[m for m, _, _ in failed_here]] = True
            counts[taking & ~failed & ((actions[:, i] == END) | last[:, i]), subenv[i]] -= 1
        self._raise_first(failures)

    def _raise_first(self, failures: list[tuple[int, int, PolicyError]]) -> None:
        """The failure of the lowest mission, at its earliest turn, as the reference raises it (A-092)."""
        if failures:
            m, _, error = min(failures, key=lambda f: (f[0], int(self.turn_of[f[1]])))
            raise PolicyError(f"mission {m}: {error}") from error

    def _act(
        self,
        rule: DecisionRule,
        group: _SizeGroup,
        g: int,
        missions: np.ndarray,
        positions: np.ndarray,
        agents: np.ndarray,
    ) -> tuple[np.ndarray, list[tuple[int, int, PolicyError]]]:
        layout, model = self.scenario.layout, group.model
        beliefs = self.beliefs[g][missions, positions]
        locations = self.locations[missions, agents]
        local = layout.local[agents]
        n_local = layout.initial_counts[layout.subenv[agents]]
        batched = BATCHED.get(type(rule))
        rows = None if batched is None else batched(rule, model, beliefs, locations, local, n_local)
        chosen, suspect = (
            (np.zeros(len(agents), dtype=np.int64), np.arange(len(agents))) if rows is None else rows
        )
        failures = []
        for row in suspect:  # rules without a batched form, and rows the batch cannot vouch for
            try:
                chosen[row] = decide(
                    rule,
                    model,
                    int(locations[row]),
                    beliefs[row],
                    int(local[row]),
                    int(n_local[row]),
                    agent=int(agents[row]),
                    step=int(self.t[missions[row]]) + 1,
                )
            except PolicyError as error:
                failures.append((int(missions[row]), int(agents[row]), error))
        return chosen, failures

    def _observe_group(
        self, g: int, group: _SizeGroup, scouting: np.ndarray, actions: np.ndarray, observations: np.ndarray
    ) -> None:
        missions, k = np.nonzero(scouting[:, group.agents])
        agents = group.agents[k]
        chosen = actions[missions, agents]
        states = self.true_states[missions, self.scenario.layout.subenv[agents]]
        u = self.uniforms[missions, self.t[missions], agents]
        observed = sample_observation_rows(states, chosen, u)
        observations[missions, agents] = observed
        self.locations[missions, agents] = chosen - 1
        # Sampled observations always have positive probability (every scout likelihood is > 0).
        self.beliefs[g][missions, k], _ = belief_update_rows(
            group.model, self.beliefs[g][missions, k], chosen, observed
        )

    def _agree(self, observed: np.ndarray) -> None:
        """Consensus of each sub-environment's observing agents (§II-C, A-063), all missions at once."""
        if self.scenario.options.consensus == "none":
            return
        for g, group in enumerate(self.groups):
            members = observed[:, group.agents][:, group.slots] & group.filled  # (M, W, width)
            missions, k = np.nonzero(members.sum(axis=2) >= 2)
            if missions.size == 0:
                continue
            slots, taking_part = group.slots[k], members[missions, k]
            stacks = self.beliefs[g][missions[:, None], slots]
            options = self.scenario.options
            if options.consensus == "nb":
                shift = 0 if options.alignment == "shifted" else 1
                components = shift + self.locations[missions[:, None], group.agents[slots]]
                common = novelty_biased_rows(
                    stacks, components, taking_part, FOCUS_WEIGHT, options.all_on_one
                )
                row, column = np.nonzero(taking_part)
                self.beliefs[g][missions[row], slots[row, column]] = common[row]
            else:
                for p in range(len(missions)):
                    chosen = slots[p, taking_part[p]]
                    stacked = self.beliefs[g][missions[p], chosen]
                    adjacency = ~np.eye(len(chosen), dtype=bool)
                    agreed = average_consensus(stacked, adjacency, gain=member_gain(len(chosen)))
                    self.beliefs[g][missions[p], chosen] = agreed.beliefs

    def _record(self, missions: np.ndarray, actions: np.ndarray, observations: np.ndarray) -> None:
        beliefs = self._agent_beliefs(missions) if self.scenario.options.keep_beliefs else None
        rows = zip(actions[missions].tolist(), observations[missions].tolist(), strict=True)
        for p, (m, (acted, observed)) in enumerate(zip(missions.tolist(), rows, strict=True)):
            held = None if beliefs is None else beliefs[p]
            self.traces[m].append(StepRecord(tuple(acted), tuple(observed), held))

    def _agent_beliefs(self, missions: np.ndarray) -> list[tuple[tuple[float, ...], ...]]:
        """Every agent's belief as tuples, in agent order, for each given mission (one ``tolist`` per
        group; the groups' rows are put in agent order by ``self.seats``)."""
        per_group = [self.beliefs[g][missions].tolist() for g in range(len(self.groups))]
        return [tuple(tuple(per_group[g][p][k]) for g, k in self.seats) for p in range(len(missions))]

    # -- outcome -------------------------------------------------------------------------------------------
    def records(self) -> list[MissionRecord]:
        """Each finished mission's record; the claim as in the reference (A-062, A-187)."""
        scenario = self.scenario
        if scenario.options.success_rule != "confident":
            return [self._record_of(m, self._claimed(m)) for m in range(len(self.fires))]
        confidence = np.zeros(self.active.shape)
        rooms = np.zeros(self.active.shape, dtype=np.int64)
        for g, group in enumerate(self.groups):
            beliefs = self.beliefs[g]
            confidence[:, group.agents] = confidence_rows(beliefs)
            rooms[:, group.agents] = np.argmax(beliefs[:, :, 1:], axis=2)
        out = []
        for m in range(len(self.fires)):
            best = first_of_largest(confidence[m])  # ties within CLAIM_RTOL: the lowest agent
            claimant = best if confidence[m, best] > 0.0 else None
            claimed = (
                None
                if claimant is None
                else int(scenario.layout.starts[scenario.layout.subenv[best]] + rooms[m, best])
            )
            out.append(self._record_of(m, (claimant, claimed)))
        return out

    def _claimed(self, m: int) -> tuple[int | None, int | None]:
        """Mission m's claim under a success rule other than ``"confident"``: the reference's own
        :func:`refimpl.success.claim` on the agents' beliefs, in agent order (§IV-A, A-187)."""
        layout = self.scenario.layout
        beliefs = [self.beliefs[g][m, k] for g, k in self.seats]
        starts, subenv, local = layout.starts.tolist(), layout.subenv.tolist(), layout.local.tolist()
        rule = self.scenario.options.success_rule
        return claim(rule, layout.models, starts, subenv, local, beliefs, int(self.fires[m]))

    def _record_of(self, m: int, claimed: tuple[int | None, int | None]) -> MissionRecord:
        layout, options = self.scenario.layout, self.scenario.options
        return MissionRecord.of(layout, options, int(self.fires[m]), claimed, self.traces[m])


def _draw(scenario: _Scenario, rngs: Sequence[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
    """Per mission, exactly the reference's draws (:func:`refimpl.mission.draw_mission`): the fire's room
    and the (max_steps, r) uniforms (the twin runs no message loss)."""
    fires, uniforms = [], []
    for k, rng in enumerate(rngs):
        fire, drawn, _ = draw_mission(rng, scenario.layout, scenario.options, f"rngs[{k}]")
        fires.append(fire)
        uniforms.append(drawn)
    empty = np.zeros((0, scenario.options.max_steps, scenario.layout.n_agents))
    return np.array(fires, dtype=np.int64), np.array(uniforms) if uniforms else empty


def _by_rule(agents: np.ndarray, rules: Sequence[DecisionRule]) -> list[np.ndarray]:
    """The given agents split by the decision-rule object they use, in order of first use."""
    keys = [id(rules[i]) for i in agents.tolist()]
    return [agents[[k == key for k in keys]] for key in dict.fromkeys(keys)]


def run_mission_batched(
    n_rooms: int, n_agents: int, team: Sequence[Any], rngs: Sequence[np.random.Generator], **options: Any
) -> list[MissionRecord]:
    """The vectorised twin of :func:`refimpl.mission.run_mission`: one mission per generator, all at once.

    ``options`` as for :class:`refimpl.mission.Mission` (not ``rng``/``replay``). Record k equals
    ``run_mission(n_rooms, n_agents, team, rng=rngs[k], **options)``: each mission draws from
    its generator as the reference does. The rules in :data:`BATCHED` are evaluated in a batch; other
    rules are asked agent by agent. A failing policy raises ``PolicyError`` for the earliest step,
    lowest mission and its first failing agent in the reference's turn order (A-092, A-235).
    """
    for name in ("rng", "replay"):
        if name in options:
            rule = "is not an option of run_mission_batched (pass one generator per mission in rngs)"
            fail(name, options[name], rule, TypeError)
    if isinstance(rngs, (str, bytes)) or not isinstance(rngs, Sequence):
        fail("rngs", rngs, "must be a sequence of numpy.random.Generator", TypeError)
    missions = BatchedMissions(batched_scenario(n_rooms, n_agents, team, options), rngs)
    while missions.active.any():
        missions.step()
    return missions.records()


def evaluate_batched(
    n_rooms: int, n_agents: int, team: Sequence[Any], *, missions: int = 100, seed: int = 0, **options: Any
) -> Evaluation:
    """:func:`refimpl.evaluation.evaluate` run by :func:`run_mission_batched`: the same generators, records
    and summary."""
    return summarise(
        run_mission_batched(n_rooms, n_agents, team, mission_generators(seed, missions), **options)
    )
