"""§IV: the paper's Figs. 2 and 3, drawn from a policy set and the rows of Table I — Fig. 2 the training
rewards of every scenario (the 100-episode mean, or the companion's running reward, A-283), Fig. 3 the
success rates with their intervals.

Needs the optional ``plot`` extra (matplotlib); it is imported only when a figure is drawn
(:func:`figure_class`), and the figures are built without pyplot, so no global plotting state is touched.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import check_int, check_real_array, fail
from .experiments import PSE, SCENARIOS, TableRow
from .files import write_figure
from .policy_store import StoredPolicy, scenario_label

__all__ = [
    "CLIP_PERCENTILES",
    "FIG2_CURVES",
    "bar_kind",
    "budget_text",
    "episodes_text",
    "figure_class",
    "mean_label",
    "reward_limits",
    "running_reward",
    "smoothed",
    "write_figures",
]


def figure_class(caller: str) -> Any:
    """matplotlib's Figure, imported on first use; an ImportError naming the ``plot`` extra without it."""
    try:
        import matplotlib  # noqa: F401  (a stand-in module without the package fails here, not at savefig)
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError(
            f"{caller} needs matplotlib, the optional 'plot' extra: pip install 'refimpl[plot]' ({exc})"
        ) from exc
    return Figure


# --- Figs. 2 and 3 of §IV ------------------------------------------------------------------------------

CLIP_PERCENTILES = (1.0, 99.5)  # Fig. 2's y-range: these percentiles of a panel's episode rewards (A-171)


def _summable(name: str, values: Any) -> np.ndarray:
    """Finite 1-D reals whose absolute values sum within float64, so no partial sum or difference of
    them overflows."""
    values = check_real_array(name, values, ndim=1)
    with np.errstate(over="ignore"):
        total = np.abs(values).sum()
    if not np.isfinite(total):
        fail(name, values, "must sum within the float64 range in magnitude (the running sums overflow)")
    return values


def smoothed(values: np.ndarray, window: int = 100) -> np.ndarray:
    """Trailing moving average over ``window`` >= 1 values (shorter at the start) of the finite 1-D
    ``values``, for plotting training rewards (Fig. 2, §IV)."""
    values = _summable("values", values)
    window = check_int("window", window, minimum=1)
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(1, values.size + 1)
    start = np.maximum(0, idx - window)
    return (cumulative[idx] - cumulative[start]) / (idx - start)


RUNNING_RATE = 0.05  # the companion's running reward: 0.05 · R + 0.95 · running
RUNNING_EVERY = 10  # … logged every 10 episodes
FIG2_CURVES = ("mean", "running")  # Fig. 2's curve: the 100-episode mean, or the companion's (A-283)


def running_reward(values: np.ndarray, rate: float = RUNNING_RATE) -> np.ndarray:
    """The exponential running reward of the companion code of [1] after each episode, from 0:
    running ← rate · R + (1 − rate) · running (``FireModel_ver2.py``, A-283). It is linear, so on team
    rewards it equals the sum of the per-agent running rewards the code logs."""
    values = _summable("values", values)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0.0 < rate <= 1.0:
        fail("rate", rate, "must be a real number in (0, 1]")
    out, running = np.empty_like(values), 0.0
    for k, value in enumerate(values.tolist()):
        running = rate * value + (1.0 - rate) * running
        out[k] = running
    return out


