"""The results of a sensitivity study (A-220, A-221): each row's paired effect under a variant, the contrast
of the extended and the dedicated policy, and the study that holds them, with their JSON forms."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import fail
from ..evaluation import Z_95

__all__ = ["Contrast", "Effect", "Study"]


def paired_interval(differences: np.ndarray) -> tuple[float, float, float]:
    """Mean of paired differences and its 95 % normal interval, mean ± z·s/√n (A-221)."""
    mean = float(differences.mean())
    if differences.size < 2:
        return mean, mean, mean
    half = Z_95 * float(differences.std(ddof=1)) / math.sqrt(differences.size)
    return mean, mean - half, mean + half


@dataclass(frozen=True)
class Effect:
    """One row of Table I under one variant, and its paired change from the paper profile.

    ``status`` is ``"run"``, ``"needs retrained weights"`` (a reward reading on a learned row, A-222) or
    ``"fixed outcome"`` (Eq. (12) holds before the first step, A-192; ``note`` says why). ``engine`` is
    ``"fast"`` (the twin), ``"reference"`` (the plain loop, where the twin does not run the readings) or
    ``"summary"`` (a reading of how the figures are computed: the paper profile's missions, A-223).
    Success figures are rates; ``d_success`` and ``d_iterations`` are (mean, low, high) of the paired
    difference, success in rate units.
    """

    rooms: int
    agents: int
    policy: str
    variant: str
    status: str
    engine: str = ""
    note: str = ""
    missions: int = 0
    success_rate: float = math.nan
    iterations_mean: float = math.nan
    iterations_std: float = math.nan
    d_success: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    d_iterations: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    @property
    def row(self) -> str:
        return f"{self.rooms}L x {self.agents}A, {self.policy}"

    @property
    def success_significant(self) -> bool:
        """The success interval excludes zero."""
        return self.status == "run" and (self.d_success[1] > 0 or self.d_success[2] < 0)

    @property
    def iterations_significant(self) -> bool:
        """The iterations interval excludes zero."""
        return self.status == "run" and (self.d_iterations[1] > 0 or self.d_iterations[2] < 0)

    def to_dict(self) -> dict[str, Any]:
        out = {name: getattr(self, name) for name in self.__dataclass_fields__}
        out["d_success"], out["d_iterations"] = list(self.d_success), list(self.d_iterations)
        out["success_significant"] = self.success_significant
        out["iterations_significant"] = self.iterations_significant
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in out.items()}


@dataclass(frozen=True)
class Contrast:
    """Extended minus dedicated policy in one building under one variant, paired per mission (§IV-A,
    A-220): both success rates, and (mean, low, high) of the differences in success and iterations."""

    rooms: int
    agents: int
    variant: str
    extended: float
    dedicated: float
    d_success: tuple[float, float, float]
    d_iterations: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        out = {name: getattr(self, name) for name in self.__dataclass_fields__}
        return out | {"d_success": list(self.d_success), "d_iterations": list(self.d_iterations)}


@dataclass(frozen=True)
class Study:
    """A sensitivity study: its design and one :class:`Effect` per (variant, row), variants outermost."""

    seeds: tuple[int, ...]
    missions: int
    l: int
    variants: tuple[str, ...]
    effects: tuple[Effect, ...]
    contrasts: tuple[Contrast, ...] = ()
    trained: tuple[str, ...] = field(default=())

    def effect(self, variant: str, row: str) -> Effect:
        """The effect of ``variant`` on ``row`` (e.g. ``"18L x 5A, BM"``)."""
        for effect in self.effects:
            if effect.variant == variant and effect.row == row:
                return effect
        fail("row", (variant, row), "is not a (variant, row) of this study")

    @property
    def rows(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(effect.row for effect in self.effects))

    def to_dict(self) -> dict[str, Any]:
        return {
            "seeds": list(self.seeds),
            "missions_per_seed": self.missions,
            "missions_per_row": self.missions * len(self.seeds),
            "l": self.l,
            "variants": list(self.variants),
            "trained": list(self.trained),
            "effects": [effect.to_dict() for effect in self.effects],
            "contrasts": [contrast.to_dict() for contrast in self.contrasts],
        }
