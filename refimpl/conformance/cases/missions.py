"""missions.json — whole missions (§III over §IV), replayable step by step from their realised
observations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...completion import mission_complete
from ...distribution import agent_counts
from ...firesearch import FireSearch
from ...mission import run_mission
from ...subenvironments import num_subenvironments, partition_states
from ..adapter import MISSION_CONFIG, mission_outcome, network_from_json, team_member
from .base import Cases, Function, Row, Valid, VectorFile, invalid, network
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "RULES", "TABLE", "MissionRun", "exercised"]


INPUTS = MISSION_CONFIG
"""The inputs of a mission case that configure the mission, in the order the files give them."""


@dataclass(frozen=True)
class MissionRun:
    """A mission run with ``seed``; its fire room and realised observations become the case's inputs."""

    slug: str
    comment: str
    team: list[dict[str, Any]]
    seed: int
    flags: tuple[str, ...]
    config: dict[str, Any]

    def declare(self, cases: Cases) -> None:
        defaults: dict[str, Any] = {"max_steps": 8, "message_loss": 0.0}
        config = {key: (defaults | self.config)[key] for key in INPUTS}
        members = [team_member(member, index) for index, member in enumerate(self.team)]
        options = {key: value for key, value in config.items() if key not in ("n_rooms", "n_agents")}
        record = run_mission(
            config["n_rooms"], config["n_agents"], members, rng=np.random.default_rng(self.seed), **options
        )
        realised = {
            "team": self.team,
            "fire_room": record.fire_room,
            "observations": record.observation_table.tolist(),
            "received": None if record.received_table is None else record.received_table.tolist(),
        }
        Valid(self.slug, self.comment, config | realised, self.flags).declare(cases)
        if cases.built[-1]["output"] != mission_outcome(record):
            raise RuntimeError(f"case {cases.built[-1]['id']}: the replay differs from the recorded mission")


RULES = (
    "coordinated-end-equation",
    "coordinated-end-example",
    "coordinated-end-half",
    "step-cap",
    "single-environment",
    "asrp-binds",
    "consensus-nb",
    "consensus-average",
    "lost-messages",
)
"""The rules of the loop the mission cases must exercise between them (checked by the generator)."""


def exercised(case: dict[str, Any]) -> set[str]:
    """The rules of :data:`RULES` a built mission case exercises, read from its inputs and trace alone."""
    inputs, trace = case["inputs"], case["output"]["trace"]
    n_rooms, r, pse = inputs["n_rooms"], inputs["n_agents"], inputs["pse_rooms"]
    eta = num_subenvironments(n_rooms, pse)
    models = [FireSearch(len(block)) for block in partition_states(n_rooms, pse)]
    initial = agent_counts(r, eta)
    counts, steps, active = initial.copy(), np.zeros(r, dtype=int), np.ones(r, dtype=bool)
    rules = {f"consensus-{inputs['consensus']}"} | ({"single-environment"} if eta == 1 else set())
    locations = [models[i % eta].home for i in range(r)]
    beliefs = [models[i % eta].initial_belief() for i in range(r)]
    for step in trace:
        actions = step["actions"]
        if mission_complete(counts, inputs["l"], reading=inputs["reading"], initial_counts=initial):
            rules.add(f"coordinated-end-{inputs['reading']}")  # every active agent was made to end
        else:
            rules |= _asrp_binds(inputs, models, eta, active, locations, beliefs)
        steps[active] += 1
        for i in np.flatnonzero(active):
            if actions[i] == 0 or steps[i] >= inputs["max_steps"]:
                rules |= {"step-cap"} if actions[i] != 0 else set()
                active[i] = False
                counts[i % eta] -= 1
            else:
                locations[i] = actions[i] - 1
        beliefs = [np.asarray(b) for b in step["beliefs"]]
    if inputs["received"] is not None and _lost(inputs["received"], trace, eta):
        rules.add("lost-messages")
    return rules


def _lost(received: list[Any], trace: list[dict[str, Any]], eta: int) -> bool:
    """Whether some agent that observed missed the belief of another that observed in its sub-environment."""
    for step, links in zip(trace, received, strict=False):
        observed = [i for i, o in enumerate(step["observations"]) if o != -1]
        if any(not links[i][j] for i in observed for j in observed if i != j and i % eta == j % eta):
            return True
    return False


