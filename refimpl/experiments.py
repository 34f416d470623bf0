"""§IV: the experiments of the paper — Table I and Figs. 2–3.

Four scenarios (10Lx3A, the PSE, and the buildings 18Lx5A, 20Lx6A, 25Lx8A). In each building three teams
are evaluated over 100 missions with l = 2: the dedicated policy trained for the building (η = 1), the PSE
policy extended by §III (sub-environments of 10 rooms, ASRP, eq. (12)), and the greedy baseline BM on the
whole building. Training gives every scenario the same budget of agent transitions (A-080).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ._validation import fail
from .baselines import Greedy
from .batch import evaluate_many
from .evaluation import Evaluation, evaluate
from .learning import TrainingConfig, TrainingResult, train
from .policies import QPolicy
from .policy_store import StoredPolicy, scenario_label
from .sweeps import sweep

__all__ = [
    "BUDGET",
    "PAPER_TABLE_I",
    "PSE",
    "SCENARIOS",
    "TRAINING_SEED",
    "TableRow",
    "format_table",
    "table_one",
    "train_scenarios",
]

PSE = (10, 3)
SCENARIOS: tuple[tuple[int, int], ...] = (PSE, (18, 5), (20, 6), (25, 8))
BUDGET = 300_000  # agent transitions per scenario
TRAINING_SEED = 0
EVALUATION_SEED = 0

# Table I of the paper: (rooms, agents, policy) -> (success %, iterations mean, iterations std)
PAPER_TABLE_I: dict[tuple[int, int, str], tuple[float, float, float]] = {
    (10, 3, "10Lx3A"): (86, 6.62, 2.93),
    (10, 3, "BM"): (90, 7.08, 2.74),
    (18, 5, "18Lx5A"): (81, 8.26, 4.41),
    (18, 5, "10Lx3A extended"): (89, 6.38, 2.19),
    (18, 5, "BM"): (94, 7.16, 1.89),
    (20, 6, "20Lx6A"): (80, 9.54, 7.69),
    (20, 6, "10Lx3A extended"): (92, 6.49, 2.09),
    (20, 6, "BM"): (94, 7.86, 4.45),
    (25, 8, "25Lx8A"): (76, 10.18, 8.03),
    (25, 8, "10Lx3A extended"): (88, 5.94, 1.03),
    (25, 8, "BM"): (90, 8.54, 4.39),
}


def _train_one(task: tuple[TrainingConfig, int]) -> TrainingResult:
    config, seed = task
    return train(config, seed)


def train_scenarios(
    budget: int | None = BUDGET,
    seed: int = TRAINING_SEED,
    *,
    scenarios: Sequence[tuple[int, int]] = SCENARIOS,
    executor: Executor | None = None,
    progress: Callable[[TrainingResult], None] | None = None,
    **config: Any,
) -> list[TrainingResult]:
    """Train the PSE and the dedicated teams, one task per scenario, as a sweep through ``executor``
    (default: a process pool on the local cores); ``progress`` sees each result as it arrives. Results do
    not depend on the executor: each task is seeded. ``budget`` is in agent transitions; for a budget in
    episodes pass ``budget=None, episodes=N`` (A-080)."""
    tasks = [
        (TrainingConfig(n_rooms=n, n_agents=r, transitions=budget, **config), seed) for n, r in scenarios
    ]
    return sweep(_train_one, tasks, executor=executor, progress=progress)


@dataclass(frozen=True)
class TableRow:
    """One row of Table I: ours beside the paper's."""

    rooms: int
    agents: int
    policy: str
    result: Evaluation
    paper: tuple[float, float, float]


def _rows_for(
    rooms: int, agents: int, policies: dict[str, StoredPolicy]
) -> list[tuple[str, list[object], int]]:
    """(policy name, team, PSE rooms) for the teams of one building, in Table I's order."""
    pse = policies[scenario_label(*PSE)]
    extended = [QPolicy(n, PSE[0]) for n in pse.networks]
    if (rooms, agents) == PSE:
        return [(scenario_label(*PSE), extended, PSE[0]), ("BM", [Greedy()], rooms)]
    dedicated = policies[scenario_label(rooms, agents)]
    return [
        (dedicated.label, [QPolicy(n, rooms) for n in dedicated.networks], rooms),
        (f"{pse.label} extended", extended, PSE[0]),
        ("BM", [Greedy()], rooms),
    ]


def table_one(
    policies: dict[str, StoredPolicy],
    *,
    missions: int = 100,
    seed: int = EVALUATION_SEED,
    scenarios: Sequence[tuple[int, int]] = SCENARIOS,
    engine: Literal["fast", "reference"] = "fast",
    progress: Callable[[str], None] | None = None,
    **options: Any,
) -> list[TableRow]:
    """Evaluate every row of Table I, §IV-A (same seed, so every team of a building faces the same fires).

    ``engine="fast"`` runs the vectorised twin, ``"reference"`` the plain loop of :mod:`refimpl.mission`;
    both give the same rows (A-090). ``options`` are mission options (:class:`refimpl.options.MissionOptions`,
    Table I uses the defaults: l = 2).
    """
    engines = {"fast": evaluate_many, "reference": evaluate}
    if engine not in engines:
        fail("engine", engine, f"must be one of {tuple(engines)}")
    run = engines[engine]
    rows = []
    for rooms, agents in scenarios:
        for name, team, pse_rooms in _rows_for(rooms, agents, policies):
            if progress is not None:
                progress(f"{rooms}L x {agents}A, {name}")
            result = run(rooms, agents, team, missions=missions, seed=seed, pse_rooms=pse_rooms, **options)
            rows.append(TableRow(rooms, agents, name, result, PAPER_TABLE_I[(rooms, agents, name)]))
    return rows


