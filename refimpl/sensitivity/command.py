"""``refimpl sensitivity``: the sensitivity study of Table I from the command line (A-220)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from ..files import printable
from ..policy_store import SHIPPED, load_policies
from ..progress import progress_bar
from ..readings import READINGS
from .cluster import dask_executor
from .report import format_study, study_json, write_heatmap
from .study import MISSIONS, SEEDS, sensitivity, variants

__all__ = ["register"]

HEATMAP = "sensitivity.png"

_EPILOG = """examples:
  refimpl sensitivity --out out/                      # the full study: 1,000 missions per row
  refimpl sensitivity --readings alignment,drift --missions 100 --seeds 0,1
  refimpl sensitivity --scheduler local --json        # on a Dask LocalCluster
  refimpl sensitivity --scheduler tcp://host:8786     # on a running Dask scheduler
  refimpl sensitivity --trained companion=weights-companion/   # learned rows under the companion
"""


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: must be comma-separated integers, e.g. 0,1,2,3"
        ) from None


def _names(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


def _trained(text: str) -> tuple[str, Path]:
    label, sep, folder = text.rpartition("=")
    if not sep or not label or not folder:
        raise argparse.ArgumentTypeError(f"{text!r}: must be VARIANT=DIR, e.g. end_tour=added=DIR")
    return label, Path(folder)


def register(subparsers: Any) -> None:
    """Add ``sensitivity`` to an ``add_subparsers()`` object."""
    parser = subparsers.add_parser(
        "sensitivity",
        help="what each reading of an open passage does to Table I",
        description="Evaluate Table I under the paper profile, under each reading changed alone (every "
        "non-default value) and under the companion profile, on the same missions, and print per row the "
        "change in success rate and mean iterations with 95 % intervals of the paired difference (* = the "
        "interval excludes zero). Readings that change the reward are evaluated for BM only unless weights "
        "trained under them are given (--trained). Writes a heat map with the plot extra.",
        epilog=_EPILOG,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )
    names = ", ".join(r.name for r in READINGS)
    parser.add_argument("--weights", type=Path, default=SHIPPED, help="policy set (default: shipped)")
    parser.add_argument(
        "--missions", type=int, default=MISSIONS, help=f"missions per seed (default {MISSIONS})"
    )
    parser.add_argument(
        "--seeds",
        type=_seeds,
        default=SEEDS,
        help="evaluation seeds (default 0,1,2,3: 1,000 missions per row)",
    )
    parser.add_argument("--readings", type=_names, help=f"readings to vary (default all: {names})")
    parser.add_argument("--no-companion", action="store_true", help="leave out the companion profile")
    parser.add_argument(
        "--l",
        type=int,
        default=2,
        help="Eq. (12): a sub-environment with fewer agents left ends the mission (default 2)",
    )
    parser.add_argument(
        "--trained",
        type=_trained,
        action="append",
        default=[],
        metavar="VARIANT=DIR",
        help="a policy set trained under a variant (e.g. companion=DIR, end_tour=added=DIR); repeatable",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on Dask: a scheduler address, or 'local' for a LocalCluster",
    )
    parser.add_argument("--workers", type=int, help="workers of --scheduler local (default: one per core)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder of the heat map (default out/)")
    parser.add_argument("--json", action="store_true", help="print the study as JSON")
    parser.set_defaults(handler=_cmd_sensitivity)


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from ..cli_safety import check_figure_targets

    check_figure_targets(args.out, [HEATMAP])  # before any work: only refimpl's own figure is replaced
    policies = load_policies(args.weights)
    trained = {label: load_policies(folder) for label, folder in args.trained}
    chosen = variants(args.readings, companion=not args.no_companion)  # checks the names first
    started = time.perf_counter()
    with (
        dask_executor(args.scheduler, args.workers) as executor,
        progress_bar(0, "sensitivity", "task") as bar,
    ):
        study = sensitivity(
            policies,
            seeds=args.seeds,
            missions=args.missions,
            readings=args.readings,
            companion=not args.no_companion,
            l=args.l,
            trained=trained,
            executor=executor,
            progress=lambda done, total: _advance(bar, total),
        )
    seconds = time.perf_counter() - started
    if args.json:
        print(json.dumps(study_json(study)))
    else:
        print(format_study(study))
    engines = sorted({(e.variant, e.engine) for e in study.effects if e.engine == "reference"})
    print(f"{len(chosen)} variants in {seconds:.1f} s", file=sys.stderr)
    if engines:
        slow = ", ".join(variant for variant, _ in engines)
        print(f"run by the reference loop (the twin does not run them yet): {slow}", file=sys.stderr)
    try:
        path = write_heatmap(study, args.out / HEATMAP)
    except ImportError as exc:
        print(f"figure skipped: {exc}", file=sys.stderr)
    else:
        print(f"figure: {printable(path)}", file=sys.stderr)
    return 0


def _advance(bar: Any, total: int) -> None:
    if getattr(bar, "total", total) != total:
        bar.total = total
    bar.update(1)
