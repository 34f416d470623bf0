"""§III-A: the Policy Scope Environment, sub-environments and the Action-Space Reduced Policy.

Eqs. (4)–(7). A policy trained in the PSE (Δ_S states, Δ_A actions, Eq. (4)) is reused in a larger
environment by cutting it into η sub-environments of Δ_S states (Eq. (5)); in a sub-environment with fewer
actions than the PSE, the policy only chooses among its first ``e`` outputs (ASRP, Eqs. (6)–(7)).

Indices are 0-based: the paper's sub-environment w = 1 … η is ``w - 1`` here, and its action j = 1 … e
is ``j - 1``. In the case study a "state" of Eq. (5) is a room (A-013).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._validation import check_int, check_real_array, fail

__all__ = ["asrp_action", "num_subenvironments", "partition_states"]


def num_subenvironments(dim_s_env: int, delta_s: int) -> int:
    """Number of sub-environments η.

    Eq. (5), §III-A: η = ceil(dim(S_env) / Δ_S).

    ``dim_s_env`` and ``delta_s`` are integers >= 1. An environment no larger than the PSE gives η = 1
    (A-013: sizes count rooms in the case study).
    """
    dim_s_env = check_int("dim_s_env", dim_s_env, minimum=1)
    delta_s = check_int("delta_s", delta_s, minimum=1)
    return -(-dim_s_env // delta_s)


def partition_states(dim_s_env: int, delta_s: int) -> list[range]:
    """The sub-environments of §III-A as consecutive ranges of state indices.

    §III-A with Eq. (5): the states 0 … dim_s_env − 1 are cut, in order, into η blocks of ``delta_s``
    states; only the last block may be smaller, with dim_s_env mod Δ_S states when that is not 0.
    """
    eta = num_subenvironments(dim_s_env, delta_s)
    return [range(w * delta_s, min((w + 1) * delta_s, dim_s_env)) for w in range(eta)]


def asrp_action(q: Sequence[float] | np.ndarray, e: int) -> int:
    """Action of the Action-Space Reduced Policy.

    Eqs. (6)–(7), §III-A: a = argmax_{1 ≤ j ≤ e} q_j, where e = dim(A_env) is the number of actions of the
    (sub-)environment. Returns the 0-based index of the largest of ``q[0:e]``; ties go to the lowest index
    (A-009). ``q`` is a 1-D finite array of the policy's action values; 1 ≤ e ≤ len(q). Eq. (6) asks
    e < Δ_A; e = len(q) is accepted and gives the unrestricted argmax (A-012). The ``end`` action must sit
    among the first outputs for the truncation to keep it (A-007).
    """
    q = check_real_array("q", q, ndim=1)
    if q.size == 0:
        fail("q", q, "must hold at least one action value")
    e = check_int("e", e, minimum=1)
    if e > q.size:
        fail("e", e, f"must be <= len(q) = {q.size}")
    return int(np.argmax(q[:e]))