def _curve(rewards: np.ndarray, curve: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(episodes, values, label) of Fig. 2's curve ``curve`` for one panel's episode rewards (A-283)."""
    if curve not in FIG2_CURVES:
        fail("curve", curve, f"must be one of {', '.join(map(repr, FIG2_CURVES))}")
    episodes = np.arange(1, rewards.size + 1)
    if curve == "mean":
        return episodes, smoothed(rewards), mean_label(rewards.size)
    logged = episodes % RUNNING_EVERY == 0
    if not logged.any():
        logged[-1] = True  # fewer episodes than one logging interval: the last value
    label = (
        f"running reward ({RUNNING_RATE:g}·R + {1 - RUNNING_RATE:g}·running), every {RUNNING_EVERY} episodes"
    )
    return episodes[logged], running_reward(rewards)[logged], label


def reward_limits(rewards: np.ndarray, curve: str = "mean") -> tuple[float, float, int, int]:
    """Fig. 2's y-range for one panel and how many episodes fall below and above it (A-171).

    The range spans the :data:`CLIP_PERCENTILES` of the episode rewards (finite, 1-D, at least one),
    widened to hold the whole curve (``curve``: the moving average, or the running reward, A-283), plus a
    5 % margin; single episodes outside it are counted, not drawn.
    """
    rewards = _summable("rewards", rewards)
    if rewards.size == 0:
        fail("rewards", rewards, "must hold at least one episode's reward")
    low, high = np.percentile(rewards, CLIP_PERCENTILES)
    mean = _curve(rewards, curve)[1]
    low, high = min(low, mean.min()), max(high, mean.max())
    with np.errstate(over="ignore"):
        margin = 0.05 * (high - low or max(abs(high), 1.0))  # one value: 5 % of it
        low, high = float(low - margin), float(high + margin)
    if not (math.isfinite(low) and math.isfinite(high)):
        fail("rewards", rewards, "must span less than the float64 range (the limits overflow)")
    return low, high, int(np.sum(rewards < low)), int(np.sum(rewards > high))


def _stored(name: str, value: Any) -> StoredPolicy:
    if not isinstance(value, StoredPolicy):
        fail(name, value, "must be a refimpl.policy_store.StoredPolicy (a trained team)", TypeError)
    return value


def budget_text(policies: Iterable[StoredPolicy]) -> str:
    """The training budget of one or more teams in words: one budget shared by all (A-080) or each its
    own."""
    if isinstance(policies, (str, bytes, Mapping)) or not isinstance(policies, Iterable):
        fail(
            "policies",
            policies,
            "must be an iterable of StoredPolicy, e.g. a policy set's values()",
            TypeError,
        )
    teams = [_stored("policies", p) for p in policies]
    if not teams:
        fail("policies", policies, "must hold at least one trained team")
    budgets = {
        f"{p.config.transitions:,} agent transitions"
        if p.config.episodes is None
        else episodes_text(p.config.episodes)
        for p in teams
    }
    if len(budgets) == 1:
        return f"every team trained for {budgets.pop()}"
    return "the teams were trained with different budgets"


def bar_kind(row: TableRow) -> str:
    """Which bar of Fig. 3 (§IV-A) a row of Table I is: ``dedicated``, ``extended``, ``own`` (the PSE policy
    in its own building, where the dedicated and the extended policy are one, η = 1) or ``BM``."""
    if not isinstance(row, TableRow):
        fail("row", row, "must be a refimpl.experiments.TableRow", TypeError)
    if row.policy == "BM":
        return "BM"
    if row.policy == scenario_label(row.rooms, row.agents):
        return "own" if (row.rooms, row.agents) == PSE else "dedicated"
    return "extended"


_FIG3_BARS = {  # kind: (slot in the group, colour, hatch, legend)
    "dedicated": (0, "C3", "", "dedicated policy of the building (η = 1)"),
    "own": (0, "C3", "//", f"{scenario_label(*PSE)} policy in its own building (PSE: dedicated = extended)"),
    "extended": (1, "C0", "", f"{scenario_label(*PSE)} policy extended by §III"),
    "BM": (2, "C2", "", "BM (greedy baseline)"),
}


def write_figures(
    policies: dict[str, StoredPolicy], rows: Sequence[TableRow], folder: Path, *, fig2: str = "mean"
) -> list[Path]:
    """Fig. 2 (training reward per scenario, §IV) and Fig. 3 (success rates, Table I) as PNG files in
    ``folder`` (created); returns their paths. ``policies`` holds a team for every scenario of Table I,
    ``rows`` one or more rows of Table I; ``fig2`` is Fig. 2's curve: ``"mean"`` (the 100-episode moving
    average) or ``"running"`` (the companion's running reward, A-283). Needs the ``plot`` extra."""
    teams = _scenario_teams(policies)
    if fig2 not in FIG2_CURVES:
        fail("fig2", fig2, f"must be one of {', '.join(map(repr, FIG2_CURVES))}")
    if isinstance(rows, (str, bytes)) or not isinstance(rows, Sequence):
        fail("rows", rows, "must be a sequence of refimpl.experiments.TableRow", TypeError)
    if not all(isinstance(row, TableRow) for row in rows):
        fail("rows", rows, "must hold refimpl.experiments.TableRow only", TypeError)
    if not rows or any((row.rooms, row.agents) not in SCENARIOS for row in rows):
        fail("rows", rows, f"must be one or more rows of Table I's buildings {SCENARIOS}")
    if not isinstance(folder, (str, os.PathLike)):
        fail("folder", folder, "must be a str or an os.PathLike", TypeError)
    Figure = figure_class("write_figures")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "fig2_training_reward.png", folder / "fig3_success_rate.png"]
    write_figure(_fig2(Figure, teams, fig2), paths[0], format="png", dpi=110)
    write_figure(_fig3(Figure, rows), paths[1], format="png", dpi=110)
    return paths


def _scenario_teams(policies: Any) -> list[StoredPolicy]:
    """The team of every scenario of Table I, in its order, from a policy set (label -> StoredPolicy)."""
    if not isinstance(policies, Mapping):
        fail(
            "policies",
            policies,
            "must be a policy set: a mapping of scenario label to StoredPolicy",
            TypeError,
        )
    labels = [scenario_label(*s) for s in SCENARIOS]
    if missing := [label for label in labels if label not in policies]:
        fail("policies", policies, f"lacks the teams of {missing}: Fig. 2 draws every scenario of Table I")
    return [_stored(f"policies[{label!r}]", policies[label]) for label in labels]


