"""The sensitivity study's report (§IV-A): Markdown tables, the iteration gap and the heat map."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._validation import check_int, fail
from ..evaluation import Z_95
from ..experiments import PAPER_TABLE_I
from ..files import write_figure
from ..readings import READINGS
from .results import Effect, Study

__all__ = [
    "PAPER_MISSIONS",
    "Gap",
    "format_study",
    "iteration_gap",
    "paper_difference",
    "signed",
    "study_json",
    "variant_meaning",
    "write_heatmap",
]

PAPER_MISSIONS = 100  # the paper's missions per row of Table I (§IV-A, A-284)


class Gap(NamedTuple):
    """How much of Table I's iteration gap to the paper a variant closes (A-225): over the ``rows`` it
    was evaluated on, ``change`` = Σ Δ mean iterations, ``gap`` = Σ (paper's − paper-profile mean)."""

    variant: str
    rows: int
    change: float
    gap: float
    share: float


_PROFILE_MEANINGS = {
    "companion": "companion: every reading of the authors' code (A-180)",
    "companion-eval": "companion-eval: the companion's readings but the reward's (A-222)",
}


def variant_meaning(label: str) -> str:
    """A variant's label with what it means: ``NAME=VALUE`` with its reading's summary and register id,
    or the companion profile (whole, or without its reward readings)."""
    if not isinstance(label, str):
        fail("label", label, "must be a variant label (str)", TypeError)
    if label in _PROFILE_MEANINGS:
        return _PROFILE_MEANINGS[label]
    name, _, _value = label.partition("=")
    reading = {r.name: r for r in READINGS}.get(name)
    if reading is None:
        fail("label", label, "must be 'companion', 'companion-eval' or NAME=VALUE of a reading")
    return f"{label}: {reading.summary} ({reading.register})"


def signed(value: float, digits: int) -> str:
    """``value`` with its sign and ``digits`` decimals; one decimal more where that would read ±0, and
    ``0`` for zero itself (never ``-0``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        fail("value", value, "must be a real number", TypeError)
    if not math.isfinite(value):
        fail("value", value, "must be finite")
    digits = check_int("digits", digits, minimum=0, maximum=15)
    for places in (digits, digits + 1):
        text = f"{value:+.{places}f}"
        if float(text) != 0.0:
            return text
    return f"{0:.{digits}f}"


def _checked(study: Any) -> Study:
    """A study as :func:`refimpl.sensitivity.sensitivity` builds it: effects on rows of Table I (§IV-A),
    the ``paper`` variant first."""
    if not isinstance(study, Study):
        fail("study", study, "must be a refimpl.sensitivity.Study", TypeError)
    if not all(isinstance(effect, Effect) for effect in study.effects):
        fail("study", study, "effects must be refimpl.sensitivity.Effect records", TypeError)
    if not study.variants or study.variants[0] != "paper":
        fail("study", study, "must have the 'paper' variant first: every effect is paired with it")
    for effect in study.effects:
        if (effect.rooms, effect.agents, effect.policy) not in PAPER_TABLE_I:
            fail("study", study, f"holds the row {effect.row!r}, which is not a row of Table I")
    return study


def iteration_gap(study: Study) -> list[Gap]:
    """One :class:`Gap` per variant other than ``paper`` with at least one evaluated row (A-225)."""
    study = _checked(study)
    gaps = []
    for label in study.variants[1:]:
        change = gap = 0.0
        rows = 0
        for effect in study.effects:
            if effect.variant != label or effect.status != "run":
                continue
            base = study.effect("paper", effect.row)
            change += effect.d_iterations[0]
            gap += PAPER_TABLE_I[(effect.rooms, effect.agents, effect.policy)][1] - base.iterations_mean
            rows += 1
        if rows:
            gaps.append(Gap(label, rows, change, gap, change / gap if gap else math.nan))
    return gaps


def _signed(value: tuple[float, float, float], scale: float, digits: int) -> str:
    mean, low, high = (scale * x for x in value)
    return f"{mean:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}]"


def paper_difference(effect: Effect) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """A row's difference from the paper's figure, (mean, low, high) for the success rate and for the mean
    iterations, with a 95 % normal interval that counts both samples: the row's missions and the
    paper's 100 (A-285): √(p̂(1−p̂)/n + p(1−p)/100) and √(s²/n + s_paper²/100)."""
    if not isinstance(effect, Effect) or effect.status != "run":
        fail("effect", effect, "must be an Effect that was run", TypeError)
    paper_success, paper_mean, paper_std = PAPER_TABLE_I[(effect.rooms, effect.agents, effect.policy)]
    p, q, n = effect.success_rate, paper_success / 100, effect.missions
    d_success = p - q
    half = Z_95 * math.sqrt(p * (1 - p) / n + q * (1 - q) / PAPER_MISSIONS)
    d_iterations = effect.iterations_mean - paper_mean
    half_i = Z_95 * math.sqrt(effect.iterations_std**2 / n + paper_std**2 / PAPER_MISSIONS)
    return (d_success, d_success - half, d_success + half), (
        d_iterations,
        d_iterations - half_i,
        d_iterations + half_i,
    )


def _beyond(value: tuple[float, float, float]) -> str:
    return " *" if value[1] > 0 or value[2] < 0 else ""


def format_study(study: Study) -> str:
    """The study as Markdown tables: Table I under the profiles, the effects (``*`` marks an interval that
    excludes zero), the readings not evaluated, the iteration gap, and extended vs dedicated (§IV-A)."""
    study = _checked(study)
    per_row = study.missions * len(study.seeds)
    seeds = ", ".join(map(str, study.seeds))
    lines = [f"Sensitivity of Table I — {per_row} missions per row (seeds {seeds} × {study.missions}), "
             f"l = {study.l}; Δ = variant − paper profile, paired, 95 % interval", ""]  # fmt: skip
    profiles = [label for label in ("paper", "companion") if label in study.variants]
    head = "| row | paper (article) |" + "".join(f" {p} profile |" for p in profiles)
    lines += ["### Table I under the profiles", "", head, "|---|---|" + "---|" * len(profiles)]
    for row in study.rows:
        first = study.effect("paper", row)
        article = PAPER_TABLE_I[(first.rooms, first.agents, first.policy)]
        cells = [f"{article[0]:.0f} %, {article[1]:.2f} ± {article[2]:.2f}"]
        for label in profiles:
            e = study.effect(label, row)
            cells.append(
                f"{100 * e.success_rate:.1f} %, {e.iterations_mean:.2f} ± {e.iterations_std:.2f}"
                if e.status == "run"
                else e.status
            )
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    lines += ["", "### Against the paper's rows (100 missions each, A-285)", "",
              "| row | profile | success − paper (points) | iterations − paper |",
              "|---|---|---|---|"]  # fmt: skip
    for row in study.rows:
        for label in profiles:
            e = study.effect(label, row)
            if e.status == "run":
                gap_s, gap_i = paper_difference(e)
                lines.append(f"| {row} | {label} | {_signed(gap_s, 100, 1)}{_beyond(gap_s)} "
                             f"| {_signed(gap_i, 1, 2)}{_beyond(gap_i)} |")  # fmt: skip
    lines += ["", "### Effects", "", "| variant | row | engine | success | Δ success (points) | iterations "
              "| Δ iterations |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    skipped: dict[tuple[str, str], list[str]] = {}
    untrained: dict[tuple[str, str], list[str]] = {}  # run on weights of other reward readings
    for e in study.effects:
        if e.status == "run" and e.note:
            untrained.setdefault((e.variant, e.note), []).append(e.row)
        if e.variant == "paper":
            continue
        if e.status != "run":
            skipped.setdefault((e.variant, f"{e.status}: {e.note}"), []).append(e.row)
            continue
        ds = _signed(e.d_success, 100, 1) + (" *" if e.success_significant else "")
        di = _signed(e.d_iterations, 1, 2) + (" *" if e.iterations_significant else "")
        lines.append(
            f"| {e.variant} | {e.row} | {e.engine} | {100 * e.success_rate:.1f} % | {ds} "
            f"| {e.iterations_mean:.2f} | {di} |"
        )
    if skipped:
        lines += ["", "Not evaluated:"]
        lines += [f"- {variant} ({'; '.join(rows)}): {why}" for (variant, why), rows in skipped.items()]
    if untrained:
        lines += ["", "Evaluated with weights trained under other reward readings:"]
        lines += [f"- {variant} ({'; '.join(rows)}): {why}" for (variant, why), rows in untrained.items()]
    lines += ["", "### Iteration gap to the paper", "", "| variant | rows | Σ Δ iterations | Σ gap | share |",
              "|---|---|---|---|---|"]  # fmt: skip
    for g in iteration_gap(study):
        lines.append(f"| {g.variant} | {g.rows} | {g.change:+.2f} | {g.gap:+.2f} | {100 * g.share:.0f} % |")
    if study.contrasts:
        lines += ["", "### Extended vs dedicated (paired)", "", "| building | variant | extended | dedicated "
                  "| Δ success (points) | Δ iterations |", "|---|---|---|---|---|---|"]  # fmt: skip
        for c in study.contrasts:
            ds = _signed(c.d_success, 100, 1) + (" *" if c.d_success[1] > 0 or c.d_success[2] < 0 else "")
            di = _signed(c.d_iterations, 1, 2) + (
                " *" if c.d_iterations[1] > 0 or c.d_iterations[2] < 0 else ""
            )
            lines.append(
                f"| {c.rooms}L x {c.agents}A | {c.variant} | {100 * c.extended:.1f} % "
                f"| {100 * c.dedicated:.1f} % | {ds} | {di} |"
            )
    return "\n".join(lines)


def write_heatmap(study: Study, path: Path) -> Path:
    """A heat map of the effects (variants × rows): Δ success in points and Δ mean iterations, the
    significant cells annotated, the unevaluated ones grey (``plot`` extra); returns ``path``."""
    study = _checked(study)
    if not isinstance(path, (str, os.PathLike)):
        fail("path", path, "must be a str or an os.PathLike", TypeError)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError("the heat map needs matplotlib: pip install 'refimpl[plot]'") from exc
    labels = [label for label in study.variants if label != "paper"]
    rows = study.rows
    fig, axes = plt.subplots(1, 2, figsize=(18, 0.42 * len(labels) + 3), constrained_layout=True)
    for ax, (title, attribute, scale, digits) in zip(
        axes, (("Δ success [points]", "d_success", 100, 0), ("Δ mean iterations", "d_iterations", 1, 1)),
        strict=True,
    ):  # fmt: skip
        values = np.full((len(labels), len(rows)), np.nan)
        marked = np.zeros(values.shape, dtype=bool)
        for i, label in enumerate(labels):
            for j, row in enumerate(rows):
                e = study.effect(label, row)
                if e.status == "run":
                    values[i, j] = scale * getattr(e, attribute)[0]
                    marked[i, j] = getattr(e, attribute.replace("d_", "") + "_significant")
        bound = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 1.0
        colours = plt.get_cmap("RdBu_r").with_extremes(bad="0.75")  # grey: not evaluated
        image = ax.imshow(
            np.ma.masked_invalid(values), cmap=colours, vmin=-bound or -1, vmax=bound or 1, aspect="auto"
        )
        for i, j in zip(*np.nonzero(marked), strict=True):
            colour = "white" if abs(values[i, j]) > 0.6 * bound else "black"  # legible on dark cells
            ax.text(j, i, signed(values[i, j], digits), ha="center", va="center", fontsize=7, color=colour)
        ax.set_xticks(range(len(rows)), rows, rotation=60, ha="right", fontsize=8)
        ax.set_yticks(range(len(labels)), [variant_meaning(label) for label in labels], fontsize=8)
        ax.tick_params(axis="y", labelleft=ax is axes[0])  # the variants' meanings once, on the left
        ax.set_title(f"{title} vs paper profile (numbers: 95 % interval excludes 0)", fontsize=10)
        fig.colorbar(image, ax=ax, shrink=0.8)
    per_row = study.missions * len(study.seeds)
    fig.suptitle(f"Sensitivity of Table I to the readings — {per_row} paired missions per row; grey: not "
                 "evaluated (reward readings need retrained weights)")  # fmt: skip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        return write_figure(fig, path, format=path.suffix[1:].lower() or "png", dpi=110)
    finally:
        plt.close(fig)


def study_json(study: Study) -> dict[str, object]:
    """The study as a JSON-ready dict, with its iteration gaps (A-225)."""
    study = _checked(study)
    return study.to_dict() | {"iteration_gap": [gap._asdict() for gap in iteration_gap(study)]}
