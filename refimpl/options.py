"""The options of a mission (§III over §IV): one frozen, checked value with the defaults.

Every entry point of a mission — :class:`refimpl.mission.Mission`, :func:`refimpl.mission.run_mission`,
:func:`refimpl.evaluation.evaluate`, the twins of ``refimpl.fast``, the PettingZoo environment and the
command line — takes these options as keywords (or as one ``options=`` object) and builds a
:class:`MissionOptions`, which checks them once.

A *reading* is an option whose allowed values are the readings of an open passage of the paper. They
are rows of the catalogue :data:`refimpl.readings.CATALOGUE` (values, default, companion value, register
id, …); :data:`CHOICES` is derived from it, and a test holds each field below and its default to its row.
Adding one is one row there plus one field here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from ._validation import check_int, fail
from .completion import Eq12Reading
from .consensus import CONSENSUS_RULES, Consensus
from .readings import CATALOGUE
from .readings import READINGS as SOURCE_READINGS

__all__ = ["CHOICES", "CONSENSUS_RULES", "Consensus", "MissionOptions"]

CHOICES: Mapping[str, tuple[str, ...]] = {r.name: r.values for r in CATALOGUE if r.scope != "training"}
"""The readings among the options (the catalogue's rows a mission takes): option name → its allowed
values, the default first."""

_NOT_IN_VECTORS = {"in_vectors": False}  # not an input of the vectors' missions (see vector_fields)


@dataclass(frozen=True)
class MissionOptions:
    """How a mission is run, apart from the building (``n_rooms``) and the team (``n_agents``).

    ``pse_rooms`` is Δ_S, the PSE's number of rooms (Eq. (4), §III-A); ``l`` and ``reading`` select
    Eq. (12) (A-005); ``max_steps`` caps each agent's steps (A-064); ``consensus`` is the rule inside a
    sub-environment (A-063); ``message_loss`` p ∈ [0, 1) drops each directed consensus message with
    probability p (A-067); ``keep_beliefs`` keeps every agent's belief in the trace.
    """

    pse_rooms: int = 10
    l: int = 2
    reading: Eq12Reading = "equation"
    max_steps: int = 30
    consensus: Consensus = "nb"
    message_loss: float = 0.0
    keep_beliefs: bool = field(default=True, metadata=_NOT_IN_VECTORS)
    # The readings of the sources (A-180; refimpl.readings): the paper profile's value first.
    timing: str = "next-step"
    single: str = "coordinated"
    alignment: str = "room"
    all_on_one: str = "mean"
    success_rule: str = "confident"
    step_cap: str = "retire"
    fire: str = field(default="building", metadata=_NOT_IN_VECTORS)
    spread: str = field(default="sample", metadata=_NOT_IN_VECTORS)
    drift: str = "fraction"
    rank_ties: str = "anchored"
    home_tours: str = "spread"
    end_tour: str = "none"
    bm_ties: str = "lowest"
    model_20: str = "general"
    allow_fixed_outcome: bool = field(default=False, metadata=_NOT_IN_VECTORS)
    """Run a mission whose Eq. (12) holds before the first step; refused otherwise (A-192)."""

    def __post_init__(self) -> None:
        for name in ("pse_rooms", "l", "max_steps"):
            object.__setattr__(self, name, check_int(name, getattr(self, name), minimum=1))
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                fail(name, getattr(self, name), f"must be one of {allowed}")
        loss = self.message_loss
        if isinstance(loss, bool) or not isinstance(loss, (int, float)):
            fail("message_loss", loss, "must be a real number in [0, 1)", TypeError)
        if not 0.0 <= loss < 1.0:
            fail("message_loss", loss, "must lie in [0, 1): some messages must get through")
        object.__setattr__(self, "message_loss", float(loss))
        if not isinstance(self.keep_beliefs, (bool, np.bool_)):
            fail("keep_beliefs", self.keep_beliefs, "must be True or False", TypeError)
        object.__setattr__(self, "keep_beliefs", bool(self.keep_beliefs))
        if not isinstance(self.allow_fixed_outcome, (bool, np.bool_)):
            fail("allow_fixed_outcome", self.allow_fixed_outcome, "must be True or False", TypeError)
        object.__setattr__(self, "allow_fixed_outcome", bool(self.allow_fixed_outcome))

    @property
    def model_readings(self) -> dict[str, str]:
        """The readings that are fields of :class:`refimpl.firesearch.FireSearch` (A-180)."""
        return {r.name: getattr(self, r.name) for r in SOURCE_READINGS if r.scope == "model"}

    def changed_readings(self) -> dict[str, str]:
        """The readings of the sources (``reading`` included) that differ from the paper profile."""
        return {r.name: getattr(self, r.name) for r in SOURCE_READINGS if getattr(self, r.name) != r.paper}

    @classmethod
    def of(cls, options: MissionOptions | None = None, /, **keywords: Any) -> MissionOptions:
        """The options given as an object, as keywords, or as an object with some keywords replaced.

        An unknown keyword is a TypeError naming it and the options there are.
        """
        if options is not None and not isinstance(options, MissionOptions):
            fail("options", options, "must be a refimpl.options.MissionOptions or None", TypeError)
        names = cls.names()
        for name, value in keywords.items():
            if name not in names:
                fail(name, value, f"is not a mission option (they are {', '.join(names)})", TypeError)
        base = cls() if options is None else options
        return replace(base, **keywords) if keywords else base

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in field order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def vector_fields(cls) -> tuple[str, ...]:
        """The options a mission of the conformance vectors states as inputs (``missions.json``): every
        option a replay depends on, the readings included. Left out: ``keep_beliefs`` (the vectors keep
        them), ``fire`` (the fire's room is an input) and ``spread`` (a summary of many missions), and
        ``allow_fixed_outcome`` (no vector mission is fixed before its first step)."""
        return tuple(f.name for f in fields(cls) if f.metadata.get("in_vectors", True))

    def as_dict(self) -> dict[str, Any]:
        """The options as a dict, in field order."""
        return asdict(self)
