"""§IV-A: which room a finished mission names, under each success rule (A-062, A-187).

Table I's success rate counts the missions whose named room holds the fire. The paper does not say how a
team of agents names a room; the companion code of [1] uses three different rules in its three test
scripts. The rule is a reading, ``success_rule``:

- ``"confident"`` (default, A-062): the agent of highest confidence c (largest / second largest belief
  entry, 0 when ``u`` leads) names the room of its largest entry; ties go to the lowest agent index, and
  confidences within a relative :data:`CLAIM_RTOL` of the largest tie (A-300);
- ``"unanimous"`` (``Fire_TestModel.py``, 10×3): every agent's largest entry must name the same room of
  the same sub-environment and every agent elsewhere ``u``;
- ``"unanimous-u"`` (``Fire_TestModel_POMDP20x6.py``, 20×6): the same, but an agent whose largest entry
  is ``u`` counts as agreeing — so a team in which every agent ends on ``u`` is counted as right (the
  script replaces ``u`` by the true state; a slip, kept);
- ``"scaled"`` (``Fire_TestModel_General.py``, the extension): the agent of highest ratio names the value
  of its largest entry, its ratio divided by 10 when that is ``u``; ties (within :data:`CLAIM_RTOL`,
  A-300) go to the first sub-environment, then its first agent; a named ``u`` names no room;
- ``"by-script"``: the companion profile's choice — ``"scaled"`` when η > 1, else ``"unanimous-u"`` at
  20 rooms and ``"unanimous"`` otherwise.

Largest entries are taken with the lowest index on ties (``u`` first, as ``numpy.argmax``).

Why a tolerance between agents (A-300): two agents' confidences can be equal in real numbers (both 10,
say) through different arithmetic, and then rounding alone would decide which is larger, so two correct
implementations could name different claimants (and rooms). Confidences within a relative
:data:`CLAIM_RTOL` = 1e-6 of the largest count as tied — far above the rounding of any summation order
(≈ 1e-15) and of the vectors' tolerance (rtol 1e-9, A-102) — and the conformance missions keep every
confidence clear of that boundary (:func:`claim_is_clear`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, check_probability_vector, fail
from .firesearch import FireSearch
from .pomdp import PROBABILITY_ATOL

__all__ = ["CLAIM_RTOL", "SUCCESS_RULES", "claim"]

SuccessRule = Literal["confident", "unanimous", "unanimous-u", "scaled", "by-script"]
SUCCESS_RULES: tuple[SuccessRule, ...] = ("confident", "unanimous", "unanimous-u", "scaled", "by-script")
U_SCALE = 10.0  # the extension script divides a `u`-led agent's ratio by 10
FLOAT64 = np.dtype(np.float64)
CLAIM_RTOL = 1e-6
"""Values within this relative distance of the largest tie when the claimant is chosen (A-300)."""
CLEAR_FACTOR = 10.0
"""How far the conformance missions keep their confidences from the CLAIM_RTOL boundary (A-300)."""


def first_of_largest(values: Sequence[float] | np.ndarray) -> int:
    """The first index whose value is within a relative :data:`CLAIM_RTOL` of the largest, ``values``
    non-negative (+inf allowed; only +inf ties with +inf): the claimant among agents in order (A-300)."""
    array = np.asarray(values, dtype=np.float64)
    return int(np.argmax(array >= array.max() * (1.0 - CLAIM_RTOL)))


def claim_is_clear(values: Sequence[float] | np.ndarray) -> bool:
    """Whether every value is either within CLAIM_RTOL / 10 of the largest or beyond 10 CLAIM_RTOL
    below it, so that no rounding nor any error within the vectors' tolerance moves the claim (A-300)."""
    array = np.asarray(values, dtype=np.float64)
    top = array.max()
    if not np.isfinite(top):
        return True  # only +inf ties with +inf, exactly
    gap = top - array
    return bool(np.all((gap <= top * CLAIM_RTOL / CLEAR_FACTOR) | (gap >= top * CLAIM_RTOL * CLEAR_FACTOR)))


