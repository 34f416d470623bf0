"""success.json — §IV-A: the room a finished mission names, under each success rule (A-062, A-187).

A mission's claim depends only on its layout and its agents' last beliefs, so these cases give the beliefs
directly: the beliefs no short mission reaches (a room certain, confidence +inf), agents that disagree
(the unanimity rules part from each other and from the scaled rule), a ``u``-led agent whose ratio / 10
decides the scaled rule, and the companion profile's choice of rule at 20 rooms in one environment.
The beliefs are inputs, so only the division of two entries separates implementations (≈ 1e-16): the two
cases that pin the tolerance of A-300 lie at half and 1.5 times it.
"""

from __future__ import annotations

from typing import Any

from ...success import CLAIM_RTOL
from .base import Function, Row, Valid, VectorFile, invalid
from .base import type_error as te
from .base import value_error as ve
from .flags import reading_flag

__all__ = ["FILE", "TABLE"]

CONFIDENT = ("claim-confident",)
SCALED, UNANIMOUS, UNANIMOUS_U, BY_SCRIPT = (
    (reading_flag("success_rule", rule),) for rule in ("scaled", "unanimous", "unanimous-u", "by-script")
)


def belief(*weights: float) -> list[float]:
    """The weights normalised: a belief (``u`` first) whose entries keep the weights' ratios."""
    total = sum(weights)
    return [w / total for w in weights]


def _claim(
    rule: str, n_rooms: int, pse_rooms: int, beliefs: list[list[float]], fire_room: float
) -> dict[str, Any]:
    return dict(
        n_rooms=n_rooms,
        n_agents=len(beliefs),
        pse_rooms=pse_rooms,
        success_rule=rule,
        beliefs=beliefs,
        fire_room=fire_room,
    )


# 6 rooms as 3 + 3 (agent i in sub-environment i mod 2); 4 rooms in one environment.
U52, U48, ROOM5 = belief(52, 1, 1, 1), belief(48, 1, 1, 1), belief(1, 5, 1, 1)  # scaled 5.2, 4.8, 5
CERTAIN, ROOM4 = [0.0, 0.0, 1.0, 0.0], belief(1, 4, 1, 1)
CERTAIN_1, CERTAIN_2 = [0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0]
SIX, SILENT, ROOM_A, ROOM_B = belief(1, 6, 1, 1), belief(6, 1, 1, 1), belief(1, 6, 1, 1), belief(1, 1, 6, 1)
FOUR_U, FOUR_2, FOUR_1 = belief(6, 1, 1, 1, 1), belief(1, 1, 1, 6, 1), belief(1, 1, 6, 1, 1)
TWENTY_U = belief(30, *[1] * 20)
TWENTY_7 = belief(1, *[1] * 7, 30, *[1] * 12)  # room 7 leads
SURE = [0.1, 0.5, 0.2, 0.1, 0.1]  # c = 2.5
NEAR = 1.0 - CLAIM_RTOL / 2  # a relative gap of 5e-7: a tie under the tolerance
FAR = 1.0 - CLAIM_RTOL * 1.5  # 1.5e-6: beyond it; both far from rounding (the beliefs are inputs)


def _ten(scale: float) -> list[float]:
    """A 4-room belief of confidence 10 · ``scale``: room 1 leads room 0 by that ratio."""
    second = 0.09
    return belief(0.01, second, 10 * scale * second, 0.0, 0.0)


# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "mission_claim": (
        Valid("confident-certain-room",
              "agents 1 and 2 are certain (c = +inf: the second entry is 0); only +inf ties with +inf, so "
              "agent 1, the lowest, names room 1",
              _claim("confident", 4, 4, [SURE, CERTAIN_1, CERTAIN_2], 1), CONFIDENT),
        Valid("confident-all-u", "every agent led by u: no claimant, no room",
              _claim("confident", 4, 4, [FOUR_U, FOUR_U], 0), CONFIDENT),
        Valid("confident-within-tolerance",
              "agent 0's confidence lies 5e-7 (relative) below agent 1's: a tie, the lowest index claims "
              "(A-300)", _claim("confident", 4, 4, [_ten(NEAR), _ten(1.0)], 1), (*CONFIDENT, "claim-rtol")),
        Valid("confident-beyond-tolerance", "agent 0's confidence is 1.5e-6 below agent 1's: agent 1 claims",
              _claim("confident", 4, 4, [_ten(FAR), _ten(1.0)], 1), CONFIDENT),
        Valid("scaled-u-led-claims",
              "agent 0 is led by u with ratio 52, scaled to 5.2, above agent 1's 5: agent 0 claims and names "
              "no room", _claim("scaled", 6, 3, [U52, ROOM5], 3), SCALED),
        Valid("scaled-room-claims",
              "agent 0 is led by u with ratio 48, scaled to 4.8, below agent 1's 5: agent 1 names room 3",
              _claim("scaled", 6, 3, [U48, ROOM5], 3), SCALED),
        Valid("scaled-certain-room",
              "agent 1's second entry is 0 (ratio +inf): it claims over agent 0's ratio 4, room 4",
              _claim("scaled", 6, 3, [ROOM4, CERTAIN], 4), SCALED),
        Valid("scaled-tie-first-subenvironment",
              "agents 1 (w = 1) and 2 (w = 0) tie at ratio 6: ties go to the first sub-environment, so agent "
              "2 names room 0, not the lowest index's room 3",
              _claim("scaled", 6, 3, [ROOM4, SIX, SIX, ROOM4], 0), SCALED),
        Valid("unanimous-one-silent", "agent 0 ends on u, agent 1 on room 2: unanimity fails, no room",
              _claim("unanimous", 4, 4, [FOUR_U, FOUR_2], 0), UNANIMOUS),
        Valid("unanimous-u-one-silent", "the same beliefs: u counts as agreeing, so the team names room 2",
              _claim("unanimous-u", 4, 4, [FOUR_U, FOUR_2], 0), UNANIMOUS_U),
        Valid("unanimous-u-all-silent",
              "every agent ends on u: the source counts the team as right, so the claim is the fire room",
              _claim("unanimous-u", 4, 4, [FOUR_U, FOUR_U], 3), UNANIMOUS_U),
        Valid("unanimous-u-disagree", "agents name rooms 1 and 2: no room",
              _claim("unanimous-u", 4, 4, [FOUR_1, FOUR_2], 1), UNANIMOUS_U),
        Valid("unanimous-agree", "both agents name room 2", _claim("unanimous", 4, 4, [FOUR_2, FOUR_2], 2),
              UNANIMOUS),
        Valid("unanimous-elsewhere-u",
              "agent 0 names room 0 of w = 0 and agent 1, in w = 1, ends on u: the team names room 0",
              _claim("unanimous", 6, 3, [ROOM_A, SILENT], 0), UNANIMOUS),
        Valid("unanimous-silent-beside",
              "agent 0 names room 0 of w = 0 but agent 2, in the same w, ends on u: no room",
              _claim("unanimous", 6, 3, [ROOM_A, SILENT, SILENT, SILENT], 0), UNANIMOUS),
        Valid("unanimous-two-environments", "agents name a room in each sub-environment: no room",
              _claim("unanimous", 6, 3, [ROOM_A, ROOM_B], 0), UNANIMOUS),
        Valid("by-script-20-rooms",
              "20 rooms in one environment: the 20×6 script's unanimous-u, so a u-led agent agrees and the "
              "team names room 7", _claim("by-script", 20, 20, [TWENTY_U, TWENTY_7], 7), BY_SCRIPT),
        Valid("by-script-4-rooms", "4 rooms in one environment: the 10×3 script's unanimous, no room",
              _claim("by-script", 4, 4, [FOUR_U, FOUR_2], 3), BY_SCRIPT),
        Valid("by-script-two-environments", "two sub-environments: the extension's scaled rule, room 3",
              _claim("by-script", 6, 3, [U48, ROOM5], 3), BY_SCRIPT),
        *invalid(
            ("rule-unknown", "a success rule takes one of its listed values (A-187)",
             ve("success_rule", "must be one of"), _claim("majority", 4, 4, [FOUR_2, FOUR_2], 2)),
            ("beliefs-text", "beliefs are a list, one per agent", te("beliefs", "must be a list"),
             dict(_claim("confident", 4, 4, [FOUR_2, FOUR_2], 2), beliefs="0.1, 0.9")),
            ("beliefs-too-few", "one belief per agent", ve("beliefs", "must hold one belief per agent"),
             dict(_claim("confident", 4, 4, [FOUR_2, FOUR_2], 2), beliefs=[FOUR_2])),
            ("belief-wrong-length", "agent 1 of 6 rooms as 3 + 3 holds a belief over 3 rooms: 4 entries",
             ve("beliefs", "must have its model's n_rooms + 1 = 4 entries"),
             _claim("scaled", 6, 3, [ROOM5, FOUR_2], 0)),
            ("belief-not-normalised", "a belief sums to 1", ve("beliefs", "must sum to 1"),
             _claim("confident", 4, 4, [FOUR_2, [0.5, 0.6, 0.0, 0.0, 0.0]], 2)),
            ("belief-negative", "a belief's entries are >= 0", ve("beliefs", "entries must be >= 0"),
             _claim("confident", 4, 4, [FOUR_2, [-0.5, 1.5, 0.0, 0.0, 0.0]], 2)),
            ("fire-room-beyond", "the fire is in a room of the building, 0 … n_rooms - 1",
             ve("fire_room", "must be a room of the building, < 6"), _claim("scaled", 6, 3, [U48, ROOM5], 6)),
            ("fire-room-negative", "the fire is in a room of the building", ve("fire_room", "must be >= 0"),
             _claim("confident", 4, 4, [FOUR_2, FOUR_2], -1)),
            ("fire-room-fraction", "the fire's room is an integer", te("fire_room", "must be an integer"),
             _claim("confident", 4, 4, [FOUR_2, FOUR_2], 1.5)),
        ),
    ),
}
# fmt: on

