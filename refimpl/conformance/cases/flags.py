"""The flags of the vectors: each reading a case's outcome depends on, with its register ids.

A flag is defined once here and once in the header of every file that uses it; an implementation that
takes another reading skips the cases carrying the flag (docs/conformance.md).
"""

from __future__ import annotations

from ...options import MissionOptions
from ...readings import READINGS

__all__ = ["FLAGS", "MISSION_READINGS", "reading_flag"]

MISSION_READINGS = tuple(
    r for r in READINGS if r.name != "reading" and r.name in MissionOptions.vector_fields()
)
"""The readings a mission case states as inputs besides Eq. (12)'s (A-180): every one a replay depends on."""


def reading_flag(name: str, value: str) -> str:
    """The flag of a mission case played under ``value`` of reading ``name``: ``reading-timing-same-step``."""
    return f"reading-{name}-{value}".replace("_", "-")


FLAGS: dict[str, tuple[str, tuple[str, ...]]] = {
    "rooms-as-states": ("dim(S) counts rooms: the PSE has 10 rooms and 11 actions", ("A-013",)),
    "r-equals-eta": (
        "r = eta is accepted though §III-B asks r > eta; rejecting it also conforms",
        ("A-004",),
    ),
    "round-robin": ("0-based agent i goes to sub-environment i mod eta", ("A-010",)),
    "ended-rows": ("rows of D may be all zero (ended agents); ending again changes nothing", ("A-011",)),
    "eq12-equation": ("Eq. (12) as printed: complete once some N_w < l", ("A-005",)),
    "eq12-example": ("Eq. (12) as its worked example: complete once l agents of one w ended", ("A-005",)),
    "eq12-half": ("Eq. (12) as the companion code: complete once some N_w < N_w(0) / 2", ("A-005",)),
    "eq12-below-l": ("a sub-environment starting below l completes at once under 'equation'", ("A-006",)),
    "end-first": ("action 0 is end, 1 + k scouts room k, so ASRP's truncation keeps end", ("A-007",)),
    "padded-input": (
        "a smaller sub-environment's input is padded to the PSE; home keeps slot Δ_S",
        ("A-008",),
    ),
    "argmax-lowest": (
        "argmax ties go to the lowest index; other tied indices also conform",
        ("A-009", "A-041"),
    ),
    "e-equals-delta-a": ("ASRP accepts e = Δ_A (the plain argmax); rejecting it also conforms", ("A-012",)),
    "pomdp-layout": ("T[a][s][s'] = P(s' | s, a) and O[a][s'][o] = P(o | s', a)", ("A-020", "A-021")),
    "zero-evidence": ("an observation of probability 0 is rejected, not renormalised", ("A-023",)),
    "eq3-own-term": ("Eq. (3) with the own term b_i(k); neighbour weights sum to <= 1", ("A-025", "A-026")),
    "consensus-stop": (
        "stop after the first step changing no component by more than tol",
        ("A-027", "A-028"),
    ),
    "nb-rule": ("the novelty-biased rule of the companion code of [1]", ("A-029",)),
    "fire-model": (
        "drift, initial belief, sensor and end observation of the case study",
        ("A-030", "A-031", "A-032", "A-033", "A-046"),
    ),
    "rank-anchored": (
        "reward ranks are anchored: a room joins a rank within 1e-4 of the rank's first room, not of its "
        "neighbour (chained)",
        ("A-034", "A-184"),
    ),
    "reward-of-1": (
        "the reward of [1]: ranks, cases, own-room penalty, tour term",
        ("A-034", "A-035", "A-036", "A-038", "A-039", "A-040"),
    ),
    "confidence-threshold": ("0.667 * K is the float64 product 2.0010000000000003", ("A-037",)),
    "mlp": ("ReLU hidden layers, linear output, x W + b with W of shape (n_in, n_out)", ("A-050", "A-056")),
    "mission-loop": ("the mission loop of refimpl.mission", ("A-060", "A-061", "A-062", "A-064", "A-103")),
    "consensus-nb": ("missions agree by the NB rule after each step", ("A-029", "A-063")),
    "consensus-average": ("missions agree by average consensus after each step", ("A-025", "A-027", "A-063")),
    "consensus-none": ("missions run without consensus", ("A-063",)),
    "lost-messages": (
        "a lost message leaves its receiver alone: each agent agrees with the beliefs it received",
        ("A-028", "A-067"),
    ),
    "claim-confident": (
        "the most confident agent names its room: c = largest / second largest entry (+inf when the second "
        "is 0), 0 when u leads, which names no room",
        ("A-043", "A-062"),
    ),
    "claim-rtol": (
        "the claimant: confidences within a relative 1e-6 of the largest tie, the lowest agent index claims; "
        "an exact float comparison names another",
        ("A-062", "A-300"),
    ),
    "readings-paper": (
        "every reading of the sources but Eq. (12)'s at the paper profile's value (the inputs name each)",
        ("A-180",),
    ),
    "readings-companion": (
        "every reading of the sources at the companion profile's value, as the code of [1] plays (the inputs "
        "name each)",
        ("A-180",),
    ),
    **{
        reading_flag(r.name, value): (f"{r.summary}: {value!r} (the input {r.name})", (r.register,))
        for r in MISSION_READINGS
        for value in r.values[1:]
    },
}