def _ratio(b: np.ndarray) -> float:
    top, second = np.sort(b)[-1:-3:-1]
    return float("inf") if second == 0.0 else float(top / second)


def scaled_value(belief: np.ndarray) -> float:
    """The ``"scaled"`` rule's value of a belief (A-187): largest / second largest entry (+inf when the
    second is 0), divided by 10 when the largest is ``u``."""
    return _ratio(belief) / (U_SCALE if int(np.argmax(belief)) == 0 else 1.0)


def claim(
    rule: SuccessRule | str,
    models: Sequence[FireSearch],
    starts: Sequence[int],
    subenv: Sequence[int],
    local: Sequence[int],
    beliefs: Sequence[ArrayLike],
    fire_room: int,
) -> tuple[int | None, int | None]:
    """(claimant, claimed room of the building) of a finished mission under success rule ``rule``.

    ``models[w]`` and ``starts[w]`` are sub-environment w's model and first room (the blocks of Eq. (5):
    0, then each start plus its model's rooms); agent i belongs to ``subenv[i]`` as its ``local[i]``-th
    agent (every sub-environment holds agents 0, 1, … of its own, Eqs. (8)–(9)) and ends with the
    probability vector ``beliefs[i]`` over its model's states. The claimant is None for the unanimity
    rules and whenever no room is named. ``fire_room`` (a room of the building) is read only by
    ``"unanimous-u"`` when every agent ends on ``u`` (the source's slip counts that team as right, so its
    claim is the fire room).
    """
    rule, models, starts, subenv, local, beliefs, fire_room = _checked(
        rule, models, starts, subenv, local, beliefs, fire_room
    )
    if rule == "by-script":
        rule = "scaled" if len(models) > 1 else ("unanimous-u" if models[0].n_rooms == 20 else "unanimous")
    if rule == "confident":
        confidences = [models[subenv[i]].confidence(b) for i, b in enumerate(beliefs)]
        best = first_of_largest(confidences)  # ties, within CLAIM_RTOL, to the lowest agent index
        if confidences[best] == 0.0:  # every agent led by u
            return None, None
        room = models[subenv[best]].claimed_room(beliefs[best])
        assert room is not None  # a confidence > 0 means a room leads
        return best, starts[subenv[best]] + room
    tops = [int(np.argmax(b)) for b in beliefs]
    if rule == "scaled":
        order = sorted(range(len(beliefs)), key=lambda i: (subenv[i], local[i]))
        values = [scaled_value(beliefs[i]) for i in order]
        best = order[first_of_largest(values)]  # ties: the first sub-environment, then its first agent
        if tops[best] == 0:
            return best, None
        return best, starts[subenv[best]] + tops[best] - 1
    named = {(subenv[i], tops[i]) for i in range(len(beliefs)) if tops[i] != 0}
    if rule == "unanimous-u":
        if not named:
            return None, fire_room
        if len(named) == 1:
            w, top = named.pop()
            return None, starts[w] + top - 1
        return None, None
    silent = {subenv[i] for i in range(len(beliefs)) if tops[i] == 0}
    if len(named) == 1:
        w, top = next(iter(named))
        if w not in silent:
            return None, starts[w] + top - 1
    return None, None