FILE = VectorFile(
    name="success",
    title="§IV-A: the room a finished mission names, under each success rule",
    notes=(
        "Agent i sits in sub-environment i mod eta as its (i // eta)-th agent (A-060); beliefs[i] is its "
        "last belief over its own sub-environment (u first, then its rooms), as a mission's trace ends.",
        "Sub-environment w holds the building's rooms from its start (0, then each start plus the rooms "
        "before it, Eq. (5)); a claimed room is the building's.",
        "confident (A-062): the agent of highest c = largest / second largest entry (+inf when the second "
        "is 0; 0 when u leads) names the room of its largest entry; c within a relative 1e-6 of the largest "
        "ties, the lowest agent index claims (A-300); no room when every agent is led by u.",
        "scaled (A-187): the agent of highest ratio (its ratio / 10 when u leads) names its largest entry's "
        "room; ties (within 1e-6) go to the first sub-environment, then its first agent; a u-led claimant "
        "names no room.",
        "unanimous (A-187): every agent's largest entry names the same room of one sub-environment and "
        "every other agent's is u; unanimous-u: the same, an agent led by u agreeing, and a team led "
        "wholly by u names fire_room; by-script: scaled when eta > 1, else unanimous-u at 20 rooms and "
        "unanimous otherwise.",
        "Largest entries are taken with the lowest index on ties (u first). success: the claimed room is "
        "fire_room.",
    ),
    functions={
        "mission_claim": Function(
            {
                "n_rooms": "rooms of the building",
                "n_agents": "r",
                "pse_rooms": "Δ_S",
                "success_rule": "'confident', 'unanimous', 'unanimous-u', 'scaled' or 'by-script' (A-187)",
                "beliefs": "beliefs[i]: agent i's last belief, its sub-environment's rooms + 1 probabilities",
                "fire_room": "the room on fire, 0 … n_rooms - 1",
            },
            '{"claimant": agent or null, "claimed_room": room or null, "success": claimed_room == fire_room}',
        ),
    },
    table=TABLE,
)
