"""Ties: the check that every case whose outcome depends on a tie-break says so.

refimpl breaks the ties of ASRP's argmax (A-009) and of BM's argmax (A-041) towards the lowest index;
the paper leaves both open, so an implementation breaking them towards the highest index conforms too.
:func:`check_ties` re-runs every valid and acceptable case with the opposite rule
(:func:`highest_index_ties`); where the outcome changes, the case must carry the flag :data:`TIE_FLAG`
(so such an implementation can skip it), or, for an acceptable case, list the other outcome among its
alternatives. The generator runs it on every file; case inputs are best chosen tie-free (A-141).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any
from unittest import mock

import numpy as np

from .. import subenvironments
from ..firesearch import FireSearch
from .adapter import ReferenceAdapter
from .trace import departure

__all__ = ["TIE_FLAG", "check_ties", "highest_index_ties"]

TIE_FLAG = "argmax-lowest"


def _last_argmax(values: np.ndarray) -> int:
    return int(values.size - 1 - np.argmax(values[::-1]))


_asrp = subenvironments.asrp_action
_greedy = FireSearch.greedy_action


def _asrp_highest(q: Any, e: int) -> int:
    """ASRP with ties to the highest index (the arguments checked as :func:`asrp_action` checks them)."""
    _asrp(q, e)
    return _last_argmax(np.asarray(q, dtype=np.float64)[:e])


def _greedy_highest(model: FireSearch, belief: Any, location: int, agent: int, n_agents: int) -> int:
    """BM with ties to the highest action index."""
    return _last_argmax(model.reward(belief, location, agent, n_agents))


@contextmanager
def highest_index_ties() -> Iterator[None]:
    """Within the block, ASRP and BM break ties towards the highest index, wherever refimpl calls them
    (every loaded refimpl module that imported :func:`refimpl.subenvironments.asrp_action`)."""
    with mock.patch.object(FireSearch, "greedy_action", _greedy_highest):
        holders = [
            module
            for name, module in list(sys.modules.items())
            if name.split(".")[0] == "refimpl" and getattr(module, "asrp_action", None) is _asrp
        ]
        patches = [mock.patch.object(module, "asrp_action", _asrp_highest) for module in holders]
        for patch in patches:
            patch.start()
        try:
            yield
        finally:
            for patch in reversed(patches):
                patch.stop()


def _outcome(function: str, inputs: dict[str, Any]) -> dict[str, Any]:
    try:
        return {"output": getattr(ReferenceAdapter(), function)(**copy.deepcopy(inputs))}
    except (ValueError, TypeError) as exc:
        return {"error": type(exc).__name__}


def _recorded(outcome: dict[str, Any]) -> dict[str, Any]:
    return {"error": outcome["error"]["type"]} if "error" in outcome else {"output": outcome["output"]}


def check_ties(name: str, cases: list[dict[str, Any]]) -> None:
    """Raise ``RuntimeError`` listing every case of file ``name`` whose outcome the tie rule changes
    while it carries no :data:`TIE_FLAG` (and, if acceptable, lists no such alternative)."""
    problems = []
    with highest_index_ties():
        for case in cases:
            if case["verdict"] == "invalid" or TIE_FLAG in case["flags"]:
                continue
            other = _outcome(case["function"], case["inputs"])
            allowed = [_recorded(case)] + [_recorded(item) for item in case.get("alternatives", ())]
            if other not in allowed:
                where: Any = other
                if case["function"] == "replay_mission" and "output" in other:
                    where = departure(case["output"], other["output"])
                problems.append(
                    f"{name}: case {case['id']} changes when ties go to the highest index ({where}); "
                    f"flag it {TIE_FLAG!r} or choose tie-free inputs"
                )
    if problems:
        raise RuntimeError("\n".join(problems))
