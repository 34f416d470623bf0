"""consensus.json — §II-C: belief consensus (Eq. (3)) and the novelty-biased rule."""

from __future__ import annotations

from .base import Function, Row, Valid, VectorFile, invalid
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

THREE = [[0.6, 0.3, 0.1], [0.2, 0.5, 0.3], [0.1, 0.1, 0.8]]
TWO = [[0.5, 0.5], [0.2, 0.8]]
PATH = [[False, True, False], [True, False, True], [False, True, False]]
COMPLETE = [[False, True, True], [True, False, True], [True, True, False]]
PAIR, HALF = [[False, True], [True, False]], [[0.0, 0.5], [0.5, 0.0]]
OWN, STOP, RULE = ("eq3-own-term",), ("eq3-own-term", "consensus-stop"), ("nb-rule",)
AVERAGING = dict(beliefs=THREE, adjacency=COMPLETE, gain=0.05, tol=3e-5)

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "consensus_step": (
        Valid("path-graph", "agents 0 - 1 - 2, weight 0.25 on each edge",
              dict(beliefs=THREE, alpha=[[0.0, 0.25, 0.25]] * 3, adjacency=PATH), OWN),
        Valid("directed-weights", "agent 0 listens to 1 and 2 with different weights, 1 to 0, 2 to nobody",
              dict(beliefs=THREE, alpha=[[0.0, 0.5, 0.125], [0.3, 0.0, 0.0], [0.9, 0.9, 0.0]],
                   adjacency=[[False, True, True], [True, False, False], [False, False, False]]), OWN),
        Valid("full-weight", "neighbour weights summing to 1 leave no own weight",
              dict(beliefs=TWO, alpha=[[0.0, 1.0], [1.0, 0.0]], adjacency=PAIR), OWN),
        Valid("more-components-than-agents", "two agents, three belief components: N and S differ",
              dict(beliefs=THREE[:2], alpha=[[0.0, 0.25], [0.5, 0.0]], adjacency=PAIR), OWN),
        *invalid(
            ("weights-above-one", "an agent's neighbour weights sum to <= 1", ve("alpha", "must sum to <= 1"),
             dict(beliefs=THREE, alpha=[[0.0, 0.6, 0.6]] * 3, adjacency=COMPLETE)),
            ("self-loop", "an agent is not its own neighbour", ve("adjacency", "diagonal must be False"),
             dict(beliefs=TWO, alpha=HALF, adjacency=[[True, True], [True, False]])),
            ("integer-adjacency", "adjacency holds booleans", te("adjacency", "must be a bool array"),
             dict(beliefs=TWO, alpha=HALF, adjacency=[[0, 1], [1, 0]])),
            ("belief-not-normalised", "every row is a probability vector", ve("beliefs", "must sum to 1"),
             dict(beliefs=[[0.5, 0.5], [0.5, 0.6]], alpha=HALF, adjacency=PAIR)),
            ("empty-belief", "a belief has at least one component", ve("beliefs", "must not be empty"),
             dict(beliefs=[[]], alpha=[[0.0]], adjacency=[[False]])),
            ("text-beliefs", "beliefs hold numbers", te("beliefs", "must be an array of real numbers"),
             dict(beliefs=[["0.5", "0.5"], ["0.5", "0.5"]], alpha=HALF, adjacency=PAIR)),
            ("text-alpha", "alpha holds numbers", te("alpha", "must be an array of real numbers"),
             dict(beliefs=TWO, alpha=[["0", "0.5"], ["0.5", "0"]], adjacency=PAIR)),
        ),
    ),
    "average_consensus": (
        Valid("complete-graph", "the case study's gain 0.05 and tolerance 3e-5 on three agents (A-025–A-027)",
              dict(**AVERAGING, max_iter=10000), STOP),
        Valid("max-iter", "three steps do not settle", dict(**AVERAGING, max_iter=3), STOP),
        Valid("tol-zero-agreed", "agents that agree already settle after one step even with tol = 0",
              dict(beliefs=[[0.5, 0.5], [0.5, 0.5]], adjacency=PAIR, gain=0.25, tol=0.0, max_iter=5), STOP),
        Valid("two-components", "agents {0, 1} and {2} agree separately",
              dict(beliefs=THREE,
                   adjacency=[[False, True, False], [True, False, False], [False, False, False]],
                   gain=0.2, tol=1e-6, max_iter=1000), STOP),
        *invalid(
            ("gain-too-large", "gain * max_degree < 1", ve("gain", "gain * max_degree must be < 1"),
             dict(AVERAGING, gain=0.5, max_iter=10)),
            ("gain-zero", "gain > 0", ve("gain", "must be > 0"), dict(AVERAGING, gain=0.0, max_iter=10)),
            ("negative-tol", "tol >= 0", ve("tol", "must be >= 0"), dict(AVERAGING, tol=-1.0, max_iter=10)),
            ("max-iter-zero", "max_iter >= 1", ve("max_iter", "must be >= 1"), dict(AVERAGING, max_iter=0)),
            ("text-gain", "gain is a number", te("gain", "must be an array of real numbers"),
             dict(AVERAGING, gain="0.05", max_iter=10)),
            ("text-tol", "tol is a number", te("tol", "must be an array of real numbers"),
             dict(AVERAGING, tol="3e-5", max_iter=10)),
        ),
    ),
    "novelty_biased_consensus": (
        Valid("different-rooms", "agents on components 1 and 2: weight 0.8 on the own value there",
              dict(beliefs=[[0.4, 0.3, 0.2, 0.1], [0.5, 0.1, 0.3, 0.1]], components=[1, 2], focus_weight=0.8),
              RULE),
        Valid("shared-room", "agents 0 and 1 on component 2, agent 2 on component 3",
              dict(beliefs=[[0.4, 0.2, 0.2, 0.2], [0.3, 0.3, 0.3, 0.1], [0.1, 0.2, 0.3, 0.4]],
                   components=[2, 2, 3], focus_weight=0.8), RULE),
        Valid("all-on-one", "every agent on component 1: the plain mean there too",
              dict(beliefs=[[0.5, 0.5, 0.0], [0.2, 0.4, 0.4]], components=[1, 1], focus_weight=0.8), RULE),
        Valid("nobody-on-a-component", "components -1: the plain mean everywhere",
              dict(beliefs=[[0.5, 0.5, 0.0], [0.2, 0.4, 0.4]], components=[-1, -1], focus_weight=0.8), RULE),
        Valid("single-agent", "one agent keeps its belief",
              dict(beliefs=[[0.25, 0.5, 0.25]], components=[1], focus_weight=0.8), RULE),
        *invalid(
            ("focus-weight-one", "0 < focus_weight < 1", ve("focus_weight", "must lie in (0, 1)"),
             dict(beliefs=TWO, components=[0, 1], focus_weight=1.0)),
            ("focus-weight-zero", "0 < focus_weight < 1", ve("focus_weight", "must lie in (0, 1)"),
             dict(beliefs=TWO, components=[0, 1], focus_weight=0.0)),
            ("component-below-minus-one", "-1 is the lowest component (none)",
             ve("components", "entries must lie in [-1, S - 1]"),
             dict(beliefs=TWO, components=[-2, 0], focus_weight=0.8)),
            ("component-out-of-range", "components lie in -1 … S - 1",
             ve("components", "entries must lie in [-1, S - 1]"),
             dict(beliefs=TWO, components=[0, 2], focus_weight=0.8)),
            ("float-components", "components are integers (0.5 is not)",
             te("components", "must be an array of integers"),
             dict(beliefs=TWO, components=[0.5, 1.0], focus_weight=0.8)),
            ("text-focus-weight", "focus_weight is a number",
             te("focus_weight", "must be an array of real numbers"),
             dict(beliefs=TWO, components=[0, 1], focus_weight="0.8")),
        ),
    ),
}
# fmt: on