def _asrp_binds(
    inputs: dict[str, Any], models: list[FireSearch], eta: int, active: Any, locations: Any, beliefs: Any
) -> set[str]:
    """{"asrp-binds"} when an active Q-network agent of a smaller sub-environment would, without ASRP's
    truncation (Eq. (7)), pick an output beyond its e actions."""
    team = inputs["team"]
    for i in np.flatnonzero(active):
        member, model = team[(i // eta) % len(team)], models[i % eta]
        if member["rule"] != "qnetwork" or model.n_rooms == inputs["pse_rooms"]:
            continue
        x = model.input_vector(locations[i], beliefs[i], size=inputs["pse_rooms"])
        if int(np.argmax(network_from_json(member["layers"]).forward(x))) >= model.n_actions:
            return {"asrp-binds"}
    return set()


def _check_coverage(cases: list[dict[str, Any]]) -> None:
    covered = set().union(*(exercised(case) for case in cases if case["verdict"] == "valid"))
    missing = [rule for rule in RULES if rule not in covered]
    if missing:
        raise RuntimeError(f"missions.json: no mission case exercises {missing}")


BM = [{"rule": "greedy"}]
NETS = [{"rule": "qnetwork", "layers": network(seed, (8, 6, 4))} for seed in (14, 15)]
LOOP = ("mission-loop", "fire-model", "eq12-equation")
BM_FLAGS, NET_FLAGS = (*LOOP, "reward-of-1"), (*LOOP, "padded-input", "end-first", "mlp")
COMMON = {"l": 2, "reading": "equation"}
REPLAY = dict(
    n_rooms=4,
    n_agents=2,
    pse_rooms=4,
    l=2,
    reading="equation",
    max_steps=8,
    consensus="nb",
    message_loss=0.0,
    team=BM,
    fire_room=0,
    observations=[[2, 2]],
    received=None,
)
READINGS = ("equation", "example", "half")

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "replay_mission": (
        MissionRun("bm-4x2-nb", "4 rooms, 2 BM agents, one environment", BM, 1, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=4, n_agents=2, pse_rooms=4, consensus="nb", **COMMON)),
        MissionRun("bm-7x5-nb", "7 rooms as 4 + 3, N(0) = (3, 2)", BM, 1, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", **COMMON)),
        MissionRun("bm-7x5-average", "as bm-7x5-nb with average consensus", BM, 1,
                   (*BM_FLAGS, "consensus-average"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="average", **COMMON)),
        MissionRun("bm-7x5-step-cap", "as bm-7x5-nb, but every agent retires after 2 steps (A-064)", BM, 5,
                   (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", max_steps=2, **COMMON)),
        MissionRun("bm-7x5-lossy-nb", "as bm-7x5-nb with every message lost with probability 0.5 (A-067)", BM,
                   1, (*BM_FLAGS, "consensus-nb", "lost-messages"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", message_loss=0.5, **COMMON)),
        MissionRun("bm-7x5-lossy-average", "as bm-7x5-lossy-nb with average consensus", BM, 1,
                   (*BM_FLAGS, "consensus-average", "lost-messages"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="average", message_loss=0.5,
                        **COMMON)),
        MissionRun("bm-7x5-one-step", "every agent retires after one step, still led by u: no claim",
                   BM, 1, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", max_steps=1, **COMMON)),
        MissionRun("bm-4x12-average", "12 agents in one environment: the consensus gain drops below 0.05",
                   BM, 0, (*BM_FLAGS, "consensus-average"),
                   dict(n_rooms=4, n_agents=12, pse_rooms=4, consensus="average", max_steps=2, **COMMON)),
        MissionRun("bm-1x1", "the smallest mission: one room, one agent, l = 1, one step", BM, 0,
                   (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=1, n_agents=1, pse_rooms=1, l=1, reading="equation", consensus="nb",
                        max_steps=1)),
        *(
            MissionRun(f"bm-7x7-l3-{reading}",
                       f"N(0) = (4, 3), l = 3, no consensus: the readings part ways ({reading})", BM, 2,
                       ("mission-loop", "fire-model", "reward-of-1", f"eq12-{reading}", "consensus-none"),
                       dict(n_rooms=7, n_agents=7, pse_rooms=4, l=3, reading=reading, consensus="none"))
            for reading in READINGS
        ),
        MissionRun("qnet-5x4-nb", "5 rooms as 3 + 2, two PSE networks of 3 rooms: ASRP in w = 1", NETS, 0,
                   (*NET_FLAGS, "consensus-nb"),
                   dict(n_rooms=5, n_agents=4, pse_rooms=3, consensus="nb", **COMMON)),
        MissionRun("qnet-5x4-none", "as qnet-5x4-nb without consensus, another seed", NETS, 3,
                   (*NET_FLAGS, "consensus-none"),
                   dict(n_rooms=5, n_agents=4, pse_rooms=3, consensus="none", **COMMON)),
        *invalid(
            ("message-loss-one", "some messages must get through: message_loss < 1",
             ve("message_loss", "must lie in [0, 1)"), dict(REPLAY, message_loss=1.0)),
            ("message-loss-bool", "message_loss is a number", te("message_loss", "must be a real number"),
             dict(REPLAY, message_loss=True)),
            ("observations-too-short", "the table holds a row for every step of the mission",
             ve("observations", "has no row for step 1"), dict(REPLAY, observations=[])),
            ("received-too-short", "with message loss the deliveries hold an entry for every step",
             ve("received", "has no entry for step 1"), dict(REPLAY, message_loss=0.5, received=[])),
            ("fire-room-beyond", "the fire is in a room 0 … n_rooms - 1",
             ve("fire_room", "must be < n_rooms = 4"),
             dict(REPLAY, fire_room=4)),
            ("fixed-outcome-l-above-team", "Eq. (12) as printed holds before step 1 when l > N_w(0) (A-192)",
             ve("l", "holds before the first step"), dict(REPLAY, l=3)),
            ("fixed-outcome-small-block", "8 rooms as 4 + 4 with 3 agents: N(0) = (2, 1) < l = 2 (A-192)",
             ve("l", "holds before the first step"),
             dict(REPLAY, n_rooms=8, n_agents=3, observations=[[2, 2, 2]])),
        ),
    ),
}
# fmt: on

FILE = VectorFile(
    name="missions",
    title="Whole missions (§III over §IV), replayable step by step from their realised observations",
    notes=(
        "Agent i sits in sub-environment i mod eta as its (i // eta)-th agent and uses "
        "team[(i // eta) mod len(team)] (A-060).",
        "A step: Eq. (12) on the counts after the previous step; every active agent acts; scouts move, "
        "observe observations[t][i] and update their belief; ends are recorded (Eq. (11)); the agents of a "
        "sub-environment that observed agree (consensus); an agent that has taken max_steps steps retires "
        "(A-061, A-063, A-064).",
        "observations[t][i] is -1 where agent i did not observe at step t; in the trace -1 is 'no action'.",
        "trace[t].beliefs[i] is agent i's belief over its own sub-environment after step t.",
        "With message loss, each agent that observed agrees with itself and the members whose belief it "
        "received (received[t][i][j]); NB on those beliefs, average consensus on the graph of received "
        "messages (A-067).",
        "The mission succeeds when the most confident agent names the fire's room (A-062).",
    ),
    functions={
        "replay_mission": Function(
            {
                "n_rooms": "rooms of the building",
                "n_agents": "r",
                "team": 'decision rules: {"rule": "greedy"} (BM) or {"rule": "qnetwork", "layers": [...]}',
                "pse_rooms": "Δ_S",
                "l": "l of Eq. (12)",
                "reading": "reading of Eq. (12) (A-005)",
                "max_steps": "per-agent step cap (A-064)",
                "consensus": "'nb', 'average' (gain 0.05, tol 3e-5) or 'none' (A-063)",
                "message_loss": "the probability with which messages were lost (0 = none); the mission "
                "depends on it only through 'received' (A-067)",
                "fire_room": "the room on fire, 0 … n_rooms - 1",
                "observations": "realised observations, a row per step, an entry per agent (-1 = none)",
                "received": "null without message loss, else received[t][i][j]: agent i got agent j's belief "
                "in step t (A-067)",
            },
            '{"claimed_room", "claimant", "success", "iterations", '
            '"trace": [{"actions", "observations", "beliefs"}, ...]}',
        ),
    },
    table=TABLE,
    check=_check_coverage,
)