def format_table(rows: Sequence[TableRow]) -> str:
    """Table I as text, refimpl's figures beside the paper's."""
    header = (
        f"{'loc.':>4} {'agents':>6}  {'policy':<16} {'success (95 % CI)':>20} {'paper':>6}  "
        f"{'iterations':>13} {'paper':>13}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        r = row.result
        low, high = r.success_interval
        success = f"{100 * r.success_rate:.0f} % ({100 * low:.0f}–{100 * high:.0f})"
        paper_success, paper_mean, paper_std = row.paper
        lines.append(
            f"{row.rooms:>4} {row.agents:>6}  {row.policy:<16} {success:>20} {paper_success:>4.0f} %  "
            f"{r.iterations_mean:>6.2f} ± {r.iterations_std:<5.2f} {paper_mean:>6.2f} ± {paper_std:<5.2f}"
        )
    return "\n".join(line.rstrip() for line in lines)


def smoothed(values: np.ndarray, window: int = 100) -> np.ndarray:
    """Trailing moving average (shorter at the start), for plotting training rewards."""
    values = np.asarray(values, dtype=np.float64)
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(1, values.size + 1)
    start = np.maximum(0, idx - window)
    return (cumulative[idx] - cumulative[start]) / (idx - start)


def write_figures(policies: dict[str, StoredPolicy], rows: Sequence[TableRow], folder: Path) -> list[Path]:
    """Fig. 2 (training reward per scenario) and Fig. 3 (success rates) of §IV as PNG files (``plot``
    extra)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError("the figures need matplotlib: pip install 'refimpl[plot]'") from exc
    folder.mkdir(parents=True, exist_ok=True)

    fig2, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    for ax, (rooms, agents) in zip(axes.flat, SCENARIOS, strict=True):
        stored = policies[scenario_label(rooms, agents)]
        rewards = stored.episode_rewards
        ax.plot(rewards, color="0.8", linewidth=0.5, label="episode")
        ax.plot(smoothed(rewards), color="C0", label="mean of 100 episodes")
        ax.set_title(f"{rooms} locations, {agents} agents ({rewards.size} episodes)")
        ax.set_xlabel("episode")
        ax.set_ylabel("team reward")
    axes.flat[0].legend(loc="lower right")
    fig2.suptitle(
        f"Fig. 2 — reward during training, budget {stored.config.transitions:,} agent transitions each"
    )
    fig2_path = folder / "fig2_training_reward.png"
    fig2.savefig(fig2_path, dpi=110)

    fig3, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    kinds = [("dedicated", "C3"), ("extended", "C0"), ("BM", "C2")]
    for k, (kind, colour) in enumerate(kinds):
        xs, ys, errors, paper = [], [], [], []
        for s, (rooms, agents) in enumerate(SCENARIOS):
            row = _pick(rows, rooms, agents, kind)
            if row is None:
                continue
            low, high = row.result.success_interval
            xs.append(s + (k - 1) * 0.27)
            ys.append(100 * row.result.success_rate)
            errors.append([100 * (row.result.success_rate - low), 100 * (high - row.result.success_rate)])
            paper.append(row.paper[0])
        ax.bar(xs, ys, width=0.25, color=colour, label=f"{kind} (refimpl)")
        ax.errorbar(xs, ys, yerr=np.array(errors).T, fmt="none", ecolor="k", capsize=3, linewidth=0.8)
        ax.scatter(xs, paper, marker="D", s=40, facecolor="white", edgecolor="k", zorder=3,
                   label="paper" if k == 0 else None)  # fmt: skip
    ax.set_xticks(range(len(SCENARIOS)), [scenario_label(n, r) for n, r in SCENARIOS])
    ax.set_ylabel("success rate [%] (95 % CI)")
    ax.set_ylim(0, 105)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=4, frameon=False)
    ax.set_title("Fig. 3 — success rate: dedicated (Co-RL-POMDP) vs extended vs BM")
    fig3_path = folder / "fig3_success_rate.png"
    fig3.savefig(fig3_path, dpi=110)
    plt.close("all")
    return [fig2_path, fig3_path]


def _pick(rows: Sequence[TableRow], rooms: int, agents: int, kind: str) -> TableRow | None:
    for row in rows:
        if (row.rooms, row.agents) != (rooms, agents):
            continue
        if kind == "BM" and row.policy == "BM":
            return row
        if kind == "extended" and row.policy.startswith(scenario_label(*PSE)):
            return row
        if kind == "dedicated" and row.policy == scenario_label(rooms, agents) and (rooms, agents) != PSE:
            return row
    return None
