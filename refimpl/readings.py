"""The readings: every open passage whose sources allow more than one behaviour, as data (A-180).

Each :class:`Reading` has a name, its allowed values (the first is the ``paper`` profile's), the value
the authors' companion code of [1] plays (the ``companion`` profile), its register entry, and where it
acts: ``"model"`` (a field of :class:`refimpl.firesearch.FireSearch`), ``"mission"`` (an option of the
mission loop), ``"summary"`` (how Table I's figures are computed). ``retrain`` is True when the reading
changes the reward, so that a learned policy sees it only through weights trained under it (BM sees it
at once). A study enumerates :data:`READINGS` and applies a profile or single readings with
:func:`profile`; see docs/case-study-model.md, "Readings and profiles".
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, NamedTuple

from ._validation import fail
from .completion import READINGS as EQ12_READINGS
from .completion import SINGLE, TIMINGS
from .consensus import ALL_ON_ONE
from .firesearch import BM_TIES, DRIFTS, END_TOURS, HOME_TOURS, MODELS_20, RANK_TIES
from .learning import COMPANION_REPLAY, NEXT_STATES, REPLAYS
from .success import SUCCESS_RULES

__all__ = [
    "PROFILES",
    "READINGS",
    "TRAINING_PROFILES",
    "TRAINING_READINGS",
    "Reading",
    "profile",
    "training_profile",
]

Scope = Literal["model", "mission", "summary", "training"]


class Reading(NamedTuple):
    """One selectable reading: ``values[0]`` is the paper profile's, ``companion`` the companion's."""

    name: str
    values: tuple[str, ...]
    companion: str
    register: str
    scope: Scope
    retrain: bool
    summary: str

    @property
    def paper(self) -> str:
        return self.values[0]


READINGS: tuple[Reading, ...] = (
    Reading("reading", EQ12_READINGS, "half", "A-005", "mission", False, "Eq. (12): which count ends all"),
    Reading("timing", TIMINGS, "same-step", "A-190", "mission", False, "Eq. (12): when an end counts"),
    Reading("single", SINGLE, "uncoordinated", "A-191", "mission", False, "Eq. (12) when η = 1"),
    Reading("alignment", ("room", "shifted"), "shifted", "A-188", "mission", False, "NB: room k biases"),
    Reading("all_on_one", ALL_ON_ONE, "scaled", "A-189", "mission", False, "NB when n_c = N"),
    Reading("success_rule", SUCCESS_RULES, "by-script", "A-187", "mission", False, "which room a team names"),
    Reading("step_cap", ("retire", "count-out"), "count-out", "A-193", "mission", False, "the 30-step cap"),
    Reading("fire", ("building", "subenvironment"), "subenvironment", "A-065", "mission", False, "fire draw"),
    Reading("spread", ("sample", "population"), "population", "A-194", "summary", False, "iterations' std"),
    Reading("drift", DRIFTS, "per-room", "A-183", "model", False, "u → f_k per scout"),
    Reading("rank_ties", RANK_TIES, "chained", "A-184", "model", True, "reward: rooms within 1e-4"),
    Reading("home_tours", HOME_TOURS, "companion", "A-181", "model", True, "reward: tour rows at home"),
    Reading("end_tour", END_TOURS, "added", "A-182", "model", True, "reward: tour term on end"),
    Reading("bm_ties", BM_TIES, "last", "A-185", "model", False, "BM: ties among maximal actions"),
    Reading("model_20", MODELS_20, "companion", "A-186", "model", True, "the companion's 20-room model"),
)
_BY_NAME = {reading.name: reading for reading in READINGS}

PROFILES: dict[str, dict[str, str]] = {
    "paper": {reading.name: reading.paper for reading in READINGS},
    "companion": {reading.name: reading.companion for reading in READINGS},
}


TRAINING_READINGS: tuple[Reading, ...] = (
    Reading("replay", REPLAYS, "history", "A-160", "training", True, "replay regime"),
    Reading("next_state", NEXT_STATES, "own", "A-161", "training", True, "s′ of the Q target"),
)
"""Readings of :class:`refimpl.learning.TrainingConfig` (the train engineer's fields, A-160, A-161)."""

TRAINING_PROFILES: dict[str, dict[str, Any]] = {
    "paper": {reading.name: reading.paper for reading in TRAINING_READINGS},
    "companion": {"next_state": "own", **COMPANION_REPLAY},  # 256 samples, 512 full-batch steps
}


def training_profile(name: str = "paper", overrides: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The :class:`refimpl.learning.TrainingConfig` keywords of training profile ``name`` with
    ``overrides`` (reading name → value) applied, each checked. The reward readings of :data:`READINGS`
    do not reach training (TrainingConfig has no model readings yet)."""
    if name not in TRAINING_PROFILES:
        fail("profile", name, f"must be one of {', '.join(TRAINING_PROFILES)}")
    chosen = dict(TRAINING_PROFILES[name])
    by_name = {reading.name: reading for reading in TRAINING_READINGS}
    for reading, value in _checked_overrides(overrides).items():
        if reading not in by_name:
            fail("reading name", reading, f"must be one of {', '.join(by_name)} for training")
        if value not in by_name[reading].values:
            fail(reading, value, f"must be one of {by_name[reading].values}")
        chosen[reading] = value
    return chosen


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
    for reading, value in _checked_overrides(overrides).items():
        chosen[reading] = check_reading(reading, value)
    return chosen


def _checked_overrides(overrides: Any) -> Mapping[str, str]:
    if overrides is not None and not isinstance(overrides, Mapping):
        fail("overrides", overrides, "must be a mapping of reading names to values, or None", TypeError)
    return overrides or {}


def model_readings(chosen: Mapping[str, str]) -> dict[str, str]:
    """The readings among ``chosen`` that are fields of :class:`refimpl.firesearch.FireSearch`."""
    return {name: value for name, value in chosen.items() if _BY_NAME[name].scope == "model"}