BELIEFS = "N rows, each a probability vector"
ADJACENCY = "N x N booleans with a false diagonal; adjacency[i][j]: j is a neighbour of i"
FILE = VectorFile(
    name="consensus",
    title="§II-C: belief consensus and the novelty-biased rule",
    notes=("Message drops of average consensus need a random stream, so no vector covers them.",),
    functions={
        "consensus_step": Function(
            {
                "beliefs": BELIEFS,
                "alpha": "N x N weights >= 0, used on edges only; each row's used weights sum to <= 1",
                "adjacency": ADJACENCY,
            },
            "b_i + sum_j alpha_ij (b_j - b_i) for every agent, N rows (A-025)",
        ),
        "average_consensus": Function(
            {
                "beliefs": BELIEFS,
                "adjacency": ADJACENCY,
                "gain": "alpha on every edge, > 0, gain * max degree < 1",
                "tol": "stopping tolerance >= 0",
                "max_iter": "an integer >= 1",
            },
            '{"beliefs": N rows, "iterations": steps applied, "converged": rule met} (A-027, A-028)',
        ),
        "novelty_biased_consensus": Function(
            {
                "beliefs": "N rows of the agents that observed, each a probability vector",
                "components": "per agent the belief component it stands on, or -1",
                "focus_weight": "0 < w < 1",
            },
            "the common belief, normalised (A-029)",
        ),
    },
    table=TABLE,
)
