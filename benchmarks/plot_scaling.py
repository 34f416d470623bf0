"""Draw the decision-time curve (log-log) from pytest-benchmark JSON files (median over the files).

    python -m pytest benchmarks --benchmark-only --benchmark-json=run1.json   # and run2.json, …
    python benchmarks/plot_scaling.py docs/figures/decision_time.png run1.json run2.json run3.json

Needs matplotlib (the ``plot`` extra).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

CURVES = {
    "test_decision_extended": ("extended policy (10L×3A via ASRP), one decision", "C0", "o"),
    "test_decision_bm": ("BM on the whole building, one decision", "C2", "s"),
    "test_step_extended_twin": ("twin: one-step mission of all r agents, setup incl., per agent", "C1", "^"),
}


def curves(runs: list[dict]) -> dict[str, list[tuple[int, float]]]:
    """Benchmark name → sorted (n_rooms, seconds per agent decision): the median over the runs of
    each run's median."""
    found: dict[str, dict[int, list[float]]] = {name: {} for name in CURVES}
    for run in runs:
        for bench in run["benchmarks"]:
            name = bench["name"].split("[")[0]
            if name in found:
                info = bench["extra_info"]
                per_agent = info["agents"] if name == "test_step_extended_twin" else 1
                found[name].setdefault(info["n_rooms"], []).append(bench["stats"]["median"] / per_agent)
    return {name: sorted((n, statistics.median(t)) for n, t in by_n.items()) for name, by_n in found.items()}


def main(target: str, sources: list[str]) -> None:
    data = curves([json.loads(Path(source).read_text(encoding="utf-8")) for source in sources])
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for name, (label, colour, marker) in CURVES.items():
        if data[name]:
            n, t = zip(*data[name], strict=True)
            ax.loglog(n, [1e6 * s for s in t], marker=marker, color=colour, label=label)
    ax.set_xlabel("rooms n (agents r = 3·⌈n/10⌉)")
    ax.set_ylabel("median time per agent decision [µs]")
    ax.set_title("Decision time vs building size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    Path(target).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
