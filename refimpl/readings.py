"""The catalogue of readings: every open passage whose sources allow more than one behaviour, one row each
(A-180).

A :class:`Reading` row holds a reading's name, its allowed values (the first is the default and the
``paper`` profile's), the value the authors' companion code of [1] plays (the ``companion`` profile; None
for a choice the sources do not make, the consensus rule), its register entry, its scope — ``"mission"``
(an option of the mission loop), ``"model"`` (a field of :class:`refimpl.firesearch.FireSearch`),
``"summary"`` (how Table I's figures are computed) or ``"training"`` (a field of
:class:`refimpl.learning.TrainingConfig` alone) —, whether it needs retraining (``retrain``: it changes
the reward, so a learned policy sees it only through weights trained under it; BM sees it at once) and
its help text. Everything else is derived from :data:`CATALOGUE`: the mission options' choices
(:data:`refimpl.options.CHOICES`, held to the option fields by a test), the command line's flags and
``--set``, the profiles (:data:`PROFILES`, and the training profiles of
:mod:`refimpl.training_profiles`), the sensitivity study's variants, the twin's coverage and the table of
docs/case-study-model.md (held by a test). Adding a value is one entry of a row's ``values`` plus its
behaviour; adding a reading is one row, its option field (or model field) and its behaviour.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, NamedTuple

from ._validation import fail
from .completion import EQ12_READINGS, SINGLE, TIMINGS
from .consensus import ALL_ON_ONE, CONSENSUS_RULES
from .firesearch import BM_TIES, DRIFTS, END_TOURS, HOME_TOURS, MODELS_20, RANK_TIES
from .success import SUCCESS_RULES

__all__ = [
    "CATALOGUE",
    "PROFILES",
    "READINGS",
    "TRAINING_READINGS",
    "Reading",
    "check_reading",
    "checked_overrides",
    "profile",
]

Scope = Literal["model", "mission", "summary", "training"]


class Reading(NamedTuple):
    """One row of the catalogue: ``values[0]`` is the default and the paper profile's, ``companion`` the
    companion profile's (None: not a reading of the sources); ``meanings`` (one per value, or empty)
    explain values that need words."""

    name: str
    values: tuple[str, ...]
    companion: str | None
    register: str
    scope: Scope
    retrain: bool
    summary: str
    meanings: tuple[str, ...] = ()

    @property
    def paper(self) -> str:
        return self.values[0]

    @property
    def default(self) -> str:
        return self.values[0]


CATALOGUE: tuple[Reading, ...] = (
    Reading(
        "reading",
        EQ12_READINGS,
        "half",
        "A-005",
        "mission",
        False,
        "the reading of Eq. (12) that ends the mission",
        (
            "as printed: everyone ends once some sub-environment w has N_w < l agents left",
            "as the worked example: once l agents of one sub-environment have ended",
            "as the authors' code: once a sub-environment keeps fewer than half its agents",
        ),
    ),
    Reading(
        "consensus",
        CONSENSUS_RULES,
        None,
        "A-063",
        "mission",
        False,
        "how agents share beliefs",
        (
            "novelty-biased: the agents that scouted a sub-environment agree on one belief each step",
            "average consensus among those agents (Eq. (3) iterated)",
            "no exchange: every agent keeps its own belief",
        ),
    ),
    Reading("timing", TIMINGS, "same-step", "A-190", "mission", False, "Eq. (12): when an end counts"),
    Reading("single", SINGLE, "uncoordinated", "A-191", "mission", False, "whether Eq. (12) acts when η = 1"),
    Reading(
        "alignment",
        ("room", "shifted"),
        "shifted",
        "A-188",
        "mission",
        False,
        "NB consensus: the entry an agent in room k biases",
    ),
    Reading(
        "all_on_one",
        ALL_ON_ONE,
        "scaled",
        "A-189",
        "mission",
        False,
        "NB consensus when every agent stands on one entry",
    ),
    Reading("success_rule", SUCCESS_RULES, "by-script", "A-187", "mission", False, "which room a team names"),
    Reading(
        "step_cap",
        ("retire", "count-out"),
        "count-out",
        "A-193",
        "mission",
        False,
        "the step cap: when a capped agent leaves D",
    ),
    Reading(
        "fire",
        ("building", "subenvironment"),
        "subenvironment",
        "A-065",
        "mission",
        False,
        "the fire: a uniform room, or a sub-environment first",
    ),
    Reading(
        "spread",
        ("sample", "population"),
        "population",
        "A-194",
        "summary",
        False,
        "Table I's iteration std: ddof 1 or 0",
    ),
    Reading("drift", DRIFTS, "per-room", "A-183", "model", False, "the drift of u to the rooms per scout"),
    Reading(
        "rank_ties",
        RANK_TIES,
        "chained",
        "A-184",
        "model",
        True,
        "reward: rooms whose beliefs are within 1e-4",
    ),
    Reading(
        "home_tours", HOME_TOURS, "companion", "A-181", "model", True, "reward: the tour scores from home"
    ),
    Reading("end_tour", END_TOURS, "added", "A-182", "model", True, "reward: a tour term on end"),
    Reading("bm_ties", BM_TIES, "last", "A-185", "model", False, "BM: ties among maximal actions"),
    Reading("model_20", MODELS_20, "companion", "A-186", "model", True, "the companion's 20-room model"),
    # Readings of refimpl.learning.TrainingConfig alone: their values are
    # refimpl.learning's REPLAYS, NEXT_STATES and END_TARGETS (held equal by tests/test_readings.py).
    Reading("replay", ("ring", "history"), "history", "A-160", "training", True, "replay regime"),
    Reading("next_state", ("consensus", "own"), "own", "A-161", "training", True, "s′ of the Q target"),
    Reading("end_target", ("blended", "reward"), "reward", "A-240", "training", True, "the Q target at end"),
)
"""Every reading, one row each, in the order of the command line's flags and of the study."""

