"""Table I's learned rows over training seeds (§IV-A, A-282): the spread of the method, not of one run.

Every learned row of Table I rests on one trained policy set. Here the default policy sets are trained
under several training seeds (``refimpl train --seed S``; seed 0 is the shipped set, whose manifest
records the same configs), each set's learned rows are evaluated on the sensitivity study's pooled
missions (evaluation seeds 0–3 × 250 missions, the same fires for every set and team, A-220), and each
row is summarised by the mean over training seeds with a 95 % Student-t interval, beside the mean
95 % interval of one set's evaluation. A contrast (extended − dedicated in one building, or a row minus
the paper's figure) is formed per training seed and summarised the same way, so a claim about it is a
claim about the training method. ``refimpl training-seeds`` runs it (:func:`register`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import check_int, check_real_array, fail
from .evaluation import Z_95, mission_generators, summarise
from .experiments import BUDGET, PAPER_TABLE_I, PSE, SCENARIOS, TRAINING_SEED, table_rows_for, train_scenarios
from .fast import run_mission_batched
from .files import printable
from .learning import TrainingConfig
from .policy_saving import locked_target, save_policies
from .policy_store import SHIPPED, StoredPolicy, load_policies

__all__ = [
    "EVALUATION_SEEDS",
    "MISSIONS",
    "SEEDS",
    "SeedRow",
    "format_seed_study",
    "policy_sets",
    "register",
    "seed_rows",
    "t_quantile_975",
    "training_interval",
]

SEEDS = (0, 1, 2, 3, 4)  # training seeds of the default study
EVALUATION_SEEDS = (0, 1, 2, 3)  # the sensitivity study's pooled evaluation seeds
MISSIONS = 250  # missions per evaluation seed: 1,000 per row and training seed
MAX_DF = 1_000  # t_quantile_975's largest degrees of freedom (its closed form has df / 2 terms)


def t_quantile_975(df: int) -> float:
    """The 97.5 % quantile of Student's t with ``df`` degrees of freedom, by bisection on the exact
    closed form of P(|T| ≤ t) for integer df (Abramowitz & Stegun 26.7.3–26.7.4); 1 ≤ df ≤ 1,000."""
    df = check_int("df", df, minimum=1, maximum=MAX_DF)
    low, high = 0.0, 1e3
    for _ in range(200):
        middle = (low + high) / 2
        if _t_central(middle, df) < 0.95:
            low = middle
        else:
            high = middle
    return (low + high) / 2


def _t_central(t: float, df: int) -> float:
    """P(|T| ≤ t) for Student's t with integer ``df``."""
    theta = math.atan(t / math.sqrt(df))
    c2, s = math.cos(theta) ** 2, math.sin(theta)
    if df % 2 == 0:
        term, total = 1.0, 1.0
        for k in range(1, df // 2):
            term *= c2 * (2 * k - 1) / (2 * k)
            total += term
        return s * total
    if df == 1:
        return 2 * theta / math.pi
    term, total = 1.0, 1.0
    for k in range(1, (df - 1) // 2):
        term *= c2 * (2 * k) / (2 * k + 1)
        total += term
    return 2 / math.pi * (theta + s * math.cos(theta) * total)


def training_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean of per-training-seed values and its 95 % Student-t interval, mean ± t·s/√n (A-282); one
    value gives a zero-width interval; at most 1,001 values."""
    array = check_real_array("values", values, ndim=1)
    if not 0 < array.size <= MAX_DF + 1 or not np.all(np.isfinite(array)):
        fail("values", values, f"must be 1 to {MAX_DF + 1:,} finite numbers")
    mean = float(array.mean())
    if array.size < 2:
        return mean, mean, mean
    half = t_quantile_975(array.size - 1) * float(array.std(ddof=1)) / math.sqrt(array.size)
    return mean, mean - half, mean + half


@dataclass(frozen=True)
class SeedRow:
    """One learned row of Table I over training seeds: per seed, the pooled success rate and mean
    iterations, and the half-widths of that set's own 95 % evaluation intervals (Wilson; z·s/√n)."""

    rooms: int
    agents: int
    policy: str
    seeds: tuple[int, ...]
    success: tuple[float, ...]
    iterations: tuple[float, ...]
    success_half: tuple[float, ...]
    iterations_half: tuple[float, ...]
    missions: int

    @property
    def paper(self) -> tuple[float, float, float]:
        return PAPER_TABLE_I[(self.rooms, self.agents, self.policy)]

    def to_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__} | {
            "success_interval": list(training_interval(self.success)),
            "iterations_interval": list(training_interval(self.iterations)),
        }


def _expected_configs(budget: int) -> list[TrainingConfig]:
    return [TrainingConfig(n_rooms=n, n_agents=r, transitions=budget) for n, r in SCENARIOS]


def _matches(policies: Mapping[str, StoredPolicy], seed: int, budget: int) -> bool:
    configs = sorted((p.config for p in policies.values()), key=lambda c: (c.n_rooms, c.n_agents))
    expected = sorted(_expected_configs(budget), key=lambda c: (c.n_rooms, c.n_agents))
    return configs == expected and {p.seed for p in policies.values()} == {seed}


def policy_sets(
    seeds: Sequence[int],
    out: Path,
    *,
    budget: int = BUDGET,
    progress: Callable[[str], None] | None = None,
) -> dict[int, dict[str, StoredPolicy]]:
    """The default policy set of every training seed (the paper profile, ``budget`` agent transitions
    per scenario): the shipped set for seed 0 at the default budget (its manifest records those configs
    and seed 0; ``refimpl train --out DIR`` regenerates it byte for byte), a set already in
    ``out/seed-S`` if its manifest records the same configs and seed, else trained into it."""
    budget = check_int("budget", budget, minimum=1)
    if len(set(seeds)) != len(seeds) or not seeds:
        fail("seeds", seeds, "must be distinct training seeds, at least one")
    sets = {}
    for seed in seeds:
        seed = check_int("seed", seed, minimum=0)
        folder = Path(out) / f"seed-{seed}"
        if (
            seed == TRAINING_SEED
            and budget == BUDGET
            and _matches(shipped := load_policies(SHIPPED), 0, budget)
        ):
            sets[seed] = shipped
        elif (folder / "manifest.json").exists():
            sets[seed] = load_policies(folder)
            if not _matches(sets[seed], seed, budget):
                fail(
                    "out", str(folder), f"holds a policy set not trained as seed {seed} at budget {budget:,}"
                )
        else:
            if progress is not None:
                progress(f"training seed {seed} -> {printable(folder)}")
            with locked_target(folder) as target:
                save_policies(train_scenarios(budget, seed), target)
            sets[seed] = load_policies(folder)
    return sets


def seed_rows(
    sets: Mapping[int, Mapping[str, StoredPolicy]],
    *,
    missions: int = MISSIONS,
    seeds: Sequence[int] = EVALUATION_SEEDS,
) -> list[SeedRow]:
    """Every learned row of Table I (BM is not trained) for every policy set of ``sets`` (training seed →
    set), each on the pooled missions of evaluation ``seeds`` × ``missions``: the same missions for every
    set and team (A-220)."""
    missions = check_int("missions", missions, minimum=1)
    if not isinstance(sets, Mapping) or not sets or not all(isinstance(v, Mapping) for v in sets.values()):
        fail(
            "sets",
            sets,
            "must map training seeds to policy sets (label -> StoredPolicy), at least one",
            TypeError,
        )
    if isinstance(seeds, (str, bytes)) or not seeds:
        fail("seeds", seeds, "must be a non-empty sequence of evaluation seeds")
    evaluation_seeds = [check_int("seed", s, minimum=0) for s in seeds]
    rows = []
    for rooms, agents in SCENARIOS:
        names = [name for name, _, _ in table_rows_for(rooms, agents, dict(next(iter(sets.values()))))]
        for index, name in enumerate(names):
            if name == "BM":
                continue
            values: list[tuple[float, float, float, float]] = []
            for policies in sets.values():
                _, team, pse_rooms = table_rows_for(rooms, agents, dict(policies))[index]
                rngs = [rng for s in evaluation_seeds for rng in mission_generators(s, missions)]
                result = summarise(run_mission_batched(rooms, agents, team, rngs, pse_rooms=pse_rooms))
                low, high = result.success_interval
                spread = Z_95 * result.iterations_std / math.sqrt(result.missions)
                values.append((result.success_rate, result.iterations_mean, (high - low) / 2, spread))
            success, iterations, success_half, iterations_half = (tuple(v) for v in zip(*values, strict=True))
            rows.append(
                SeedRow(
                    rooms,
                    agents,
                    name,
                    tuple(sets),
                    success,
                    iterations,
                    success_half,
                    iterations_half,
                    missions * len(evaluation_seeds),
                )
            )
    return rows


def _cell(values: Sequence[float], scale: float, digits: int, sign: str = "") -> str:
    mean, low, high = training_interval([scale * v for v in values])
    return f"{mean:{sign}.{digits}f} [{low:{sign}.{digits}f}, {high:{sign}.{digits}f}]"


def format_seed_study(rows: Sequence[SeedRow]) -> str:
    """The rows as Markdown: per row the mean over training seeds with its 95 % t-interval, the range,
    one set's mean evaluation half-width and the gap to the paper; then extended − dedicated per
    building, formed per training seed."""
    if isinstance(rows, (str, bytes)) or not isinstance(rows, Sequence) or not rows:
        fail("rows", rows, "must be a non-empty sequence of SeedRow", TypeError)
    if not all(isinstance(row, SeedRow) for row in rows):
        fail("rows", rows, "must hold SeedRow objects only", TypeError)
    n, missions = len(rows[0].seeds), rows[0].missions
    lines = [
        f"Learned rows of Table I over {n} training seeds ({', '.join(map(str, rows[0].seeds))}), "
        f"{missions:,} pooled missions per set; mean over training seeds [95 % t-interval]; "
        "eval ± = a set's own 95 % evaluation interval (mean half-width).",
        "",
        "| row | paper | success % | range | eval ± | − paper (points) | iterations | eval ± | − paper |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper_success, paper_mean, _ = r.paper
        lines.append(
            f"| {r.rooms}L x {r.agents}A, {r.policy} | {paper_success:.0f} %, {paper_mean:.2f} "
            f"| {_cell(r.success, 100, 1)} | {100 * min(r.success):.1f}–{100 * max(r.success):.1f} "
            f"| {100 * float(np.mean(r.success_half)):.1f} "
            f"| {_cell([100 * s - paper_success for s in r.success], 1, 1, '+')} "
            f"| {_cell(r.iterations, 1, 2)} | {float(np.mean(r.iterations_half)):.2f} "
            f"| {_cell([i - paper_mean for i in r.iterations], 1, 2, '+')} |"
        )
    lines += [
        "",
        "| building | extended − dedicated, success (points) | iterations | seeds where extended wins |",
        "|---|---|---|---|",
    ]
    by_row = {(r.rooms, r.agents, r.policy.endswith("extended")): r for r in rows}
    for rooms, agents in SCENARIOS:
        if (rooms, agents) == PSE or not {(rooms, agents, True), (rooms, agents, False)} <= set(by_row):
            continue
        ext, ded = by_row[(rooms, agents, True)], by_row[(rooms, agents, False)]
        d_success = [100 * (e - d) for e, d in zip(ext.success, ded.success, strict=True)]
        d_iterations = [e - d for e, d in zip(ext.iterations, ded.iterations, strict=True)]
        wins = sum(d > 0 for d in d_success)
        lines.append(
            f"| {rooms}L x {agents}A | {_cell(d_success, 1, 1, '+')} | {_cell(d_iterations, 1, 2, '+')} "
            f"| {wins} of {len(d_success)} |"
        )
    return "\n".join(lines)


_EPILOG = """example (the study of docs/results.md, "Training seeds"):
  refimpl training-seeds --out seeds/        # trains seeds 1-4 into seeds/seed-S (seed 0: the shipped set)
"""


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be comma-separated integers, e.g. 0,1,2") from None


def register(subparsers: Any) -> None:
    """Add ``training-seeds`` to an ``add_subparsers()`` object."""
    parser = subparsers.add_parser(
        "training-seeds",
        help="Table I's learned rows over several training seeds",
        description="Train the default policy sets under several training seeds (a set already in "
        "OUT/seed-S with the same configs is reused; seed 0 is the shipped set), evaluate every learned row "
        "of Table I on the same pooled missions, and print per row the mean over training seeds with a 95 % "
        "t-interval beside a set's own evaluation interval, and extended − dedicated per building (A-282).",
        epilog=_EPILOG,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )
    parser.add_argument("--out", type=Path, required=True, help="folder of the trained sets (OUT/seed-S)")
    parser.add_argument("--seeds", type=_seeds, default=SEEDS, help="training seeds (default 0,1,2,3,4)")
    parser.add_argument("--budget", type=int, default=BUDGET, help=f"agent transitions (default {BUDGET:,})")
    parser.add_argument(
        "--missions", type=int, default=MISSIONS, help=f"missions per evaluation seed (default {MISSIONS})"
    )
    parser.add_argument(
        "--eval-seeds", type=_seeds, default=EVALUATION_SEEDS, help="evaluation seeds (default 0,1,2,3)"
    )
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.set_defaults(handler=_cmd_training_seeds)


def _cmd_training_seeds(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    sets = policy_sets(
        args.seeds, args.out, budget=args.budget, progress=lambda line: print(line, file=sys.stderr)
    )
    rows = seed_rows(sets, missions=args.missions, seeds=args.eval_seeds)
    if args.json:
        print(json.dumps({"rows": [row.to_dict() for row in rows]}))
    else:
        print(format_seed_study(rows))
    print(f"(trained and evaluated in {time.perf_counter() - started:.0f} s)", file=sys.stderr)
    return 0
