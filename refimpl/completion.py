"""§III-C: completing the active-perception mission.

Eq. (11) records an agent's ``end`` in the distribution matrix; Eq. (12) ends every agent once the counts
say the mission is complete. The paper's equation and its worked example read Eq. (12) differently, and
the authors' companion code does a third thing; all three are offered (A-005):

- ``"equation"`` (default): complete once some N_w < l, as Eq. (12) is printed;
- ``"example"``: complete once at least l agents of one sub-environment have ended (the worked example);
- ``"half"``: complete once some sub-environment keeps fewer than half of its initial agents (the
  companion code of [1]).
"""

from __future__ import annotations

from typing import Any, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, check_int_array, fail
from .distribution import check_distribution_matrix

__all__ = ["READINGS", "coordinated_action", "mission_complete", "record_end"]

Reading = Literal["equation", "example", "half"]
READINGS: tuple[Reading, ...] = ("equation", "example", "half")
ActionT = TypeVar("ActionT")


def record_end(D: ArrayLike, ended: ArrayLike | int) -> np.ndarray:
    """Distribution matrix after agents execute ``end``.

    Eq. (11), §III-C: d_iw = 0 once agent i has executed ``end``, so N_w drops by one. Returns a new int8
    matrix with the rows of the ended agents set to 0; D itself is not changed. ``ended`` is a boolean mask
    of length r or one agent index 0 … r − 1. Ending an agent that has already ended changes nothing (A-011).
    """
    matrix = check_distribution_matrix(D)
    r = matrix.shape[0]
    if isinstance(ended, (bool, np.bool_)):
        fail(
            "ended",
            ended,
            "must be a boolean mask over agents or an agent index, not a bool",
            TypeError,
        )
    if isinstance(ended, (int, np.integer)):
        index = check_int("ended", ended, minimum=0)
        if index >= r:
            fail("ended", index, f"must be an agent index < r = {r}")
        mask = np.zeros(r, dtype=bool)
        mask[index] = True
    else:
        mask = np.asarray(ended)
        if mask.dtype != bool:
            fail(
                "ended",
                ended,
                f"must be a boolean mask or an int, got dtype {mask.dtype}",
                TypeError,
            )
        if mask.shape != (r,):
            fail("ended", ended, f"mask must have shape ({r},), got {mask.shape}")
    matrix[mask] = 0
    return matrix


def _check_counts(counts: Any, name: str) -> np.ndarray:
    array = check_int_array(name, counts)  # range checked before the cast: no uint64 wraps
    if array.ndim != 1 or array.size == 0:
        fail(name, counts, f"must be 1-D and non-empty, got shape {array.shape}")
    if np.any(array < 0):
        fail(name, counts, "entries must be >= 0")
    return array


def mission_complete(
    counts: ArrayLike,
    l: int,
    *,
    reading: Reading = "equation",
    initial_counts: ArrayLike | None = None,
) -> bool:
    """Whether the coordinated end of Eq. (12) fires.

    Eq. (12), §III-C, the condition under which every agent plays ``end`` (A-005):

    - ``"equation"``: ∃ w: N_w < l;
    - ``"example"``:  ∃ w: N_w(0) − N_w ≥ l (l agents of sub-environment w have ended);
    - ``"half"``:     ∃ w: N_w < N_w(0) / 2.

    ``counts`` holds the current N_w (Eq. (10)); ``initial_counts`` the counts N_w(0) at the start
    (Eq. (8)), required by ``"example"`` and ``"half"``, same length, elementwise >= ``counts``. l ≥ 1.
    Each reading is monotone: once true, it stays true as more agents end.
    """
    counts = _check_counts(counts, "counts")
    l = check_int("l", l, minimum=1)
    if reading not in READINGS:
        fail("reading", reading, f"must be one of {READINGS}")
    if reading == "equation":
        return bool(np.any(counts < l))
    if initial_counts is None:
        fail("initial_counts", None, f"is required by reading {reading!r}")
    initial = _check_counts(initial_counts, "initial_counts")
    if initial.shape != counts.shape:
        fail("initial_counts", initial_counts, f"must have the shape of counts {counts.shape}")
    if np.any(counts > initial):
        fail("counts", counts, "must be <= initial_counts elementwise: agents only ever end")
    if reading == "example":
        return bool(np.any(initial - counts >= l))
    return bool(np.any(2 * counts < initial))


def coordinated_action(
    policy_action: ActionT,
    counts: ArrayLike,
    l: int,
    end_action: ActionT,
    *,
    reading: Reading = "equation",
    initial_counts: ArrayLike | None = None,
) -> ActionT:
    """The action an agent executes under the coordinated end.

    Eq. (12), §III-C: a = end if the mission is complete (see :func:`mission_complete`, A-005),
    otherwise π_i(s̄_i), the action the agent's own policy chose.
    """
    complete = mission_complete(counts, l, reading=reading, initial_counts=initial_counts)
    return end_action if complete else policy_action