def _checked(
    rule: Any, models: Any, starts: Any, subenv: Any, local: Any, beliefs: Any, fire_room: Any
) -> tuple[str, list[FireSearch], list[int], list[int], list[int], list[np.ndarray], int]:
    """The arguments of :func:`claim`, checked (A-187): a mission's layout (Eqs. (5), (8)–(9)) and beliefs."""
    if not isinstance(rule, str):
        fail("rule", rule, f"must be one of {SUCCESS_RULES}", TypeError)
    if rule not in SUCCESS_RULES:
        fail("rule", rule, f"must be one of {SUCCESS_RULES}")
    models = _sequence("models", models)
    if not all(isinstance(model, FireSearch) for model in models):
        fail("models", models, "must hold refimpl.firesearch.FireSearch models", TypeError)
    if not models:
        fail("models", models, "must hold one model per sub-environment, at least one")
    starts = _ints("starts", starts, len(models), "one per model")
    first = 0
    for w, model in enumerate(models):  # Eq. (5): consecutive blocks from room 0
        if starts[w] != first:
            fail("starts", starts, f"starts[{w}] must be {first}: 0, then each start plus its model's rooms")
        first += model.n_rooms
    beliefs = _sequence("beliefs", beliefs)
    subenv = _ints("subenv", subenv, len(beliefs), "one per agent of beliefs")
    local = _ints("local", local, len(beliefs), "one per agent of beliefs")
    members: list[list[int]] = [[] for _ in models]
    for i, w in enumerate(subenv):
        if not 0 <= w < len(models):
            fail("subenv", subenv, f"subenv[{i}] must name one of the {len(models)} sub-environments")
        members[w].append(local[i])
    if [] in members:  # Eqs. (8)-(9): r >= η agents, at least one in each sub-environment ...
        fail(
            "subenv",
            subenv,
            f"must give every sub-environment an agent (r >= η), none in {members.index([])}",
        )
    for w, held in enumerate(members):  # ... and there agents 0 ... N_w - 1
        if sorted(held) != list(range(len(held))):
            fail("local", local, f"sub-environment {w} must hold agents 0, 1, … once each, got {held}")
    checked = _beliefs(beliefs, [models[w].n_states for w in subenv])
    fire_room = check_int("fire_room", fire_room, minimum=0)
    if fire_room >= first:
        fail("fire_room", fire_room, f"must be a room of the building, < {first}")
    return rule, models, starts, subenv, local, checked, fire_room


def _sequence(name: str, value: Any) -> list[Any]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        fail(name, value, "must be a sequence", TypeError)
    return list(value)


def _ints(name: str, value: Any, length: int, each: str) -> list[int]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        fail(name, value, "must be a sequence of integers", TypeError)
    if (isinstance(value, np.ndarray) and value.ndim != 1) or len(value) != length:
        fail(name, value, f"must hold {length} integers ({each})")
    if all(type(v) is int for v in value):  # the mission's lists: no per-entry call
        return list(value)
    return [check_int(f"{name}[{k}]", v) for k, v in enumerate(value)]


def _beliefs(beliefs: list[Any], n_states: list[int]) -> list[np.ndarray]:
    """Each belief a probability vector of its model's n_states entries, checked in one pass when they are
    float64 arrays of the right length (as a mission's are), else one by one for the message."""
    fast = all(
        type(b) is np.ndarray and b.dtype is FLOAT64 and b.shape == (n,)
        for b, n in zip(beliefs, n_states, strict=True)
    )
    if fast:
        flat = np.concatenate(beliefs)
        with np.errstate(over="ignore", invalid="ignore"):  # huge entries: the checks below word it
            sums = np.add.reduceat(flat, np.cumsum([0, *n_states[:-1]]))
        # NaN fails the first test, inf the second
        if flat.min() >= 0.0 and np.abs(sums - 1.0).max() <= PROBABILITY_ATOL:
            return beliefs
    checked = []
    for i, (belief, n) in enumerate(zip(beliefs, n_states, strict=True)):
        with np.errstate(over="ignore"):  # a sum beyond float64 fails the check as inf
            b = check_probability_vector(f"beliefs[{i}]", belief, atol=PROBABILITY_ATOL)
        if b.size != n:
            fail(f"beliefs[{i}]", belief, f"must have its model's n_rooms + 1 = {n} entries")
        checked.append(b)
    return checked
