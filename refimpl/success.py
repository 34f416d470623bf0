"""§IV-A: which room a finished mission names, under each success rule (A-062, A-187).

Table I's success rate counts the missions whose named room holds the fire. The paper does not say how a
team of agents names a room; the companion code of [1] uses three different rules in its three test
scripts. The rule is a reading, ``success_rule``:

- ``"confident"`` (default, A-062): the agent of highest confidence c (largest / second largest belief
  entry, 0 when ``u`` leads) names the room of its largest entry; ties go to the lowest agent index;
- ``"unanimous"`` (``Fire_TestModel.py``, 10×3): every agent's largest entry must name the same room of
  the same sub-environment and every agent elsewhere ``u``;
- ``"unanimous-u"`` (``Fire_TestModel_POMDP20x6.py``, 20×6): the same, but an agent whose largest entry
  is ``u`` counts as agreeing — so a team in which every agent ends on ``u`` is counted as right (the
  script replaces ``u`` by the true state; a slip, kept);
- ``"scaled"`` (``Fire_TestModel_General.py``, the extension): the agent of highest ratio names the value
  of its largest entry, its ratio divided by 10 when that is ``u``; ties go to the first sub-environment,
  then its first agent; a named ``u`` names no room;
- ``"by-script"``: the companion profile's choice — ``"scaled"`` when η > 1, else ``"unanimous-u"`` at
  20 rooms and ``"unanimous"`` otherwise.

Largest entries are taken with the lowest index on ties (``u`` first, as ``numpy.argmax``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from ._validation import fail
from .firesearch import FireSearch

__all__ = ["SUCCESS_RULES", "claim"]

SuccessRule = Literal["confident", "unanimous", "unanimous-u", "scaled", "by-script"]
SUCCESS_RULES: tuple[SuccessRule, ...] = ("confident", "unanimous", "unanimous-u", "scaled", "by-script")
U_SCALE = 10.0  # the extension script divides a `u`-led agent's ratio by 10


def _ratio(b: np.ndarray) -> float:
    top, second = np.sort(b)[-1:-3:-1]
    return float("inf") if second == 0.0 else float(top / second)


def claim(
    rule: SuccessRule | str,
    models: Sequence[FireSearch],
    starts: Sequence[int],
    subenv: Sequence[int],
    local: Sequence[int],
    beliefs: Sequence[np.ndarray],
    fire_room: int,
) -> tuple[int | None, int | None]:
    """(claimant, claimed room of the building) of a finished mission under success rule ``rule``.

    ``models[w]`` and ``starts[w]`` are sub-environment w's model and first room; agent i belongs to
    ``subenv[i]`` as its ``local[i]``-th agent and ends with ``beliefs[i]``. The claimant is None for the
    unanimity rules and whenever no room is named. ``fire_room`` is read only by ``"unanimous-u"`` when
    every agent ends on ``u`` (the source's slip counts that team as right, so its claim is the fire room).
    """
    if rule not in SUCCESS_RULES:
        fail("success_rule", rule, f"must be one of {SUCCESS_RULES}")
    if rule == "by-script":
        rule = "scaled" if len(models) > 1 else ("unanimous-u" if models[0].n_rooms == 20 else "unanimous")
    if rule == "confident":
        best, best_confidence = None, 0.0
        for i, b in enumerate(beliefs):
            confidence = models[subenv[i]].confidence(b)
            if confidence > best_confidence:
                best, best_confidence = i, confidence
        if best is None:
            return None, None
        room = models[subenv[best]].claimed_room(beliefs[best])
        assert room is not None  # a confidence > 0 means a room leads
        return best, starts[subenv[best]] + room
    tops = [int(np.argmax(b)) for b in beliefs]
    if rule == "scaled":
        order = sorted(range(len(beliefs)), key=lambda i: (subenv[i], local[i]))
        best = order[0]
        best_value = -1.0
        for i in order:  # strictly greater: the first sub-environment, then its first agent, on ties
            value = _ratio(beliefs[i]) / (U_SCALE if tops[i] == 0 else 1.0)
            if value > best_value:
                best, best_value = i, value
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
