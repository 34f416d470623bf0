"""missions.json — whole missions (§III over §IV), replayable step by step from their realised
observations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...mission import run_mission
from ..adapter import MISSION_CONFIG, mission_outcome, team_member
from .base import Cases, Function, Row, Valid, VectorFile, network

__all__ = ["FILE", "TABLE", "MissionRun"]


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
        config = {key: ({"max_steps": 8} | self.config)[key] for key in MISSION_CONFIG}
        members = [team_member(member, index) for index, member in enumerate(self.team)]
        options = {key: value for key, value in config.items() if key not in ("n_rooms", "n_agents")}
        record = run_mission(
            config["n_rooms"], config["n_agents"], members, rng=np.random.default_rng(self.seed), **options
        )
        realised = {
            "team": self.team,
            "fire_room": record.fire_room,
            "observations": record.observation_table.tolist(),
        }
        Valid(self.slug, self.comment, config | realised, self.flags).declare(cases)
        if cases.built[-1]["output"] != mission_outcome(record):
            raise RuntimeError(f"case {cases.built[-1]['id']}: the replay differs from the recorded mission")


BM = [{"rule": "greedy"}]
NETS = [{"rule": "qnetwork", "layers": network(seed, (8, 6, 4))} for seed in (14, 15)]
LOOP = ("mission-loop", "fire-model", "eq12-equation")
BM_FLAGS, NET_FLAGS = (*LOOP, "reward-of-1"), (*LOOP, "padded-input", "end-first", "mlp")
COMMON = {"l": 2, "reading": "equation"}
READINGS = ("equation", "example", "half")

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "replay_mission": (
        MissionRun("bm-4x2-nb", "4 rooms, 2 BM agents, one environment", BM, 0, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=4, n_agents=2, pse_rooms=4, consensus="nb", **COMMON)),
        MissionRun("bm-7x5-nb", "7 rooms as 4 + 3, N(0) = (3, 2)", BM, 1, (*BM_FLAGS, "consensus-nb"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="nb", **COMMON)),
        MissionRun("bm-7x5-average", "as bm-7x5-nb with average consensus", BM, 1,
                   (*BM_FLAGS, "consensus-average"),
                   dict(n_rooms=7, n_agents=5, pse_rooms=4, consensus="average", **COMMON)),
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
                "fire_room": "the room on fire, 0 … n_rooms - 1",
                "observations": "realised observations, a row per step, an entry per agent (-1 = none)",
            },
            '{"claimed_room", "claimant", "success", "iterations", '
            '"trace": [{"actions", "observations", "beliefs"}, ...]}',
        ),
    },
    table=TABLE,
)
