"""The training profiles: the :class:`refimpl.learning.TrainingConfig` keywords of the ``paper`` and
``companion`` profiles (and a scenario's own settings), and whether a policy set was trained under an
evaluation's reward readings (A-160, A-161, A-240, A-241, A-280, A-281).

The rows are the catalogue's (:mod:`refimpl.readings`): its training readings, and the model and NB
consensus readings a learner sees. This module sits above the trainer, so the catalogue and the mission
loop never import it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from ._validation import check_int, fail
from .learning import COMPANION_REPLAY, CONSENSUS_READINGS, MODEL_READINGS, TrainingConfig
from .readings import READINGS, TRAINING_READINGS, Reading, checked_overrides

__all__ = [
    "COMPANION_20_TRAINING",
    "SCENARIO_TRAINING",
    "TRAINED_CONSENSUS_READINGS",
    "TRAINED_MODEL_READINGS",
    "TRAINING_PROFILES",
    "trained_under",
    "training_profile",
    "untrained_readings",
]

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
    for reading, value in checked_overrides(overrides).items():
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
