"""A mission record, step by step, as the replay page draws it (§III over §IV).

:func:`replay_frames` replays a :class:`refimpl.records.MissionRecord` without its team or a generator: a
:class:`refimpl.mission.Mission` with no team is stepped with the record's own actions and fed the
record's observations (and deliveries), and the replay must give the record back, so every number the
page shows is the record's or follows from it through the paper's functions:

- the building cut into sub-environments (Eq. (5)) and the agents dealt out over them (Eqs. (8)–(9));
- before each step, the counts N_w (Eq. (10)) against N_w(0) and whether Eq. (12) holds in each
  sub-environment under the record's reading (A-005, A-061, A-190, A-191);
- each step's beliefs after the agent's own Bayes update (§II-A) and after consensus (§II-C, A-063),
  with the consensus groups: the agents of one sub-environment that observed in the step;
- why each agent left the mission: its policy played ``end``, Eq. (12) made it, or the step cap (A-064).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import fail
from ..completion import mission_complete, record_end
from ..distribution import counts_from_matrix
from ..firesearch import END
from ..mission import Mission
from ..records import NOT_ACTING, MissionRecord

__all__ = ["ENDINGS", "replay_frames"]

ENDINGS = {
    "policy": "its policy chose end",
    "eq12": "Eq. (12): the coordinated end",
    "cap": "the step cap retired it (A-064)",
}
"""Why an agent left the mission, by key of :func:`replay_frames`'s ``ended`` entries."""


def _holds(mission: Mission, D: np.ndarray) -> list[bool]:
    """Eq. (12) for each sub-environment alone on the counts of D (False where it does not apply, A-191)."""
    counts, initial = counts_from_matrix(D), mission.layout.initial_counts
    options = mission.options
    return [
        mission.coordinated
        and mission_complete([int(counts[w])], options.l, reading=options.reading, initial_counts=[int(n)])
        for w, n in enumerate(initial)
    ]


def _forced(mission: Mission, actions: np.ndarray) -> set[int]:
    """The agents whose ``end`` in the coming step Eq. (12) forces: all when it holds on the D of the
    previous step (A-061), or under ``timing="same-step"`` those after whose turn it holds (A-190, A-193)."""
    options, layout = mission.options, mission.layout
    active = [int(i) for i in np.flatnonzero(mission.active)]
    if options.timing != "same-step":
        return set(active) if any(_holds(mission, mission.D)) else set()
    forced, D = set(), mission.D.copy()
    for i in sorted(active, key=lambda i: (layout.subenv[i], layout.local[i])):
        if any(_holds(mission, D)):
            forced.add(i)
        capped_now = options.step_cap == "count-out" and mission.steps_taken[i] + 1 >= options.max_steps
        if actions[i] == END or capped_now:
            D = record_end(D, i)
    return forced


def _state(mission: Mission) -> dict[str, Any]:
    """What holds between two steps: N_w, Eq. (12) per sub-environment, who is active and where."""
    layout = mission.layout
    return {
        "counts": counts_from_matrix(mission.D).tolist(),
        "eq12": _holds(mission, mission.D),
        "active": mission.active.tolist(),
        "locations": [  # the building's room, or None at home
            None if loc == layout.model_of(i).home else int(layout.blocks[layout.subenv[i]][loc])
            for i, loc in enumerate(mission.locations)
        ],
    }


def replay_frames(record: MissionRecord) -> dict[str, Any]:
    """The record's mission as JSON-ready frames: ``layout``, ``start`` (the state and the beliefs before
    step 1), ``steps`` (per global step: beliefs ``before`` consensus, consensus ``groups``, ``ended``
    agents with their reason, a key of :data:`ENDINGS`, and the ``state`` after the step) and ``end``
    (claimant, its confidence, claimed room, fire room, success, iterations). The record must keep its
    beliefs."""
    if not isinstance(record, MissionRecord):
        fail("record", record, "must be a MissionRecord", TypeError)
    if not record.options.keep_beliefs:
        fail("record", "keep_beliefs=False", "must keep its beliefs (run the mission with keep_beliefs=True)")
    received = () if record.received_table is None else (record.received_table,)
    replay = (record.fire_room, record.observation_table, *received)
    mission = Mission(record.n_rooms, record.n_agents, None, options=record.options, replay=replay)
    layout, start = mission.layout, _state(mission) | {"beliefs": [b.tolist() for b in mission.beliefs]}
    steps = []
    for step in record.trace:
        actions, observations = np.array(step.actions), np.array(step.observations)
        forced, was_active = _forced(mission, actions), mission.active.copy()
        before = [b.tolist() for b in mission.beliefs]
        for i in (int(k) for k in np.flatnonzero(observations != NOT_ACTING)):
            own = layout.model_of(i).belief_update(mission.beliefs[i], int(actions[i]), int(observations[i]))
            before[i] = own.tolist()  # the agent's own Bayes update (§II-A), before consensus
        if mission.done:
            fail(
                "record",
                f"{record.iterations} iterations",
                "must replay to itself (its agents ended earlier)",
            )
        mission.step({int(i): int(actions[i]) for i in np.flatnonzero(was_active)})
        observed = observations != NOT_ACTING
        groups = [
            members
            for w in range(layout.eta)
            if len(members := np.flatnonzero(observed & (layout.subenv == w)).tolist()) > 1
            and record.options.consensus != "none"
        ]
        left = np.flatnonzero(was_active & ~mission.active).tolist()
        ended = [
            {"agent": i, "reason": "cap" if actions[i] != END else "eq12" if i in forced else "policy"}
            for i in left
        ]
        steps.append({"before": before, "groups": groups, "ended": ended, "state": _state(mission)})
    if mission.record() != record:
        fail("record", "its trace", "must replay to itself (a record of another mission loop?)")
    return {"layout": _layout(mission), "start": start, "steps": steps, "end": _end(record)}


def _layout(mission: Mission) -> dict[str, Any]:
    layout = mission.layout
    return {
        "blocks": [[block.start, len(block)] for block in layout.blocks],
        "subenv": layout.subenv.tolist(),
        "local": layout.local.tolist(),
        "initial_counts": layout.initial_counts.tolist(),
        "coordinated": mission.coordinated,
    }


def _end(record: MissionRecord) -> dict[str, Any]:
    """The outcome: the claimant's confidence is its largest belief entry over its second, 0 when ``u``
    leads (A-062); None when the second is 0 (an unbounded ratio) or no agent claims."""
    confidence = None
    if record.claimant is not None and record.trace and record.trace[-1].beliefs is not None:
        belief = record.trace[-1].beliefs[record.claimant]
        top, second = sorted(belief, reverse=True)[:2]
        confidence = 0.0 if int(np.argmax(belief)) == 0 else None if second == 0.0 else top / second
    return {
        "claimant": record.claimant,
        "confidence": confidence,
        "claimed_room": record.claimed_room,
        "fire_room": record.fire_room,
        "success": record.success,
        "iterations": record.iterations,
    }
