"""firesearch.json — §IV: the fire-search model, the reward of [1] and the BM baseline."""

from __future__ import annotations

from ...readings import READINGS
from .base import Acceptable, Function, Row, Valid, VectorFile, initial_belief, invalid
from .base import value_error as ve
from .flags import reading_flag

__all__ = ["FILE", "TABLE"]

MODEL, REWARDS, PADDED = ("fire-model",), ("reward-of-1",), ("padded-input",)
SEARCH, SURE, B4 = [0.1, 0.4, 0.3, 0.1, 0.1], [0.05, 0.8, 0.1, 0.05], initial_belief(4)
ENDED = [0.1, 0.6, 0.2, 0.1]
THRESHOLD_TOP = 0.667 * 3 / 4  # with 0.25 below it, c is exactly the float64 0.667 K
TIE = [0.1, 0.4, 0.4, 0.1]
CHAIN = [0.1, 0.3, 0.29994, 0.29988, 0.00018]  # each room 6e-5 below the one before
EDGE = [0.3997, 0.6, 0.0002, 0.0001]  # the last two rooms exactly the float 1e-4 apart
TEN, TWENTY = initial_belief(10), initial_belief(20)
SEARCH_20 = [0.05, 0.2, 0.15, 0.12, 0.1, 0.08] + [0.02] * 15  # five ranks, then fifteen rooms tied
CHAINED, ADDED, COMPANION_TOURS, MODEL_20 = (
    reading_flag(*pair)
    for pair in (
        ("rank_ties", "chained"),
        ("end_tour", "added"),
        ("home_tours", "companion"),
        ("model_20", "companion"),
    )
)


def _at(n_rooms: int, belief: list[float], location: int, agent: int, n_agents: int) -> dict[str, object]:
    return dict(n_rooms=n_rooms, belief=belief, location=location, agent=agent, n_agents=n_agents)


# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "firesearch_belief_update": (
        Valid("scout-sees-video", "4 rooms, scout room 1 (action 2), video",
              dict(n_rooms=4, belief=B4, action=2, observation=0), MODEL),
        Valid("scout-sees-none", "the same scout seeing nothing",
              dict(n_rooms=4, belief=B4, action=2, observation=2), MODEL),
        Valid("pse-thermal", "the PSE (10 rooms), scout room 0, thermal",
              dict(n_rooms=10, belief=initial_belief(10), action=1, observation=1), MODEL),
        Valid("end-keeps-belief", "after end only 'unknown'; the belief stays",
              dict(n_rooms=3, belief=ENDED, action=0, observation=3), MODEL),
        *invalid(
            ("end-then-video", "nothing is sensed after end",
             ve("observation", "has probability 0 after action=0"),
             dict(n_rooms=3, belief=ENDED, action=0, observation=0), (*MODEL, "zero-evidence")),
            ("end-then-thermal", "nothing is sensed after end",
             ve("observation", "has probability 0 after action=0"),
             dict(n_rooms=3, belief=ENDED, action=0, observation=1), (*MODEL, "zero-evidence")),
            ("end-then-none", "after end only 'unknown' is observed", ve("observation", "has probability 0"),
             dict(n_rooms=3, belief=ENDED, action=0, observation=2), (*MODEL, "zero-evidence")),
            ("action-beyond-rooms", "actions are 0 … Δ", ve("action", "must be <= 4"),
             dict(n_rooms=4, belief=B4, action=5, observation=0)),
            ("belief-wrong-length", "a belief has Δ + 1 entries",
             ve("belief", "must have length n_rooms + 1 = 5"),
             dict(n_rooms=4, belief=[0.5, 0.5], action=1, observation=0)),
            ("observation-beyond-unknown", "observations are 0 … 3", ve("observation", "must be <= 3"),
             dict(n_rooms=4, belief=B4, action=1, observation=4)),
        ),
    ),
    "firesearch_reward": (
        Valid("u-leads-agent-0", "u leads: rank value 20 plus agent 0's tour from home",
              _at(4, B4, 4, 0, 2), REWARDS),
        Valid("certain-room", "one room holds all the belief: c = top / 0 = +inf, sure (A-035)",
              _at(3, [0.0, 1.0, 0.0, 0.0], 3, 0, 1), REWARDS),
        Valid("u-leads-agent-1", "agent 1 of 2 starts at room 2 and tours backwards",
              _at(4, B4, 4, 1, 2), REWARDS),
        Valid("u-leads-in-a-room", "agent 0 in room 1: tour from there, own room penalised",
              _at(4, B4, 1, 0, 2), REWARDS),
        Valid("u-leads-ranked", "u leads over rooms of three ranks and one below: +20, +15, +10, -10",
              _at(4, [0.5, 0.2, 0.15, 0.1, 0.05], 4, 0, 1), REWARDS),
        Valid("u-ties-top-room", "u ties the top room: u leads (A-036)",
              _at(3, [0.4, 0.4, 0.1, 0.1], 3, 0, 1), REWARDS),
        Valid("search-below-rank-3", "search: ranks 200, 160, 120, and -100 for the rooms below rank 3",
              _at(5, [0.1, 0.35, 0.25, 0.15, 0.1, 0.05], 5, 0, 1), REWARDS),
        Valid("nearly-sure-below-rank-3", "c = 2.5: end +100, ranks 200, 160, 120, -100 below rank 3",
              _at(5, [0.05, 0.5, 0.2, 0.1, 0.1, 0.05], 5, 0, 1), REWARDS),
        Valid("confidence-at-threshold", "c is exactly 0.667 K in float64: not below it, so nearly sure",
              _at(2, [0.75 - THRESHOLD_TOP, THRESHOLD_TOP, 0.25], 2, 0, 1),
              (*REWARDS, "confidence-threshold")),
        Valid("confidence-at-k", "c = 0.75 / 0.25 = 3 = K: sure", _at(2, [0.0, 0.75, 0.25], 2, 0, 1),
              REWARDS),
        Valid("search", "c = 0.4 / 0.3 < 0.667 K: ranks 200, 160, 120; the agent stands in room 0",
              _at(4, SEARCH, 0, 0, 1), REWARDS),
        Valid("nearly-sure", "c = 0.6 / 0.25 = 2.4: end +100",
              _at(3, [0.1, 0.6, 0.25, 0.05], 3, 0, 1), REWARDS),
        Valid("sure", "c = 8 >= K: end +200, rank 1 and 2 rooms 120 and 100", _at(3, SURE, 1, 0, 1), REWARDS),
        Valid("rank-tolerance", "rooms 0 and 1 lie within 1e-4: they share rank 1",
              _at(3, [0.19996, 0.30004, 0.3, 0.2], 3, 0, 1), REWARDS),
        Valid("rank-ties-anchored",
              "rooms 0.3, 0.29994, 0.29988: the third is 6e-5 below its neighbour but 1.2e-4 below the "
              "rank's first, so rank 2 (anchored; chained ranks would give it rank 1, A-034)",
              _at(4, CHAIN, 4, 0, 1), (*REWARDS, "rank-anchored")),
        Valid("rank-ties-chained", "the same rooms with rank_ties = 'chained': each within 1e-4 of the one "
              "before, all three share rank 1 (A-184)", dict(_at(4, CHAIN, 4, 0, 1), rank_ties="chained"),
              (*REWARDS, CHAINED)),
        Valid("rank-tolerance-boundary", "rooms 2e-4 and 1e-4 lie exactly 1e-4 apart: within the tolerance, "
              "one rank (anchored, A-034)", _at(3, EDGE, 3, 0, 1), (*REWARDS, "rank-anchored")),
        Valid("rank-ties-chained-boundary", "the same under 'chained': a room exactly 1e-4 below the one "
              "before is not less than 1e-4 below it, so it starts rank 3 (A-184)",
              dict(_at(3, EDGE, 3, 0, 1), rank_ties="chained"), (*REWARDS, CHAINED)),
        Valid("end-tour-added-home", "end_tour = 'added', u leads at home: end gets 10 × -100 more (A-182)",
              dict(_at(4, B4, 4, 0, 2), end_tour="added"), (*REWARDS, ADDED)),
        Valid("end-tour-added-in-a-room", "end_tour = 'added', u leads in room 1: end gets -10 more (A-182)",
              dict(_at(4, B4, 1, 0, 2), end_tour="added"), (*REWARDS, ADDED)),
        Valid("home-tours-companion-agent-1", "10 rooms, companion home tours: agent 1 starts at room 9 and "
              "tours backwards (A-181)", dict(_at(10, TEN, 10, 1, 4), home_tours="companion"),
              (*REWARDS, COMPANION_TOURS)),
        Valid("home-tours-companion-agent-3",
              "the same for agent 3 of 4, beyond the companion's three tables: the spread start "
              "(3 · 10) // 4 = room 7 (A-181)",
              dict(_at(10, TEN, 10, 3, 4), home_tours="companion"), (*REWARDS, COMPANION_TOURS)),
        Valid("model-20-companion-u-leads",
              "the companion's 20-room model, u leads at home: no rank values, end -10, agent 1's home tour "
              "(1-based rooms 10, 9, 8, 7 and the source's slip 18, 17, 16, 15), -10 elsewhere (A-186)",
              dict(_at(20, TWENTY, 20, 1, 2), model_20="companion"), (*REWARDS, MODEL_20)),
        Valid("model-20-companion-search", "the same model searching: ranks 200, 160, 120, 100, 70 (A-186)",
              dict(_at(20, SEARCH_20, 20, 0, 2), model_20="companion"), (*REWARDS, MODEL_20)),
        Valid("u-second-sets-c",
              "u is the second largest entry: c = 0.5 / 0.3 < 0.667 K counts u (A-035), search; over "
              "rooms alone c = 5 would be sure",
              _at(3, [0.3, 0.5, 0.1, 0.1], 3, 0, 1), REWARDS),
        Valid("confidence-threshold",
              "c = 0.50025 / 0.25 = 2.001 lies just below 0.667 * 3 in float64: search",
              _at(2, [0.24975, 0.50025, 0.25], 2, 0, 1), (*REWARDS, "confidence-threshold")),
        *invalid(
            ("agent-beyond-team", "agents are 0 … n_agents - 1", ve("agent", "must be <= 1"),
             _at(4, B4, 4, 2, 2)),
            ("no-rooms", "a model has at least one room", ve("n_rooms", "must be >= 1"),
             _at(0, [1.0], 0, 0, 1)),
            ("belief-not-normalised", "a belief sums to 1", ve("belief", "must sum to 1"),
             _at(3, [0.5, 0.6, 0.0, 0.0], 3, 0, 1)),
            ("location-beyond-home", "locations are rooms 0 … Δ - 1 and home Δ",
             ve("location", "must be <= 4"),
             _at(4, B4, 5, 0, 1)),
            ("rank-ties-unknown", "a reading takes one of its listed values",
             ve("rank_ties", "must be one of"), dict(_at(4, B4, 4, 0, 1), rank_ties="nearest")),
        ),
    ),
    "firesearch_greedy_action": (
        Valid("u-leads-from-home", "agent 0 starts its tour", _at(4, B4, 4, 0, 2), REWARDS),
        Valid("sure-ends", "a sure belief ends", _at(3, SURE, 1, 0, 1), REWARDS),
        Valid("own-room-penalty", "standing in the top room, the agent scouts the next",
              _at(4, SEARCH, 0, 0, 1), REWARDS),
        Valid("last-room-wins", "the last room leads: BM scouts it, action n_rooms, the last allowed index",
              _at(3, [0.125, 0.125, 0.25, 0.5], 3, 0, 1), REWARDS),
        Acceptable("tie", "rooms 0 and 1 tie at 200: refimpl scouts room 0 (action 1)", (2,),
                   _at(3, TIE, 3, 0, 1), (*REWARDS, "argmax-lowest")),
        *invalid(
            ("no-agents", "n_agents >= 1", ve("n_agents", "must be >= 1"), _at(3, TIE, 3, 0, 0)),
        ),
    ),
    "firesearch_input_vector": (
        Valid("full-size", "3 rooms in a PSE of 3, agent in room 1",
              dict(n_rooms=3, location=1, belief=[0.1, 0.6, 0.2, 0.1], size=3)),
        Valid("padded-home", "2 rooms in a PSE of 4: home keeps slot 4, zeros pad the belief",
              dict(n_rooms=2, location=2, belief=initial_belief(2), size=4), PADDED),
        Valid("padded-room", "2 rooms in a PSE of 4, agent in room 0",
              dict(n_rooms=2, location=0, belief=[0.2, 0.5, 0.3], size=4), PADDED),
        *invalid(
            ("size-below-rooms", "the PSE is at least as large", ve("size", "must be >= 3"),
             dict(n_rooms=3, location=0, belief=initial_belief(3), size=2)),
        ),
    ),
}
# fmt: on

