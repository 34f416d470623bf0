"""§II-C: belief consensus, Eq. (3), and the novelty-biased (NB) rule of the case study.

Beliefs of N agents are the rows of an (N, S) array; every row is a probability vector.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np

from refimpl._validation import check_int, check_probability_vector, check_real_array, fail
from refimpl.pomdp import PROBABILITY_ATOL
from refimpl.products import weighted_sums

__all__ = [
    "ALL_ON_ONE",
    "CONSENSUS_RULES",
    "FOCUS_WEIGHT",
    "Consensus",
    "ConsensusResult",
    "average_consensus",
    "consensus_step",
    "member_gain",
    "novelty_biased_consensus",
]


class ConsensusResult(NamedTuple):
    """Outcome of :func:`average_consensus` (A-027)."""

    beliefs: np.ndarray
    """(N, S) beliefs after the last iteration."""
    iterations: int
    """Number of consensus steps applied."""
    converged: bool
    """True iff the stopping rule was met within ``max_iter`` steps."""


def _check_beliefs(beliefs: Any) -> np.ndarray:
    """(N, S) array, N >= 1, S >= 1, every row a probability vector."""
    array = check_real_array("beliefs", beliefs, ndim=2)
    if array.shape[0] == 0:
        fail("beliefs", beliefs, "must hold at least one agent (row)")
    for i, row in enumerate(array):
        check_probability_vector(f"beliefs[{i}]", row, atol=PROBABILITY_ATOL)
    return array


def _check_adjacency(adjacency: Any, n_agents: int) -> np.ndarray:
    """(N, N) bool array with a False diagonal; ``adjacency[i, j]`` means j ∈ N_i."""
    array = np.asarray(adjacency)
    if array.dtype != bool:
        fail("adjacency", adjacency, f"must be a bool array, got dtype {array.dtype}", TypeError)
    if array.shape != (n_agents, n_agents):
        fail("adjacency", adjacency, f"must have shape (N, N)=({n_agents}, {n_agents}), got {array.shape}")
    if np.any(np.diagonal(array)):
        fail("adjacency", adjacency, "diagonal must be False (an agent is not its own neighbour)")
    return array


def _check_alpha(alpha: Any, adjacency: np.ndarray) -> np.ndarray:
    """Edge weights α_ij = alpha[i, j] on j ∈ N_i (0 elsewhere); each row of them sums to <= 1."""
    array = check_real_array("alpha", alpha, ndim=2)
    if array.shape != adjacency.shape:
        fail("alpha", alpha, f"must have the shape of adjacency {adjacency.shape}, got {array.shape}")
    if np.any(array < 0):
        fail("alpha", alpha, "entries must be >= 0")
    weights = np.where(adjacency, array, 0.0)
    totals = weights.sum(axis=1)
    if np.any(totals > 1.0 + PROBABILITY_ATOL):
        i = int(np.argmax(totals))
        fail(
            "alpha",
            alpha,
            f"the weights on each agent's neighbours must sum to <= 1 (within {PROBABILITY_ATOL:g}); "
            f"agent {i} has {float(totals[i])!r}",
        )
    return weights


def _real_scalar(name: str, value: Any) -> float:
    return float(check_real_array(name, value, ndim=0))


def _step(beliefs: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """b_i + Σ_j w_ij (b_j − b_i), computed as the convex combination (1 − Σ_j w_ij) b_i + Σ_j w_ij b_j.

    Every coefficient is >= 0, so entries stay >= 0 in floating point. A row sum above 1 by no
    more than the tolerance gives the agent's own weight 0 (A-026).
    """
    own = np.maximum(1.0 - weights.sum(axis=1), 0.0)
    return own[:, None] * beliefs + weighted_sums(weights, beliefs)


def consensus_step(beliefs: Any, alpha: Any, adjacency: Any) -> np.ndarray:
    """One consensus step b_i(k+1) = b_i(k) + Σ_{j∈N_i} α_ij(k) [b_j(k) − b_i(k)]; Eq. (3), §II-C.

    ``beliefs`` (N, S), ``alpha`` (N, N) non-negative, ``adjacency`` (N, N) bool with
    N_i = {j : adjacency[i, j]} and a False diagonal; entries of ``alpha`` off the edges are unused.
    Requires Σ_{j∈N_i} α_ij <= 1, so each new belief is a convex combination of old ones.
    Eq. (3) as printed lacks the term b_i(k) (A-025); constraints A-026.
    """
    b = _check_beliefs(beliefs)
    neighbours = _check_adjacency(adjacency, b.shape[0])
    return _step(b, _check_alpha(alpha, neighbours))


def member_gain(n_members: int) -> float:
    """The gain α of the average consensus among the ``n_members`` >= 2 agents of a sub-environment that
    observed a step, every one hearing every other: min(0.05, 0.5 / (n − 1)), so that α × degree < 1 for
    any team (A-063). Both engines of a mission take it from here."""
    n = check_int("n_members", n_members, minimum=2)
    return min(0.05, 0.5 / (n - 1))


def average_consensus(
    beliefs: Any,
    adjacency: Any,
    *,
    gain: float = 0.05,
    tol: float = 3e-5,
    max_iter: int = 10_000,
    drop_probability: float = 0.0,
    rng: np.random.Generator | None = None,
) -> ConsensusResult:
    """Iterate Eq. (3) with α_ij = ``gain`` on every edge until it settles; §II-C, A-025…A-028.

    Each iteration applies one step; the run stops after the first step in which no component would
    change by more than ``tol`` with every message delivered (A-027, A-028). Requires gain > 0,
    gain · max_degree < 1, tol >= 0, max_iter >= 1. With ``drop_probability`` p > 0 each directed
    message j → i is lost independently with probability p per iteration (draws from ``rng``, one
    (N, N) uniform array per iteration) and contributes nothing. Without drops and with a symmetric
    ``adjacency`` the column means are preserved, so a connected graph converges to the mean belief.
    No renormalisation is applied. Returns a :class:`ConsensusResult`; ``converged`` is False when
    ``max_iter`` steps did not meet the rule.
    """
    b = _check_beliefs(beliefs)
    neighbours = _check_adjacency(adjacency, b.shape[0])
    gain_value = _check_gain(gain, neighbours)
    tolerance = _real_scalar("tol", tol)
    if tolerance < 0:
        fail("tol", tol, "must be >= 0")
    iterations = check_int("max_iter", max_iter, minimum=1)
    p = _check_drop(drop_probability, rng)
    full = gain_value * neighbours
    for k in range(1, iterations + 1):
        everything_delivered = _step(b, full)
        settled = float(np.max(np.abs(everything_delivered - b))) <= tolerance
        if p == 0.0 or rng is None:  # rng is set whenever p > 0 (_check_drop)
            b = everything_delivered
        else:
            b = _step(b, gain_value * (neighbours & (rng.random(neighbours.shape) >= p)))
        if settled:
            return ConsensusResult(b, k, True)
    return ConsensusResult(b, iterations, False)


def _check_gain(gain: Any, neighbours: np.ndarray) -> float:
    value = _real_scalar("gain", gain)
    if value <= 0:
        fail("gain", gain, "must be > 0")
    max_degree = int(neighbours.sum(axis=1).max())
    if value * max_degree >= 1:
        fail("gain", gain, f"gain * max_degree must be < 1; max_degree={max_degree}")
    return value


def _check_drop(drop_probability: Any, rng: Any) -> float:
    p = _real_scalar("drop_probability", drop_probability)
    if not 0.0 <= p < 1.0:
        fail("drop_probability", drop_probability, "must lie in [0, 1)")
    if rng is not None and not isinstance(rng, np.random.Generator):
        fail("rng", rng, "must be a numpy.random.Generator or None", TypeError)
    if p > 0 and rng is None:
        fail("rng", rng, f"is required when drop_probability > 0 (got {p!r})", TypeError)
    return p


ALL_ON_ONE = ("mean", "scaled")  # readings of a component every agent stands on

FOCUS_WEIGHT = 0.8
"""The NB rule's weight on the agents that stand on a component (A-029): the one value of every engine."""

