"""completion.json — §III-C: recording ends (Eq. (11)) and completing the mission (Eq. (12))."""

from __future__ import annotations

from .base import Function, Row, Valid, VectorFile, invalid
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "READINGS", "TABLE"]

READINGS = ("equation", "example", "half")
D = [[1, 0], [0, 1], [1, 0], [0, 1], [1, 0]]

# fmt: off
# (slug, situation, N_w now, N_w(0), l, the answer under each reading of READINGS)
SCENARIOS = (
    ("6x2-start", "the worked example (2 x 3 agents, l = 2) at the start", [3, 3], [3, 3], 2,
     (False, False, False)),
    ("6x2-one-end", "one agent of w = 0 has ended", [2, 3], [3, 3], 2, (False, False, False)),
    ("6x2-two-ends", "two agents of w = 0 have ended: the example's completion", [1, 3], [3, 3], 2,
     (True, True, True)),
    ("18x5-one-end-in-w1", "18L x 5A, l = 2: one of the 2 agents of w = 1 ended", [3, 1], [3, 2], 2,
     (True, False, False)),
    ("18x5-two-ends-in-w0", "two of the 3 agents of w = 0 ended", [1, 2], [3, 2], 2, (True, True, True)),
    ("7x2-l3-one-end", "N(0) = (4, 3), l = 3: one end in w = 1", [4, 2], [4, 3], 3, (True, False, False)),
    ("7x2-l3-two-ends-in-w1", "two ends in w = 1: below half there", [4, 1], [4, 3], 3, (True, False, True)),
    ("starts-below-l", "25L x 4A, l = 2: N(0) = (2, 1, 1) at the first step", [2, 1, 1], [2, 1, 1], 2,
     (True, False, False)),
)
# fmt: on


def _scenario_rows() -> tuple[Row, ...]:
    """Every scenario under every reading, each flagged with its reading (A-005, A-006)."""
    rows = []
    for slug, situation, now, start, l, answers in SCENARIOS:
        for reading, answer in zip(READINGS, answers, strict=True):
            flags = (f"eq12-{reading}",) + (("eq12-below-l",) if min(start) < l else ())
            comment = f"{situation}: {'complete' if answer else 'not complete'} under '{reading}'"
            inputs = dict(counts=now, l=l, reading=reading, initial_counts=start)
            rows.append(Valid(f"{slug}-{reading}", comment, inputs, flags))
    return tuple(rows)


# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "record_end": (
        Valid("by-index", "agent 3 ends: its row becomes 0", dict(D=D, ended=3)),
        Valid("by-mask", "agents 0 and 3 end together", dict(D=D, ended=[True, False, False, True, False])),
        Valid("already-ended", "ending an ended agent changes nothing",
              dict(D=[[0, 0], [0, 1], [1, 0]], ended=0), ("ended-rows",)),
        *invalid(
            ("index-beyond-r", "agents are 0 … r - 1", ve("ended", "must be an agent index < r = 5"),
             dict(D=D, ended=5)),
            ("negative-index", "agents are 0 … r - 1", ve("ended", "must be >= 0"), dict(D=D, ended=-1)),
            ("bool", "a bare boolean is neither index nor mask", te("ended", "not a bool"),
             dict(D=D, ended=True)),
            ("short-mask", "one entry per agent", ve("ended", "mask must have shape (5,)"),
             dict(D=D, ended=[True, False])),
            ("integer-mask", "a mask holds booleans", te("ended", "must be a boolean mask or an int"),
             dict(D=D, ended=[1, 0, 0, 0, 0])),
        ),
    ),
    "mission_complete": (
        *_scenario_rows(),
        Valid("equation-without-initial", "'equation' needs no N(0)",
              dict(counts=[3, 1], l=2, reading="equation", initial_counts=None), ("eq12-equation",)),
        Valid("integral-floats-example",
              "counts (1.0, 3.0), N(0) (3.0, 3.0) and l = 2.0 are integers (A-140): complete under 'example'",
              dict(counts=[1.0, 3.0], l=2.0, reading="example", initial_counts=[3.0, 3.0]),
              ("eq12-example",)),
        *invalid(
            ("example-without-initial", "'example' counts ended agents, so it needs N(0)",
             ve("initial_counts", "is required by reading 'example'"),
             dict(counts=[3, 1], l=2, reading="example", initial_counts=None)),
            ("counts-above-initial", "agents only ever end",
             ve("counts", "must be <= initial_counts elementwise"),
             dict(counts=[3, 3], l=2, reading="half", initial_counts=[3, 2])),
            ("unknown-reading", "the readings are equation, example, half", ve("reading", "must be one of"),
             dict(counts=[3, 3], l=2, reading="majority", initial_counts=[3, 3])),
            ("l-zero", "l >= 1", ve("l", "must be >= 1"),
             dict(counts=[3, 3], l=0, reading="equation", initial_counts=None)),
            ("negative-count", "counts are >= 0", ve("counts", "entries must be >= 0"),
             dict(counts=[3, -1], l=2, reading="equation", initial_counts=None)),
            ("two-dimensional-counts", "counts are one vector", ve("counts", "must be 1-D and non-empty"),
             dict(counts=[[3, 1]], l=2, reading="equation", initial_counts=None)),
            ("half-without-initial", "'half' compares with N(0), so it needs it",
             ve("initial_counts", "is required by reading 'half'"),
             dict(counts=[3, 1], l=2, reading="half", initial_counts=None)),
            ("initial-counts-wrong-shape", "N(0) has one entry per sub-environment",
             ve("initial_counts", "must have the shape of counts"),
             dict(counts=[3, 2], l=2, reading="example", initial_counts=[3])),
            ("float-counts", "counts are integers (3.5 is not)", te("counts", "must hold integers"),
             dict(counts=[3.5, 1.0], l=2, reading="equation", initial_counts=None)),
            ("negative-initial-count", "N(0) counts agents: entries >= 0",
             ve("initial_counts", "entries must be >= 0"),
             dict(counts=[1, 1], l=2, reading="half", initial_counts=[3, -1])),
            ("float-initial-counts", "N(0) holds integers (2.5 is not)",
             te("initial_counts", "must hold integers"),
             dict(counts=[1, 1], l=2, reading="half", initial_counts=[2.5, 3])),
        ),
    ),
}
# fmt: on

FILE = VectorFile(
    name="completion",
    title="§III-C: completing the active-perception mission",
    notes=("Every mission_complete case names its reading of Eq. (12) in 'reading' and as a flag (A-005).",),
    functions={
        "record_end": Function(
            {
                "D": "a distribution matrix (rows of 0/1, at most one 1 each)",
                "ended": "an agent index or a boolean mask",
            },
            "D with the rows of the ended agents set to 0 (A-011)",
        ),
        "mission_complete": Function(
            {
                "counts": "current N_w, integers >= 0",
                "l": "an integer >= 1",
                "reading": "'equation', 'example' or 'half' (A-005)",
                "initial_counts": "N_w(0) of Eq. (8), or null; required by 'example' and 'half'",
            },
            "true when the coordinated end fires",
        ),
    },
    table=TABLE,
)
