"""distribution.json — §III-B: distributing agents over sub-environments (Eqs. (8)–(10))."""

from __future__ import annotations

from .base import Acceptable, Function, Row, Valid, VectorFile, invalid
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

TOO_FEW = ve("r", "must be >= eta")
ROBIN, EQUAL = ("round-robin",), ("r-equals-eta",)

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "agent_counts": (
        Valid("6-agents-2-subenvironments", "the worked example of §III-C: 3 + 3", dict(r=6, eta=2)),
        Valid("18x5", "18L x 5A: 3 + 2", dict(r=5, eta=2)),
        Valid("25x8", "25L x 8A: 3 + 3 + 2", dict(r=8, eta=3)),
        Valid("10x3", "the PSE: one sub-environment with 3 agents", dict(r=3, eta=1)),
        Valid("integral-floats", "r = 6.0 and eta = 2.0 are the integers 6 and 2: accepted (A-140)",
              dict(r=6.0, eta=2.0)),
        Acceptable("r-equals-eta", "one agent each; §III-B asks r > eta", (ve("r", ""),),
                   dict(r=3, eta=3), EQUAL),
        *invalid(
            ("fewer-agents", "a sub-environment would stay empty", TOO_FEW, dict(r=2, eta=3)),
            ("no-agents", "r >= 1", ve("r", "must be >= 1"), dict(r=0, eta=1)),
            ("eta-zero", "eta >= 1", ve("eta", "must be >= 1"), dict(r=3, eta=0)),
            ("float-r", "r is an integer", te("r", "must be an integer"), dict(r=2.5, eta=1)),
            ("null-eta", "eta is an integer", te("eta", "must be an integer"), dict(r=3, eta=None)),
        ),
    ),
    "distribution_matrix": (
        Valid("round-robin-7-over-3", "agents 0-2 by the initial allocation, then agents 3-6 round-robin "
              "to sub-environments 0, 1, 2, 0",
              dict(r=7, eta=3), ROBIN),
        Valid("25x8", "8 agents over 3 sub-environments", dict(r=8, eta=3), ROBIN),
        Valid("18x5", "5 agents over 2 sub-environments", dict(r=5, eta=2), ROBIN),
        Acceptable("r-equals-eta", "the initial allocation alone", (ve("r", ""),), dict(r=2, eta=2), EQUAL),
        *invalid(
            ("fewer-agents", "a sub-environment would stay empty", TOO_FEW, dict(r=1, eta=2)),
        ),
    ),
    "counts_from_matrix": (
        Valid("25x8", "the column sums of D(8, 3)",
              dict(D=[[1, 0, 0], [0, 1, 0], [0, 0, 1]] * 2 + [[1, 0, 0], [0, 1, 0]])),
        Valid("ended-rows", "all-zero rows are agents that ended",
              dict(D=[[1, 0], [0, 0], [1, 0], [0, 1], [0, 0]]), ("ended-rows",)),
        *invalid(
            ("two-ones-in-a-row", "an agent sits in one sub-environment", ve("D", "has more than one 1"),
             dict(D=[[1, 1], [0, 1]])),
            ("entry-two", "entries are 0 or 1", ve("D", "entries must be 0 or 1"), dict(D=[[2, 0]])),
            ("one-dimensional", "D is a matrix", ve("D", "must be 2-D with at least one column"),
             dict(D=[1, 0, 1])),
            ("fractional-entries", "entries are 0 or 1", ve("D", "entries must be 0 or 1"),
             dict(D=[[0.5, 0.5]])),
            ("text", "D holds numbers", te("D", "must be a 2-D array of 0/1"), dict(D="1 0")),
            ("text-entries", "D holds numbers, not strings", te("D", "must be a 2-D array of 0/1"),
             dict(D=[["1", "0"]])),
        ),
    ),
}
# fmt: on

TEAM = {
    "r": "number of agents, an integer >= eta (A-004)",
    "eta": "number of sub-environments, an integer >= 1",
}
FILE = VectorFile(
    name="distribution",
    title="§III-B: distributing agents over sub-environments",
    notes=(
        "Agents and sub-environments are 0-based; agent i sits in sub-environment i mod eta (A-010).",
        "D has one row per agent and one column per sub-environment (A-002).",
    ),
    functions={
        "agent_counts": Function(TEAM, "N_w for w = 0 … eta - 1, integers"),
        "distribution_matrix": Function(TEAM, "D: r rows of eta integers 0/1, exactly one 1 per row (A-002)"),
        "counts_from_matrix": Function(
            {"D": "a matrix of 0/1 integers with at most one 1 per row (A-011)"},
            "N_w = the column sums of D, integers (A-003)",
        ),
    },
    table=TABLE,
)
