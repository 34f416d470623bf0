"""One picture of one mission: where the agents went and what they believed, step by step.

:func:`plot_mission` draws a :class:`refimpl.records.MissionRecord` in two panels that share the room axis:

- left, the agents' paths: the room each agent stands in after every global step (home before the first
  step), ``x`` where an agent executed ``end``, the sub-environments' borders (Eq. (5)) and the fire;
- right, the belief over time: for every room, the probability of fire held by the agents of its
  sub-environment, averaged over them (they agree after NB consensus; A-115).

:func:`write_figures` draws the paper's Figs. 2 and 3 (§IV) from a policy set and the rows of Table I.

Needs the optional ``plot`` extra (matplotlib); it is imported only when a figure is drawn, and the figures
are built without pyplot, so no global plotting state is touched and the package imports without it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from ._validation import check_int, check_real_array, fail
from .experiments import PSE, SCENARIOS, TableRow
from .files import write_figure
from .firesearch import END
from .layout import Layout
from .policy_store import StoredPolicy, scenario_label
from .records import NOT_ACTING, MissionRecord

__all__ = [
    "CLIP_PERCENTILES",
    "FIG2_CURVES",
    "agent_paths",
    "bar_kind",
    "belief_history",
    "budget_text",
    "episodes_text",
    "mean_label",
    "plot_mission",
    "reward_limits",
    "running_reward",
    "smoothed",
    "write_figures",
]

HOME = -1  # the path value of an agent still at home h


def _figure_class(caller: str) -> Any:
    """matplotlib's Figure, imported on first use; an ImportError naming the ``plot`` extra without it."""
    try:
        import matplotlib  # noqa: F401  (a stand-in module without the package fails here, not at savefig)
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError(
            f"{caller} needs matplotlib, the optional 'plot' extra: pip install 'refimpl[plot]' ({exc})"
        ) from exc
    return Figure


def _check_record(record: Any) -> MissionRecord:
    if not isinstance(record, MissionRecord):
        fail("record", record, "must be a refimpl.records.MissionRecord", TypeError)
    return record


def _layout(record: MissionRecord) -> Layout:
    """The mission's sub-environments (Eq. (5)) and each agent's sub-environment (Eqs. (8)–(9))."""
    return Layout.of_mission(record.n_rooms, record.n_agents, record.options)


def agent_paths(record: MissionRecord) -> np.ndarray:
    """Building room of every agent after each global step, shape (iterations + 1, r), as floats.

    Row 0 is the start, every agent at home (:data:`HOME` = −1); after scouting room k of its
    sub-environment w an agent stands in building room ``blocks[w].start + k``. From the step it executes
    ``end`` on, an agent's entries are NaN (it has left the mission).
    """
    record = _check_record(record)
    layout = _layout(record)
    paths = np.full((record.iterations + 1, record.n_agents), np.nan)
    paths[0] = HOME
    for t, step in enumerate(record.trace, start=1):
        for i, action in enumerate(step.actions):
            if action in (NOT_ACTING, END):
                continue
            paths[t, i] = layout.blocks[layout.subenv[i]].start + action - 1
    return paths


def belief_history(record: MissionRecord) -> np.ndarray:
    """P(fire in room k) for every building room k over time, shape (n_rooms, iterations + 1) (A-115).

    Column 0 is the initial belief (A-031); column t averages, over the agents of room k's
    sub-environment, their belief after step t that the fire is in room k (ended agents keep their last
    belief). Requires a record whose trace kept the beliefs.
    """
    record = _check_record(record)
    if any(step.beliefs is None for step in record.trace):
        fail("record", record, "has no beliefs in its trace: run the mission with keep_beliefs=True")
    layout = _layout(record)
    history = np.empty((record.n_rooms, record.iterations + 1))
    for w, block in enumerate(layout.blocks):
        members = np.flatnonzero(layout.subenv == w)
        history[block, 0] = layout.models[w].initial_belief()[1:]
        for t, step in enumerate(record.trace, start=1):
            beliefs = cast(tuple[tuple[float, ...], ...], step.beliefs)  # kept: checked above
            history[block, t] = np.mean([beliefs[i][1:] for i in members], axis=0)
    return history


def plot_mission(record: MissionRecord, path: str | os.PathLike[str] | None = None) -> Any:
    """Draw one mission (paths and belief over time, see the module docstring); returns the Figure.

    With ``path`` the figure is also written there, in the format its suffix names (``.png``, ``.svg``,
    ``.pdf`` …; PNG when it has none, and no suffix is added: A-158). Raises ``ImportError`` naming the
    ``plot`` extra when matplotlib is absent.
    """
    record = _check_record(record)
    if path is not None and not isinstance(path, (str, os.PathLike)):
        fail("path", path, "must be None, a str or an os.PathLike", TypeError)
    history = belief_history(record)
    Figure = _figure_class("plot_mission")
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(11, 0.25 * record.n_rooms + 3), layout="constrained")
    paths_axes, belief_axes = figure.subplots(1, 2, sharey=True)
    _draw_paths(paths_axes, record)
    _draw_beliefs(figure, belief_axes, record, history)
    paths_axes.set_ylim(record.n_rooms - 0.5, HOME - 0.5)  # rooms downwards, home on top
    for axes in (paths_axes, belief_axes):
        axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    outcome = "success" if record.success else "failure"
    claimed = "no room" if record.claimed_room is None else f"room {record.claimed_room}"
    figure.suptitle(
        f"{record.n_rooms} rooms × {record.n_agents} agents: {outcome} after {record.iterations} steps "
        f"(fire in room {record.fire_room}, claimed {claimed})"
    )
    if path is not None:  # the format named, so matplotlib adds no suffix to a path without one
        write_figure(figure, path, format=Path(path).suffix[1:].lower() or "png")
    return figure


def _draw_context(axes: Any, record: MissionRecord) -> None:
    for block in _layout(record).blocks[1:]:
        axes.axhline(block.start - 0.5, color="grey", linewidth=0.8)
    axes.axhline(record.fire_room, color="red", linestyle="--", linewidth=1.0, label="fire")


def _draw_paths(axes: Any, record: MissionRecord) -> None:
    paths = agent_paths(record)
    steps = np.arange(paths.shape[0])
    for i in range(record.n_agents):
        line = axes.plot(steps, paths[:, i], marker="o", markersize=3, label=f"agent {i}")[0]
        ended = [t for t, step in enumerate(record.trace, start=1) if step.actions[i] == END]
        last = np.flatnonzero(~np.isnan(paths[:, i]))[-1]
        if ended:
            axes.plot([ended[0]], [paths[last, i]], marker="x", color=line.get_color(), markersize=8)
    if any(END in step.actions for step in record.trace):  # the key of the × markers
        axes.plot(
            [], [], marker="x", color="black", markersize=8, linestyle="none", label="played end (Eq. (11))"
        )
    _draw_context(axes, record)
    axes.set(xlabel="global step", ylabel="room (−1 = home)", title="agents' paths")
    axes.legend(loc="best", fontsize="small")


def _draw_beliefs(figure: Any, axes: Any, record: MissionRecord, history: np.ndarray) -> None:
    image = axes.imshow(
        history,
        aspect="auto",
        interpolation="nearest",
        cmap="viridis",
        vmin=0.0,
        vmax=1.0,
        extent=(-0.5, history.shape[1] - 0.5, record.n_rooms - 0.5, -0.5),
    )
    _draw_context(axes, record)
    axes.set(xlabel="global step", title="belief: P(fire in room)")
    figure.colorbar(image, ax=axes, label="probability")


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
    Figure = _figure_class("write_figures")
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
