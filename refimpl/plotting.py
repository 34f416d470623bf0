"""One picture of one mission: where the agents went and what they believed, step by step.

:func:`plot_mission` draws a :class:`refimpl.records.MissionRecord` in two panels that share the room axis:

- left, the agents' paths: the room each agent stands in after every global step (home before the first
  step), ``x`` where an agent executed ``end``, the sub-environments' borders (Eq. (5)) and the fire;
- right, the belief over time: for every room, the probability of fire held by the agents of its
  sub-environment, averaged over them (they agree after NB consensus; A-115).

:mod:`refimpl.figures` draws the paper's Figs. 2 and 3 (§IV).

Needs the optional ``plot`` extra (matplotlib); it is imported only when a figure is drawn, and the figures
are built without pyplot, so no global plotting state is touched and the package imports without it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, cast

import numpy as np

from ._validation import fail
from .figures import figure_class
from .files import write_figure
from .firesearch import END
from .layout import Layout
from .records import NOT_ACTING, MissionRecord

__all__ = ["HOME", "agent_paths", "belief_history", "plot_mission"]

HOME = -1  # the path value of an agent still at home h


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
    Figure = figure_class("plot_mission")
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