Consensus = Literal["nb", "average", "none"]
CONSENSUS_RULES: tuple[Consensus, ...] = ("nb", "average", "none")
"""The rules the agents of a sub-environment share beliefs by (A-063): novelty-biased, the average
consensus of Eq. (3) iterated, or no exchange."""


def novelty_biased_consensus(
    beliefs: Any, components: Any, *, focus_weight: float = FOCUS_WEIGHT, all_on_one: str = "mean"
) -> np.ndarray:
    """Common belief by the novelty-biased (NB) rule as the companion code of [1] runs it; §II-C, A-029.

    ``beliefs`` (N, S) of the agents that observed this step; ``components[i]`` is the belief
    component agent i stands on (the component of the room it just scouted), or -1 for none. The
    caller maps rooms to components (the companion code misaligns them by one, A-188). For each
    component c with n_c agents on it: if 1 <= n_c < N, weight focus_weight / n_c on each of their
    values and (1 − focus_weight) / (N − n_c) on each other agent's; if n_c = 0, the plain mean; if
    n_c = N, the plain mean (``all_on_one="mean"``) or, as the companion code computes it,
    focus_weight × the mean (``"scaled"``, A-189). The result is normalised to sum 1. With N = 1 the
    belief is returned unchanged. Requires 0 < focus_weight < 1. Returns the common belief (S,).
    """
    b = _check_beliefs(beliefs)
    on = _check_components(components, b.shape)
    w = _real_scalar("focus_weight", focus_weight)
    if not 0.0 < w < 1.0:
        fail("focus_weight", focus_weight, "must lie in (0, 1)")
    if all_on_one not in ALL_ON_ONE:
        fail("all_on_one", all_on_one, f"must be one of {ALL_ON_ONE}")
    n_agents, n_components = b.shape
    if n_agents == 1:
        return b[0].copy()
    common = np.empty(n_components)
    for c in range(n_components):
        standing = on == c
        n_c = int(standing.sum())
        if n_c == n_agents and all_on_one == "scaled":
            common[c] = (w / n_c) * b[:, c].sum()  # every agent gets w / n_c; the 0.2 branch never runs
        elif n_c in (0, n_agents):
            common[c] = b[:, c].mean()
        else:
            weights = np.where(standing, w / n_c, (1.0 - w) / (n_agents - n_c))
            common[c] = np.sum(weights * b[:, c])  # numpy's pairwise sum, not a BLAS dot
    return common / common.sum()


def _check_components(components: Any, shape: tuple[int, int]) -> np.ndarray:
    """(N,) integer array with entries in [-1, S − 1]."""
    array = np.asarray(components)
    if array.dtype == bool or not np.issubdtype(array.dtype, np.integer):
        fail("components", components, f"must be an array of integers, got dtype {array.dtype}", TypeError)
    if array.shape != (shape[0],):
        fail("components", components, f"must have shape (N,)=({shape[0]},), got {array.shape}")
    if np.any((array < -1) | (array >= shape[1])):
        fail("components", components, f"entries must lie in [-1, S - 1] with S={shape[1]} (-1 = none)")
    return array
