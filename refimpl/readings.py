"""The readings: every open passage whose sources allow more than one behaviour, as data (A-180).

Each :class:`Reading` has a name, its allowed values (the first is the ``paper`` profile's), the value
the authors' companion code of [1] plays (the ``companion`` profile), its register entry, and where it
acts: ``"model"`` (a field of :class:`refimpl.firesearch.FireSearch`), ``"mission"`` (an option of the
mission loop), ``"summary"`` (how Table I's figures are computed). ``retrain`` is True when the reading
changes the reward, so that a learned policy sees it only through weights trained under it (BM sees it
at once). Training takes the ``retrain`` readings and ``drift`` (A-241) and the NB consensus readings
(A-280) as fields of :class:`refimpl.learning.TrainingConfig` beside its own readings
(:data:`TRAINING_READINGS`), with its profiles (:data:`TRAINING_PROFILES`, and a scenario's own settings,
:data:`SCENARIO_TRAINING`). A study enumerates :data:`READINGS` and applies a profile or single readings
with :func:`profile`; see docs/case-study-model.md, "Readings and profiles".
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, Literal, NamedTuple

from ._validation import check_int, fail
from .completion import READINGS as EQ12_READINGS
from .completion import SINGLE, TIMINGS
from .consensus import ALL_ON_ONE
from .firesearch import BM_TIES, DRIFTS, END_TOURS, HOME_TOURS, MODELS_20, RANK_TIES
from .learning import (
    COMPANION_REPLAY,
    CONSENSUS_READINGS,
    END_TARGETS,
    MODEL_READINGS,
    NEXT_STATES,
    REPLAYS,
    TrainingConfig,
)
from .success import SUCCESS_RULES

__all__ = [
    "COMPANION_20_TRAINING",
    "PROFILES",
    "READINGS",
    "SCENARIO_TRAINING",
    "TRAINED_CONSENSUS_READINGS",
    "TRAINING_PROFILES",
    "TRAINING_READINGS",
    "Reading",
    "profile",
    "trained_under",
    "training_profile",
    "untrained_readings",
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
    Reading("single", SINGLE, "uncoordinated", "A-191", "mission", False, "whether Eq. (12) acts when η = 1"),
    Reading(
        "alignment",
        CONSENSUS_READINGS["alignment"],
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
)
_BY_NAME = {reading.name: reading for reading in READINGS}

PROFILES: dict[str, dict[str, str]] = {
    "paper": {reading.name: reading.paper for reading in READINGS},
    "companion": {reading.name: reading.companion for reading in READINGS},
}


TRAINING_READINGS: tuple[Reading, ...] = (
    Reading("replay", REPLAYS, "history", "A-160", "training", True, "replay regime"),
    Reading("next_state", NEXT_STATES, "own", "A-161", "training", True, "s′ of the Q target"),
    Reading("end_target", END_TARGETS, "reward", "A-240", "training", True, "the Q target at end"),
)
"""Readings of :class:`refimpl.learning.TrainingConfig` alone (A-160, A-161, A-240)."""

TRAINED_MODEL_READINGS: tuple[Reading, ...] = tuple(r for r in READINGS if r.name in MODEL_READINGS)
"""The model readings a learner sees (its belief updates and its reward), fields of
:class:`refimpl.learning.TrainingConfig` too: every ``retrain`` reading and ``drift`` (A-241)."""

TRAINED_CONSENSUS_READINGS: tuple[Reading, ...] = tuple(r for r in READINGS if r.name in CONSENSUS_READINGS)
"""The NB consensus readings a learner's consensus takes, fields of
:class:`refimpl.learning.TrainingConfig` too (A-188, A-189, A-280)."""
_LEARNERS_SEE = (*TRAINED_MODEL_READINGS, *TRAINED_CONSENSUS_READINGS)

TRAINING_PROFILES: dict[str, dict[str, Any]] = {
    "paper": {reading.name: reading.paper for reading in (*TRAINING_READINGS, *_LEARNERS_SEE)},
    "companion": {
        "next_state": "own",
        "end_target": "reward",
        **COMPANION_REPLAY,  # 256 samples, 512 full-batch steps
        **{reading.name: reading.companion for reading in _LEARNERS_SEE},  # FireModel_ver2.py
    },
}


COMPANION_20_TRAINING: dict[str, Any] = {
    "gamma": 0.05,  # FireModel_ver2_POMDP20x6.py: CustomAgent's self.gamma = 0.05
    "epsilon_start": 0.3,  # Epsilon = 0.3 (the resumed run's)
    "replay_every": 30,  # a replay when Epizode % 30 == 0
    "batch_size": 512,  # Replay(batch_size=512, epochs=4024)
    "updates_per_replay": 4024,
    "max_steps": 51,  # MaxIteration = 50, tested as i > MaxIteration after the step: 51 steps
}
"""The companion's 20-room training (``FireModel_ver2_POMDP20x6.py``) on top of its 10-room one: the
companion training profile's settings for 20Lx6A (A-281)."""

