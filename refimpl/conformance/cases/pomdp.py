"""pomdp.json — §II-A: the Bayes filter of the tabular POMDP (Eq. (1))."""

from __future__ import annotations

from .base import Function, Row, Valid, VectorFile, invalid
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

LAYOUT = ("pomdp-layout",)
LISTEN = {
    "T": [[[1.0, 0.0], [0.0, 1.0]], [[0.5, 0.5], [0.5, 0.5]]],
    "O": [[[0.85, 0.15], [0.15, 0.85]], [[0.5, 0.5], [0.5, 0.5]]],
}
RELATIVE = {
    "T": [[[0.8, 0.2, 0.0], [0.0, 0.6, 0.4], [0.1, 0.0, 0.9]]],
    "O": [[[0.7, 0.2, 0.1], [0.1, 0.8, 0.1], [0.2, 0.2, 0.6]]],
}
PERFECT = {"T": [[[1.0, 0.0], [0.0, 1.0]]], "O": [[[1.0, 0.0], [0.0, 1.0]]]}

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "belief_update": (
        Valid("listen-normalised",
              "listening from (0.5, 0.5) and hearing o = 0: the joint (0.425, 0.075) divided by its sum",
              dict(belief=[0.5, 0.5], action=0, observation=0, **LISTEN), LAYOUT),
        Valid("listen-twice", "a second o = 0 from (0.85, 0.15)",
              dict(belief=[0.85, 0.15], action=0, observation=0, **LISTEN), LAYOUT),
        Valid("absolute-transition", "every row of T[1] is the same: the state is reset (§II-A)",
              dict(belief=[0.9, 0.1], action=1, observation=1, **LISTEN), LAYOUT),
        Valid("relative-transition", "a three-state relative model: prediction, then correction",
              dict(belief=[0.2, 0.5, 0.3], action=0, observation=1, **RELATIVE), LAYOUT),
        *invalid(
            ("zero-evidence", "a perfect sensor cannot report state 1 from a belief sure of state 0",
             ve("observation", "has probability 0"),
             dict(belief=[1.0, 0.0], action=0, observation=1, **PERFECT), ("zero-evidence",)),
            ("impossible-observation", "no state emits o = 1: its probability is 0 whatever the belief",
             ve("observation", "has probability 0"),
             dict(belief=[0.5, 0.5], action=0, observation=1, T=PERFECT["T"], O=[[[1.0, 0.0], [1.0, 0.0]]]),
             ("zero-evidence",)),
            ("belief-not-normalised", "a belief sums to 1", ve("belief", "must sum to 1"),
             dict(belief=[0.5, 0.6], action=0, observation=0, **LISTEN)),
            ("belief-wrong-length", "one entry per state", ve("belief", "must have length n_states=2"),
             dict(belief=[0.5, 0.25, 0.25], action=0, observation=0, **LISTEN)),
            ("action-out-of-range", "actions are 0 … |A| - 1", ve("action", "must be < n_actions=2"),
             dict(belief=[0.5, 0.5], action=2, observation=0, **LISTEN)),
            ("observation-out-of-range", "observations are 0 … |Ω| - 1",
             ve("observation", "must be < n_observations=2"),
             dict(belief=[0.5, 0.5], action=0, observation=2, **LISTEN)),
            ("observation-row-not-normalised", "rows of O sum to 1",
             ve("O", "every row along the last axis must sum to 1"),
             dict(belief=[0.5, 0.5], action=0, observation=0, T=PERFECT["T"], O=[[[0.5, 0.6], [0.5, 0.5]]])),
            ("transition-row-not-normalised", "rows of T sum to 1",
             ve("T", "every row along the last axis must sum to 1"),
             dict(belief=[0.5, 0.5], action=0, observation=0, T=[[[1.0, 0.0], [0.2, 0.7]]], O=PERFECT["O"])),
        ),
    ),
}
# fmt: on

FILE = VectorFile(
    name="pomdp",
    title="§II-A: the Bayes filter of the tabular POMDP",
    notes=("States, actions and observations are 0-based indices into T and O (A-020).",),
    functions={
        "belief_update": Function(
            {
                "belief": "b, a probability vector over the states",
                "action": "a, an action index",
                "observation": "o, an observation index",
                "T": "T[a][s][s'] = P(s' | s, a), rows summing to 1",
                "O": "O[a][s'][o] = P(o | s', a), rows summing to 1",
            },
            "b'(s') = O(o | s', a) sum_s T(s' | s, a) b(s), divided by its sum",
        ),
    },
    table=TABLE,
)
