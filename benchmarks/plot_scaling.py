"""Draw the decision-time curve (log-log) from a pytest-benchmark JSON file.

    python -m pytest benchmarks --benchmark-only --benchmark-json=bench.json
    python benchmarks/plot_scaling.py bench.json docs/figures/decision_time.png

Needs matplotlib (the ``plot`` extra).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

CURVES = {
    "test_decision_extended": ("extended policy (10L×3A via ASRP), one decision", "C0", "o"),
    "test_decision_bm": ("BM on the whole building, one decision", "C2", "s"),
    "test_step_extended_twin": ("twin: one mission step of all r agents, per agent", "C1", "^"),
}


def curves(results: dict) -> dict[str, list[tuple[int, float]]]:
    """Benchmark name → sorted (n_rooms, median seconds per agent decision)."""
    out: dict[str, list[tuple[int, float]]] = {name: [] for name in CURVES}
    for bench in results["benchmarks"]:
        name = bench["name"].split("[")[0]
        if name in out:
            info = bench["extra_info"]
            per_agent = info["agents"] if name == "test_step_extended_twin" else 1
            out[name].append((info["n_rooms"], bench["stats"]["median"] / per_agent))
    return {name: sorted(points) for name, points in out.items()}


def main(source: str, target: str) -> None:
    data = curves(json.loads(Path(source).read_text(encoding="utf-8")))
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
    main(*sys.argv[1:3])
