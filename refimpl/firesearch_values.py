"""§IV: the numbers of the fire-search case study — the sensor, the drift, the reward of [1] and the
model's readings (A-180 …), each from docs/case-study-model.md with its source.

They sit below both models, :mod:`refimpl.firesearch` (every size) and :mod:`refimpl.firesearch20` (the
companion's 20-room model), which import them; :mod:`refimpl.firesearch` lists them in its ``__all__``.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

__all__ = [
    "BM_TIES",
    "COMPANION_HOME_STARTS",
    "DETECTION",
    "DRIFTS",
    "END",
    "END_OBSERVATION",
    "END_TOURS",
    "END_TOUR_HOME",
    "FIRE_LEAK",
    "GAMMA",
    "HOME_TOURS",
    "INITIAL_ROOMS",
    "INITIAL_U",
    "LOW_CONFIDENCE",
    "MODELS_20",
    "NEARLY_SURE",
    "NONE",
    "NO_FIRE",
    "OBSERVATIONS",
    "OWN_ROOM_PENALTY",
    "RANK_TIES",
    "RANK_TOLERANCE",
    "SEARCH",
    "SURE",
    "THERMAL",
    "TOUR_MISS",
    "TOUR_SCORES",
    "TOUR_WEIGHT",
    "UNKNOWN",
    "U_LEADS",
    "U_SPREAD",
    "U_STAY",
    "U_TO_ROOM",
    "VIDEO",
    "BMTies",
    "Drift",
    "EndTour",
    "HomeTours",
    "K",
    "Model20",
    "RankTies",
    "RewardCase",
]

END = 0
VIDEO, THERMAL, NONE, UNKNOWN = 0, 1, 2, 3
OBSERVATIONS = ("video", "thermal", "none", "unknown")

# Observation distributions (video, thermal, none, unknown); docs/case-study-model.md, "Sensor".
DETECTION = (0.45, 0.45, 0.09, 0.01)  # the scouted room holds the fire
NO_FIRE = (0.045, 0.045, 0.9, 0.01)  # it does not (true state u included)
END_OBSERVATION = (0.0, 0.0, 0.0, 1.0)  # after `end` nothing is sensed

# Fire-variable drift for scout actions and the initial belief, as fractions of 1.
U_STAY, U_SPREAD = 0.7, 0.3
INITIAL_U, INITIAL_ROOMS = 0.5, 0.5
# The companion code's drift, per room at every size, and its leak from a fire to every other value.
U_TO_ROOM, FIRE_LEAK = 0.03, 1e-9

GAMMA = 0.001  # discount of [1]'s training (docs/case-study-model.md, "Training"); see A-045

K = 3
RANK_TOLERANCE = 1e-4
LOW_CONFIDENCE = 0.667 * K  # 2.0010000000000003 in float64


class RewardCase(NamedTuple):
    """One case of the reward of [1]: room values by rank 1, 2, …; the other rooms; ``end``."""

    ranks: tuple[float, ...]
    other: float
    end: float


U_LEADS = RewardCase((20.0, 15.0, 10.0), -10.0, -500.0)
SEARCH = RewardCase((200.0, 160.0, 120.0), -100.0, -100.0)
NEARLY_SURE = RewardCase((200.0, 160.0, 120.0), -100.0, 100.0)
SURE = RewardCase((120.0, 100.0), -100.0, 200.0)
OWN_ROOM_PENALTY = -500.0
TOUR_SCORES = (6, 3, 2, 1)
TOUR_WEIGHT = 10.0
TOUR_MISS = -10.0  # the tour term of a room whose tour score is 0
END_TOUR_HOME = -100  # the companion tables' tour score of `end` at home (A-182); 0 in every room

# Readings of the model (A-180 …): the first value of each is the default (the `paper` profile).
Drift = Literal["fraction", "per-room"]
RankTies = Literal["anchored", "chained"]
HomeTours = Literal["spread", "companion"]
EndTour = Literal["none", "added"]
BMTies = Literal["lowest", "last"]
Model20 = Literal["general", "companion"]
DRIFTS: tuple[Drift, ...] = ("fraction", "per-room")
RANK_TIES: tuple[RankTies, ...] = ("anchored", "chained")
HOME_TOURS: tuple[HomeTours, ...] = ("spread", "companion")
END_TOURS: tuple[EndTour, ...] = ("none", "added")
BM_TIES: tuple[BMTies, ...] = ("lowest", "last")
MODELS_20: tuple[Model20, ...] = ("general", "companion")
# Home-row tour starts of the companion tables at Δ = 10 (larics/pomdp-hrs-planner, branch 3_agents,
# config/agent{1,2,3}_10r.pomdpx): rooms 1, 10 and 4, touring forward, backward, forward.
COMPANION_HOME_STARTS = (0, 9, 3)
