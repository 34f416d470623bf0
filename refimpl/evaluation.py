"""§IV-A: evaluating a team over many missions (the rows of Table I).

Mission k of an evaluation with seed s runs on ``numpy.random.default_rng(SeedSequence(s).spawn(M)[k])``,
so every team evaluated with the same seed faces the same fires and the same sensor draws.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import check_int, fail
from .mission import run_mission
from .records import MissionRecord

__all__ = ["Evaluation", "evaluate", "mission_generators", "summarise", "wilson_interval"]

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default), for Table I's success rates
    (§IV-A): (p + z²/2n ± z √(p(1−p)/n + z²/4n²)) / (1 + z²/n)."""
    trials = check_int("trials", trials, minimum=1)
    successes = check_int("successes", successes, minimum=0)
    if successes > trials:
        fail("successes", successes, f"must be <= trials = {trials}")
    if not (isinstance(z, (int, float)) and math.isfinite(z) and z > 0):
        fail("z", z, "must be a finite number > 0")
    p = successes / trials
    denominator = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    # At p = 0 (p = 1) the lower (upper) bound is exactly 0 (1); say so rather than keep rounding noise.
    low = 0.0 if successes == 0 else centre - half
    high = 1.0 if successes == trials else centre + half
    return low, high


@dataclass(frozen=True)
class Evaluation:
    """Success rate (with its 95 % Wilson interval) and iterations (mean ± sample standard deviation)."""

    missions: int
    successes: int
    success_rate: float
    success_interval: tuple[float, float]
    iterations_mean: float
    iterations_std: float

    def to_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__} | {
            "success_interval": list(self.success_interval)
        }


def summarise(records: Sequence[MissionRecord]) -> Evaluation:
    """Table I's two figures for a set of missions (std with ddof = 1, A-066; ddof = 0 under the
    reading ``spread="population"``, A-194)."""
    if len(records) == 0:
        fail("records", records, "must hold at least one mission")
    for k, record in enumerate(records):
        if not isinstance(record, MissionRecord):
            fail(f"records[{k}]", record, "must be a MissionRecord", TypeError)
    spreads = {record.options.spread for record in records}
    if len(spreads) > 1:
        fail("records", sorted(spreads), "must share one 'spread' reading (A-194)")
    ddof = 0 if spreads == {"population"} else 1  # the companion's np.std, or the sample std
    successes = sum(record.success for record in records)
    iterations = np.array([record.iterations for record in records], dtype=np.float64)
    std = float(iterations.std(ddof=ddof)) if iterations.size > 1 else 0.0
    return Evaluation(
        missions=len(records),
        successes=int(successes),
        success_rate=successes / len(records),
        success_interval=wilson_interval(int(successes), len(records)),
        iterations_mean=float(iterations.mean()),
        iterations_std=std,
    )


def mission_generators(seed: int, missions: int) -> list[np.random.Generator]:
    """One independent generator per mission, spawned from ``seed``."""
    seed = check_int("seed", seed, minimum=0)
    missions = check_int("missions", missions, minimum=1)
    return [np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(missions)]


def evaluate(
    n_rooms: int, n_agents: int, team: Sequence[Any], *, missions: int = 100, seed: int = 0, **options: Any
) -> Evaluation:
    """Run ``missions`` missions with independent seeds and summarise them: a row of Table I, §IV-A."""
    records = [
        run_mission(n_rooms, n_agents, team, rng=rng, **options) for rng in mission_generators(seed, missions)
    ]
    return summarise(records)
