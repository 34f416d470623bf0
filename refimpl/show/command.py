"""``refimpl show``: the replay page of mission K of an evaluation seed (the record ``refimpl evaluate``
evaluates as its K-th mission, under the same options and readings)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._validation import check_int, fail
from ..evaluation import mission_generators
from ..mission import run_mission
from .page import write_replay

__all__ = ["register"]

Setup = Callable[[argparse.Namespace], tuple[list[object], dict[str, Any]]]

_EPILOG = """examples:
  refimpl show --rooms 25 --agents 8 --policy extended --seed 3 --out mission.html
  refimpl show --rooms 25 --agents 8 --policy bm --seed 0 --mission 4 --profile companion --out m4.html
"""


def register(subparsers: Any, building: Callable[[argparse.ArgumentParser], None], setup: Setup) -> None:
    """Add ``show`` to an ``add_subparsers()`` object: ``building`` adds the options ``evaluate`` takes
    (building, team, mission options, readings) and ``setup`` turns them into the team and the mission's
    options exactly as ``evaluate`` does."""
    parser = subparsers.add_parser(
        "show",
        help="write an HTML page that replays one mission step by step",
        description="Run mission --mission (K, from 0) of evaluation seed --seed — the K-th mission of\n"
        "`refimpl evaluate` with the same options — and write one self-contained HTML page replaying it:\n"
        "the sub-environments, where each agent goes, its belief before and after consensus, N_w and\n"
        "Eq. (12) per sub-environment, who ends and why, and the outcome. Open it in any browser; it\n"
        "loads nothing from the network.",
        epilog=_EPILOG,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )
    building(parser)
    parser.add_argument("--mission", type=int, default=0, help="K: which mission of the seed (default 0)")
    parser.add_argument("--out", type=Path, required=True, help="the HTML file to write")
    parser.set_defaults(handler=lambda args: _show(args, setup))


def _show(args: argparse.Namespace, setup: Setup) -> int:
    k = check_int("--mission", args.mission, minimum=0)
    if args.out.is_dir() or not args.out.parent.is_dir():  # checked before any work
        fail("--out", str(args.out), "must name a file in an existing folder")
    team, options = setup(args)
    rng = mission_generators(args.seed, k + 1)[k]  # mission k of `evaluate --seed` for any --missions > k
    record = run_mission(args.rooms, args.agents, team, rng=rng, **options)
    title = f"Mission {k} of evaluation seed {args.seed}: {args.rooms}L x {args.agents}A, {args.policy}"
    path = write_replay(record, args.out, title)
    outcome = "success" if record.success else "failure"
    print(f"{path}: {record.iterations} iterations, {outcome}", file=sys.stderr)
    return 0
