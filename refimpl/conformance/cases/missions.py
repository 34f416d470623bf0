"""missions.json — whole missions (§III over §IV), replayable step by step from their realised
observations."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...mission import run_mission
from ..adapter import MISSION_CONFIG, mission_outcome, team_member
from .base import Cases, Function, Row, Valid, VectorFile, invalid, network
from .base import type_error as te
from .base import value_error as ve
from .flags import MISSION_READINGS, reading_flag
from .mission_rules import CLAIM_FLAG, COMPANION, PAPER, RULES, UNSEEN, check, exercised, separated

__all__ = ["FILE", "RULES", "TABLE", "UNSEEN", "MissionRun", "exercised", "separated"]


INPUTS = MISSION_CONFIG
"""The inputs of a mission case that configure the mission, in the order the files give them."""


def reading_flags(config: dict[str, Any]) -> tuple[str, ...]:
    """The reading flags of a mission played with ``config``: one per reading off the paper profile's
    value, and ``readings-paper`` or ``readings-companion`` when every reading (Eq. (12)'s aside) is at
    that profile's value (A-180)."""
    flags = [reading_flag(name, config[name]) for name in PAPER if config[name] != PAPER[name]]
    if not flags:
        flags.append("readings-paper")
    if all(config[name] == value for name, value in COMPANION.items()):
        flags.append("readings-companion")
    return tuple(flags)


@dataclass(frozen=True)
class MissionRun:
    """A mission run with ``seed``; its fire room and realised observations become the case's inputs.

    ``drawn`` replaces some readings while the observations are drawn (the case then replays them under
    its own readings): a reading under which agents scout less (``timing="same-step"``, say) is best shown
    on the observations of a mission that scouted more, so both readings can replay them.
    """

    slug: str
    comment: str
    team: list[dict[str, Any]]
    seed: int
    flags: tuple[str, ...]
    config: dict[str, Any]
    drawn: dict[str, str] = field(default_factory=dict)

    def declare(self, cases: Cases) -> None:
        defaults: dict[str, Any] = {"max_steps": 8, "message_loss": 0.0, **PAPER}
        config = {key: (defaults | self.config)[key] for key in INPUTS}
        members = [team_member(member, index) for index, member in enumerate(self.team)]
        options = {key: value for key, value in config.items() if key not in ("n_rooms", "n_agents")}
        record = run_mission(
            config["n_rooms"],
            config["n_agents"],
            members,
            rng=np.random.default_rng(self.seed),
            **(options | self.drawn),
        )
        realised = {
            "team": self.team,
            "fire_room": record.fire_room,
            "observations": record.observation_table.tolist(),
            "received": None if record.received_table is None else record.received_table.tolist(),
        }
        Valid(self.slug, self.comment, config | realised, (*self.flags, *reading_flags(config))).declare(
            cases
        )
        if not self.drawn and cases.built[-1]["output"] != mission_outcome(record):
            raise RuntimeError(f"case {cases.built[-1]['id']}: the replay differs from the recorded mission")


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
    **PAPER,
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
        MissionRun("bm-4x12-average", "12 agents in one environment: the consensus gain drops below 0.05; "
                   "agents 1, 6 and 8 end within 7e-11 of each other, so agent 1 claims (A-300)",
                   BM, 0, (*BM_FLAGS, "consensus-average", CLAIM_FLAG),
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
        MissionRun("bm-6x5-real-tie",
                   "agents 2 (w = 0) and 3 (w = 1) both end at confidence 10 in real numbers, agent 3's "
                   "float an ulp above: the tolerance gives agent 2 the claim, room 0, the fire (A-300)",
                   BM, 207,
                   (*BM_FLAGS, "consensus-none", CLAIM_FLAG),
                   dict(n_rooms=6, n_agents=5, pse_rooms=3, consensus="none", **COMMON)),
        *(
            MissionRun(f"bm-4x2-{reading_flag(name, value)[8:]}",
                       f"4 rooms, 2 BM agents, one environment, {name} = {value!r}: {why}", BM, seed,
                       (*BM_FLAGS, f"consensus-{consensus}"),
                       dict(n_rooms=4, n_agents=2, pse_rooms=4, consensus=consensus, **COMMON,
                            **{name: value}))
            for name, value, seed, consensus, why in (
                ("single", "uncoordinated", 5, "none", "Eq. (12) does not end the other agent (A-191)"),
                ("alignment", "shifted", 5, "nb", "NB biases the entry after the room (A-188)"),
                ("all_on_one", "scaled", 9, "nb", "both agents in one room (A-189)"),
                ("success_rule", "unanimous", 1, "nb", "no claimant, the team's room (A-187)"),
                ("success_rule", "unanimous-u", 1, "nb", "no claimant, the team's room (A-187)"),
                ("success_rule", "by-script", 1, "nb", "unanimous at 4 rooms, eta = 1 (A-187)"),
                ("drift", "per-room", 1, "nb", "u drifts to each room scouted (A-183)"),
                ("bm_ties", "last", 5, "nb", "BM's tie to the last maximal action (A-185)"),
            )
        ),
        MissionRun("bm-6x5-success-rule-scaled",
                   "as bm-6x5-real-tie (seed 0) with success_rule = 'scaled': another claimant (A-187)",
                   BM, 0, (*BM_FLAGS, "consensus-none"),
                   dict(n_rooms=6, n_agents=5, pse_rooms=3, consensus="none", success_rule="scaled",
                        **COMMON)),
        MissionRun("bm-8x4-timing-same-step",
                   "an end counts for Eq. (12) within its own step (A-190), on observations drawn under "
                   "next-step", BM, 14, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=8, n_agents=4, pse_rooms=4, consensus="nb", max_steps=3, timing="same-step",
                        **COMMON), drawn={"timing": "next-step"}),
        MissionRun("bm-7x5-step-cap-count-out",
                   "same-step timing, and an agent reaching the cap leaves D in its last step (A-193): "
                   "another outcome than retiring after it", BM, 0, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", max_steps=2, timing="same-step",
                        step_cap="count-out", **COMMON), drawn={"step_cap": "retire"}),
        MissionRun("bm-10x3-home-tours-companion",
                   "10 rooms: the tours from home start at rooms 1, 10, 4 as in the companion tables (A-181)",
                   BM, 1, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=10, n_agents=3, pse_rooms=10, consensus="nb", max_steps=3,
                        home_tours="companion", **COMMON), drawn={"home_tours": "spread"}),
        MissionRun("bm-20x2-model-20-companion",
                   "20 rooms under the companion's 20-room model (A-186); its rewards tie, BM takes the "
                   "lowest", BM, 11, (*BM_FLAGS, "consensus-nb", "argmax-lowest"),
                   dict(n_rooms=20, n_agents=2, pse_rooms=20, consensus="nb", model_20="companion",
                        **COMMON)),
        *(
            MissionRun(f"{slug}-companion", f"{comment}, every reading the companion profile's", team, seed,
                       (*flags, "eq12-half", f"consensus-{config['consensus']}"),
                       dict(config, l=2, reading="half", **COMPANION))
            for slug, comment, team, seed, flags, config in (
                ("bm-7x5", "7 rooms as 4 + 3, 5 BM agents", BM, 1, (*BM_FLAGS[:2], "reward-of-1"),
                 dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb")),
                ("bm-4x3", "one environment, 3 BM agents", BM, 2, (*BM_FLAGS[:2], "reward-of-1"),
                 dict(n_rooms=4, n_agents=3, pse_rooms=4, consensus="nb")),
                ("bm-7x5-lossy", "as bm-7x5-companion, messages lost with probability 0.5", BM, 1,
                 (*BM_FLAGS[:2], "reward-of-1", "lost-messages"),
                 dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", message_loss=0.5)),
                ("qnet-5x4", "5 rooms as 3 + 2, two PSE networks of 3 rooms", NETS, 0,
                 (*NET_FLAGS[:2], *NET_FLAGS[3:]),
                 dict(n_rooms=5, n_agents=4, pse_rooms=3, consensus="nb")),
            )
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
            ("reading-unknown", "a reading takes one of its listed values (A-180)",
             ve("timing", "must be one of"), dict(REPLAY, timing="later")),
            ("fire-room-beyond", "the fire is in a room 0 … n_rooms - 1",
             ve("fire_room", "must be < n_rooms = 4"),
             dict(REPLAY, fire_room=4)),
            ("fire-room-negative", "the fire is in a room 0 … n_rooms - 1", ve("fire_room", "must be >= 0"),
             dict(REPLAY, fire_room=-1)),
            ("no-rooms", "a building has at least one room", ve("n_rooms", "must be >= 1"),
             dict(REPLAY, n_rooms=0)),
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
        "Under success_rule 'confident' the mission succeeds when the most confident agent names the fire's "
        "room (A-062); confidences within a relative 1e-6 of the largest tie, the lowest agent index claims "
        "(A-300).",
        "Every case names the readings it is played under (A-180): reading (Eq. (12)) and timing … model_20, "
        "the fields of refimpl.options.MissionOptions; the flags name each one off the paper profile's "
        "value.",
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
                "consensus": "'nb', 'average' (gain min(0.05, 0.5 / (n - 1)), tol 3e-5, at most 10,000 "
                "iterations) or 'none' (A-063)",
                "message_loss": "the probability with which messages were lost (0 = none); the mission "
                "depends on it only through 'received' (A-067)",
                **{
                    reading.name: f"{reading.summary}: one of {list(reading.values)}, the paper profile's "
                    f"first ({reading.register})"
                    for reading in MISSION_READINGS
                },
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
    check=check,
)
