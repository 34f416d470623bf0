"""§III-C: completing the active-perception mission.

Eq. (11) records an agent's ``end`` in the distribution matrix; Eq. (12) ends every agent once the counts
say the mission is complete. The paper's equation and its worked example read Eq. (12) differently, and
the authors' companion code does a third thing; all three are offered (A-005):

- ``"equation"`` (default): complete once some N_w < l, as Eq. (12) is printed;
- ``"example"``: complete once at least l agents of one sub-environment have ended (the worked example);
- ``"half"``: complete once some sub-environment keeps fewer than half of its initial agents (the
  companion code of [1]).

Two more readings say when and where it applies: ``timing`` (A-190) — ``"next-step"`` (default, A-061:
the D of the end of the previous step decides) or ``"same-step"`` (the companion code: an ``end`` counts
at once, for the agents after it in the step's order); ``single`` (A-191) — ``"coordinated"`` (default:
Eq. (12) also in a single environment, η = 1) or ``"uncoordinated"`` (the companion's 10×3 and 20×6
scripts have no coordinated end). :func:`fixed_outcome` names a configuration whose Eq. (12) holds before
the first step, which a mission refuses unless asked (A-192).
"""

from __future__ import annotations

from typing import Any, Literal, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, check_int_array, fail
from .distribution import check_distribution_matrix

__all__ = [
    "EQ12_READINGS",
    "SINGLE",
    "TIMINGS",
    "coordinated_action",
    "coordination_applies",
    "fixed_outcome",
    "mission_complete",
    "record_end",
]

Eq12Reading = Literal["equation", "example", "half"]
EQ12_READINGS: tuple[Eq12Reading, ...] = ("equation", "example", "half")
Timing = Literal["next-step", "same-step"]
TIMINGS: tuple[Timing, ...] = ("next-step", "same-step")
Single = Literal["coordinated", "uncoordinated"]
SINGLE: tuple[Single, ...] = ("coordinated", "uncoordinated")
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
    reading: Eq12Reading = "equation",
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
    if reading not in EQ12_READINGS:
        fail("reading", reading, f"must be one of {EQ12_READINGS}")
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
    reading: Eq12Reading = "equation",
    initial_counts: ArrayLike | None = None,
) -> ActionT:
    """The action an agent executes under the coordinated end.

    Eq. (12), §III-C: a = end if the mission is complete (see :func:`mission_complete`, A-005),
    otherwise π_i(s̄_i), the action the agent's own policy chose.
    """
    complete = mission_complete(counts, l, reading=reading, initial_counts=initial_counts)
    return end_action if complete else policy_action


def coordination_applies(eta: int, single: Single | str = "coordinated") -> bool:
    """Whether Eq. (12) acts at all in a building of η sub-environments (§III-C, A-191): always under
    ``"coordinated"``; only when η > 1 under ``"uncoordinated"`` (the companion's single-environment
    scripts)."""
    eta = check_int("eta", eta, minimum=1)
    if single not in SINGLE:
        fail("single", single, f"must be one of {SINGLE}")
    return eta > 1 or single == "coordinated"


def fixed_outcome(
    initial_counts: Any,
    l: int,
    *,
    reading: Eq12Reading | str = "equation",
    single: Single | str = "coordinated",
) -> str | None:
    """Why a mission's outcome is fixed before its first decision, or None when it is not (§III-C, A-192).

    Eq. (12) under ``reading`` is evaluated on the counts N_w(0) of Eq. (8) before anyone has acted: if it
    already holds, every agent plays ``end`` in step 1 from the initial belief, which claims no room, so the
    mission fails after 1 iteration whatever the policy. Under the printed equation that is the case when
    some N_w(0) < l (e.g. 15 rooms, 3 agents, l = 2: N = [2, 1]), and so whenever l exceeds the team. The
    other readings never hold at the start. The returned text names the cause and the alternatives.
    """
    initial = _check_counts(initial_counts, "initial_counts")
    l = check_int("l", l, minimum=1)
    if not coordination_applies(initial.size, single):
        return None
    if not mission_complete(initial, l, reading=cast(Eq12Reading, reading), initial_counts=initial):
        return None
    w = int(np.argmin(initial))
    teams = f"at least {l * initial.size} agents" if l * initial.size > initial.sum() else "more agents"
    alternatives = [f"reading {other!r}" for other in EQ12_READINGS if other != reading]
    if initial.size == 1:
        alternatives.append("single='uncoordinated'")
    return (
        f"Eq. (12) under reading {reading!r} holds before the first step: sub-environment {w + 1} starts "
        f"with N_w(0) = {int(initial[w])} < l = {l} agents, so every agent would play end at step 1 and the "
        f"mission's outcome is fixed (A-192); choose {', '.join(alternatives)}, l <= {int(initial.min())}, "
        f"or {teams}, or opt in with allow_fixed_outcome=True (--allow-fixed-outcome)"
    )
