"""What a mission leaves behind (§III over §IV): the record of each global step and of the whole mission.

The reference loop (:mod:`refimpl.mission`) and its twin (``refimpl.fast.mission``) build their
records here, through :meth:`MissionRecord.of`; equal records mean identical missions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .options import MissionOptions
from .readings import READINGS as SOURCE_READINGS

if TYPE_CHECKING:
    from .layout import Layout

__all__ = ["NOT_ACTING", "MissionRecord", "StepRecord"]

NOT_ACTING = -1  # action / observation entry of an agent that did not act or observe in a step


@dataclass(frozen=True)
class StepRecord:
    """What happened in one global step: per agent the executed action and the observation (or -1),
    and, when kept, every agent's belief after the step (over its own sub-environment)."""

    actions: tuple[int, ...]
    observations: tuple[int, ...]
    beliefs: tuple[tuple[float, ...], ...] | None
    received: tuple[tuple[bool, ...], ...] | None = None
    """With message loss: ``received[i][j]`` is True when agent i got agent j's belief this step."""


@dataclass(frozen=True)
class MissionRecord:
    """The outcome of one mission, the options it ran with, and its trace (one :class:`StepRecord` per
    global step)."""

    n_rooms: int
    n_agents: int
    options: MissionOptions
    fire_room: int
    claimed_room: int | None
    claimant: int | None
    iterations: int
    trace: tuple[StepRecord, ...]

    @classmethod
    def of(
        cls,
        layout: Layout,
        options: MissionOptions,
        fire_room: int,
        claim: tuple[int | None, int | None],
        trace: Sequence[StepRecord],
    ) -> MissionRecord:
        """The record of a finished mission: ``claim`` is (claimant, claimed building room) (A-062); the
        iterations are the trace's global steps."""
        claimant, claimed_room = claim
        return cls(
            layout.n_rooms,
            layout.n_agents,
            options,
            fire_room,
            claimed_room,
            claimant,
            len(trace),
            tuple(trace),
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (floats kept exact: Python's float repr round-trips)."""
        options = self.options.as_dict()
        message_loss = options.pop("message_loss")
        del options["keep_beliefs"]  # visible in the trace
        readings = {k: v for k, v in self.options.changed_readings().items() if k != "reading"}
        for name in (*(r.name for r in SOURCE_READINGS if r.name != "reading"), "allow_fixed_outcome"):
            del options[name]  # the readings of the sources are listed below when changed
        return {
            "n_rooms": self.n_rooms,
            "n_agents": self.n_agents,
            **options,
            "fire_room": self.fire_room,
            "claimed_room": self.claimed_room,
            "claimant": self.claimant,
            "success": self.success,
            "iterations": self.iterations,
            "trace": [
                {"actions": list(s.actions), "observations": list(s.observations)}
                | ({} if s.beliefs is None else {"beliefs": [list(b) for b in s.beliefs]})
                | ({} if s.received is None else {"received": [list(row) for row in s.received]})
                for s in self.trace
            ],
            "message_loss": message_loss,
        } | ({"readings": readings} if readings else {})

    def __repr__(self) -> str:
        """One line: the outcome, the options that differ from the defaults, and the trace's length (the
        whole trace, beliefs included, runs to thousands of numbers: see :meth:`to_dict`)."""
        defaults = MissionOptions()
        changed = ", ".join(
            f"{name}={value!r}"
            for name, value in self.options.as_dict().items()
            if value != getattr(defaults, name)
        )
        return (
            f"MissionRecord(n_rooms={self.n_rooms}, n_agents={self.n_agents}, fire_room={self.fire_room}, "
            f"claimed_room={self.claimed_room}, claimant={self.claimant}, success={self.success}, "
            f"iterations={self.iterations}, options=MissionOptions({changed}), "
            f"trace=<{len(self.trace)} steps>)"
        )

    @property
    def success(self) -> bool:
        """Whether the claimed room is the fire's room (A-062); derived, so it cannot disagree."""
        return self.claimed_room == self.fire_room

    @property
    def observation_table(self) -> np.ndarray:
        """Realised observations as an (iterations, r) int array, -1 where an agent did not observe."""
        return np.array([s.observations for s in self.trace], dtype=np.int64).reshape(-1, self.n_agents)

    @property
    def received_table(self) -> np.ndarray | None:
        """Realised message deliveries as an (iterations, r, r) bool array, or None without message loss."""
        if self.options.message_loss == 0.0:
            return None
        shape = (-1, self.n_agents, self.n_agents)
        return np.array([s.received for s in self.trace], dtype=bool).reshape(shape)