ROOMS, BELIEF, LOCATION = "Δ, an integer >= 1", "Δ + 1 probabilities", "0 … Δ (Δ = home)"
REWARD_ARGS = {
    "n_rooms": ROOMS,
    "belief": BELIEF,
    "location": LOCATION,
    "agent": "0 … n_agents - 1, the agent's index in its sub-environment",
    "n_agents": "agents of the sub-environment, >= 1",
}
REWARD_READINGS = tuple(
    (r.name, r.summary, r.values, r.register)
    for r in READINGS
    if r.name in ("rank_ties", "home_tours", "end_tour", "model_20")
)
"""The readings of the reward a ``firesearch_reward`` case may state (A-180); absent, the paper's value."""
FILE = VectorFile(
    name="firesearch",
    title="§IV: the fire-search model, the reward of [1] and the BM baseline",
    notes=(
        "One sub-environment of Δ = n_rooms rooms; room k is the paper's room k + 1.",
        "Belief and fire state: index 0 = u (no fire here), 1 + k = fire in room k (Δ + 1 entries).",
        "Location: 0 … Δ - 1 = rooms, Δ = home. Actions: 0 = end, 1 + k = scout room k (A-007).",
        "Observations: 0 video, 1 thermal, 2 none, 3 unknown.",
    ),
    functions={
        "firesearch_belief_update": Function(
            {"n_rooms": ROOMS, "belief": BELIEF, "action": "0 … Δ", "observation": "0 … 3"},
            "the updated belief, Δ + 1 probabilities",
        ),
        "firesearch_reward": Function(
            REWARD_ARGS
            | {
                name: f"optional, {summary}: one of {list(values)}, the paper profile's {values[0]!r} when "
                f"absent ({register})"
                for name, summary, values, register in REWARD_READINGS
            },
            "R(b, a) for a = 0 … Δ (end first)",
        ),
        "firesearch_greedy_action": Function(REWARD_ARGS, "argmax_a R(b, a), an action index"),
        "firesearch_input_vector": Function(
            {
                "n_rooms": ROOMS,
                "location": LOCATION,
                "belief": BELIEF,
                "size": "the PSE's rooms, >= n_rooms",
            },
            "2 (size + 1) floats: one-hot location (home at slot size), then the belief padded with zeros",
        ),
    },
    table=TABLE,
)