READINGS: tuple[Reading, ...] = tuple(
    r for r in CATALOGUE if r.companion is not None and r.scope != "training"
)
"""The readings of the sources an evaluation takes (A-180): the catalogue less the consensus rule and the
training readings."""

TRAINING_READINGS: tuple[Reading, ...] = tuple(r for r in CATALOGUE if r.scope == "training")
"""The readings of :class:`refimpl.learning.TrainingConfig` alone (A-160, A-161, A-240)."""

_BY_NAME = {reading.name: reading for reading in READINGS}

PROFILES: dict[str, dict[str, str]] = {
    "paper": {reading.name: reading.paper for reading in READINGS},
    "companion": {reading.name: reading.companion for reading in READINGS if reading.companion is not None},
}


def check_reading(name: Any, value: Any) -> str:
    """``value`` if it is an allowed value of reading ``name``; ValueError naming both otherwise."""
    if name not in _BY_NAME:
        fail("reading name", name, f"must be one of {', '.join(_BY_NAME)}")
    allowed = _BY_NAME[name].values
    if value not in allowed:
        fail(name, value, f"must be one of {allowed}")
    return str(value)


def profile(name: str = "paper", overrides: Mapping[str, str] | None = None) -> dict[str, str]:
    """Every reading's value under profile ``name`` ("paper" or "companion"), with ``overrides``
    (reading name → value, e.g. from ``--set NAME=VALUE``) applied on top; each value checked."""
    if name not in PROFILES:
        fail("profile", name, f"must be one of {', '.join(PROFILES)}")
    chosen = dict(PROFILES[name])
    for reading, value in checked_overrides(overrides).items():
        chosen[reading] = check_reading(reading, value)
    return chosen


def checked_overrides(overrides: Any) -> Mapping[str, str]:
    """``overrides`` (reading name → value) as a mapping, empty for None; a TypeError for anything else."""
    if overrides is not None and not isinstance(overrides, Mapping):
        fail("overrides", overrides, "must be a mapping of reading names to values, or None", TypeError)
    return overrides or {}


def model_readings(chosen: Mapping[str, str]) -> dict[str, str]:
    """The readings among ``chosen`` that are fields of :class:`refimpl.firesearch.FireSearch`."""
    return {name: value for name, value in chosen.items() if _BY_NAME[name].scope == "model"}