def episodes_text(n: int) -> str:
    """``n`` >= 0 episodes in words: ``1 episode``, ``1,000 episodes``."""
    n = check_int("n", n, minimum=0)
    return f"{n:,} episode" + ("" if n == 1 else "s")


def mean_label(n: int, window: int = 100) -> str:
    """Fig. 2's label for the moving average of ``n`` episodes over ``window``: the window once there
    are more episodes than it, else the mean of every episode so far."""
    n, window = check_int("n", n, minimum=0), check_int("window", window, minimum=1)
    return f"mean of the last {window} episodes" if n > window else "mean of the episodes so far"


def _fig2(Figure: Any, teams: list[StoredPolicy], curve: str = "mean") -> Any:
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(10, 7.5), layout="constrained")
    axes = figure.subplots(2, 2)
    for ax, stored in zip(axes.flat, teams, strict=True):
        rewards = stored.episode_rewards
        low, high, below, above = reward_limits(rewards, curve)
        episodes = np.arange(1, rewards.size + 1)
        dots = {"marker": "o", "markersize": 3} if rewards.size < 50 else {}  # a tiny budget: see each one
        ax.plot(episodes, rewards, color="0.6", linewidth=0.5, label="one episode", **dots)
        x, y, label = _curve(rewards, curve)
        ax.plot(x, y, color="C0", label=label)
        ax.set_ylim(low, high)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, integer=True, min_n_ticks=1))  # episodes are counted
        if rewards.size < 10:
            ax.set_xlim(0.5, rewards.size + 0.5)
        rooms, agents = stored.config.n_rooms, stored.config.n_agents
        ax.set_title(f"{rooms} locations, {agents} agents: {episodes_text(rewards.size)}")
        ax.set(xlabel="episode", ylabel="team reward of the episode")
        if below or above:
            ax.text(
                0.99,
                0.02,
                f"not shown: {episodes_text(below)} below, {above:,} above\n"
                f"(min {rewards.min():+,.0f}, max {rewards.max():+,.0f})",
                transform=ax.transAxes,
                ha="right",
                va="bottom",
                fontsize="small",
                color="0.3",
            )
    for ax in axes.flat:  # each panel's own window: a tiny budget's panels may differ
        ax.legend(loc="upper left", fontsize="small")
    low_p, high_p = CLIP_PERCENTILES
    figure.suptitle(
        f"Fig. 2 — team reward during training; {budget_text(teams)} (A-080)\n"
        f"y-axis clipped to percentiles {low_p:g}–{high_p:g} of each panel's episodes (docs/results.md)",
        fontsize="medium",
    )
    return figure


def _fig3(Figure: Any, rows: Sequence[TableRow]) -> Any:
    figure = Figure(figsize=(8.5, 5), layout="constrained")
    ax = figure.subplots()
    position = {scenario: s for s, scenario in enumerate(SCENARIOS)}
    drawn: set[str] = set()
    for row in rows:
        kind = bar_kind(row)
        slot, colour, hatch, label = _FIG3_BARS[kind]
        x = position[(row.rooms, row.agents)] + (slot - 1) * 0.27
        rate = 100 * row.result.success_rate
        low, high = (100 * v for v in row.result.success_interval)
        legend = None if kind in drawn else label
        ax.bar(x, rate, width=0.25, color=colour, hatch=hatch, edgecolor="white", label=legend)
        ax.errorbar(
            x, rate, yerr=[[rate - low], [high - rate]], fmt="none", ecolor="k", capsize=3, linewidth=0.8
        )
        paper = None if "paper" in drawn else "the paper's Table I"
        ax.scatter(x, row.paper[0], marker="D", s=40, facecolor="white", edgecolor="k", zorder=3, label=paper)
        drawn |= {kind, "paper"}
    ax.set_xticks(range(len(SCENARIOS)), [scenario_label(n, r) for n, r in SCENARIOS])
    missions = " or ".join(str(m) for m in sorted({row.result.missions for row in rows}))
    ax.set_xlabel(f"building: locations (L) × agents (A); {missions} missions per bar")
    ax.set_ylabel("success rate [%] (bars: refimpl, 95 % CI)")
    ax.set_ylim(0, 105)
    handles = dict(zip(*reversed(ax.get_legend_handles_labels()), strict=True))  # label -> artist
    order = [bar[3] for bar in _FIG3_BARS.values()] + ["the paper's Table I"]
    labels = [label for label in order if label in handles]
    ax.legend(
        [handles[label] for label in labels],
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncols=2,
        frameon=False,
        fontsize="small",
    )
    ax.set_title("Fig. 3 — success rate of the dedicated, extended and BM teams")
    return figure