SCENARIO_TRAINING: dict[str, dict[tuple[int, int], dict[str, Any]]] = {
    "paper": {},
    "companion": {(20, 6): COMPANION_20_TRAINING},
}
"""Per training profile, the settings of a scenario (rooms, agents) that has a training of its own (A-281)."""


def training_profile(
    name: str = "paper",
    overrides: Mapping[str, str] | None = None,
    scenario: tuple[int, int] | None = None,
) -> dict[str, Any]:
    """The :class:`refimpl.learning.TrainingConfig` keywords of training profile ``name`` — for
    ``scenario`` (rooms, agents), with that scenario's own settings (:data:`SCENARIO_TRAINING`, A-281) —
    with ``overrides`` (reading name → value: a training reading, or a model or consensus reading the
    learners see) applied, each checked (A-160, A-161, A-240, A-241, A-280)."""
    if name not in TRAINING_PROFILES:
        fail("profile", name, f"must be one of {', '.join(TRAINING_PROFILES)}")
    chosen = dict(TRAINING_PROFILES[name])
    if scenario is not None:
        if not isinstance(scenario, tuple) or len(scenario) != 2:
            fail("scenario", scenario, "must be a (rooms, agents) tuple, or None", TypeError)
        rooms, agents = (
            check_int(part, value, minimum=1)
            for part, value in zip(("rooms", "agents"), scenario, strict=True)
        )
        chosen |= SCENARIO_TRAINING[name].get((rooms, agents), {})
    by_name = {reading.name: reading for reading in (*TRAINING_READINGS, *_LEARNERS_SEE)}
    for reading, value in _checked_overrides(overrides).items():
        if reading not in by_name:
            fail("reading name", reading, f"must be one of {', '.join(by_name)} for training")
        if value not in by_name[reading].values:
            fail(reading, value, f"must be one of {by_name[reading].values}")
        chosen[reading] = value
    return chosen


def trained_under(configs: Iterable[TrainingConfig]) -> dict[str, str]:
    """The reward readings (``retrain``) the weights of ``configs`` were trained under, by name; a reading
    on which the configs differ reads ``"a/b"`` (A-241)."""
    if isinstance(configs, (str, bytes)) or not isinstance(configs, Iterable):
        fail("configs", configs, "must be an iterable of TrainingConfig objects", TypeError)
    values: dict[str, set[str]] = {r.name: set() for r in READINGS if r.retrain}
    for config in configs:
        if not isinstance(config, TrainingConfig):
            fail("configs", config, "must hold TrainingConfig objects", TypeError)
        for name, seen in values.items():
            seen.add(getattr(config, name))
    return {name: "/".join(sorted(seen)) for name, seen in values.items() if seen}


def untrained_readings(configs: Iterable[TrainingConfig], chosen: Mapping[str, str]) -> str | None:
    """None when the weights of ``configs`` were trained under the reward readings of ``chosen`` (an
    evaluation's readings, e.g. :func:`profile`'s); else one line saying which differ (A-222, A-241)."""
    if not isinstance(chosen, Mapping):
        fail("chosen", chosen, "must be a mapping of reading names to values", TypeError)
    trained = trained_under(configs)
    differ = [name for name, value in trained.items() if name in chosen and chosen[name] != value]
    if not differ:
        return None
    was = ", ".join(f"{name}={trained[name]}" for name in differ)
    now = ", ".join(f"{name}={chosen[name]}" for name in differ)
    return (
        f"the learned policies were trained under {was}, not under this evaluation's {now}: their rows "
        "show those weights (A-222, A-241; train under these readings with refimpl train --profile/--set)"
    )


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
