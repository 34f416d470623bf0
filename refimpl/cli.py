"""The ``refimpl`` command line.

Every command has ``--help`` with an example; errors print one line (``refimpl: error: …``) and exit 2;
``--json`` prints machine-readable output where a script would read it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence

from .completion import READINGS
from .evaluation import Evaluation, evaluate
from .mission import CONSENSUS_RULES

__all__ = ["main"]

Handler = Callable[[argparse.Namespace], int]


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _formatter(prog: str) -> argparse.HelpFormatter:
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


def _mission_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--l", type=int, default=2, help="eq. (12): agents that must end (default 2)")
    parser.add_argument("--reading", choices=READINGS, default="equation", help="eq. (12) reading (A-005)")
    parser.add_argument("--consensus", choices=CONSENSUS_RULES, default="nb", help="consensus rule (A-063)")
    parser.add_argument("--max-steps", type=int, default=30, help="per-agent step cap (A-064)")


def _team(policy: str, rooms: int, agents: int) -> tuple[list[object], int]:
    """The decision rules and the PSE size for a named policy."""
    from .baselines import Greedy

    if policy == "bm":
        return [Greedy()], rooms
    raise CliError(f"--policy={policy!r}: must be one of bm")


def _print_evaluation(title: str, result: Evaluation, as_json: bool) -> None:
    if as_json:
        print(json.dumps({"scenario": title} | result.to_dict()))
        return
    low, high = result.success_interval
    print(
        f"{title}: success {100 * result.success_rate:.0f} % (95 % CI {100 * low:.0f}–{100 * high:.0f} %), "
        f"iterations {result.iterations_mean:.2f} ± {result.iterations_std:.2f} "
        f"over {result.missions} missions"
    )


def _cmd_evaluate(args: argparse.Namespace) -> int:
    team, pse_rooms = _team(args.policy, args.rooms, args.agents)
    result = evaluate(
        args.rooms,
        args.agents,
        team,
        missions=args.missions,
        seed=args.seed,
        pse_rooms=pse_rooms,
        l=args.l,
        reading=args.reading,
        consensus=args.consensus,
        max_steps=args.max_steps,
    )
    _print_evaluation(f"{args.rooms}L x {args.agents}A, {args.policy}", result, args.json)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="refimpl",
        description="Reference implementation of the Extended Co-RL-POMDP.",
        formatter_class=_formatter,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    evaluate_parser = sub.add_parser(
        "evaluate",
        help="run missions in one building and print success rate and iterations",
        description="Run M missions with independent seeds (a row of Table I).",
        epilog="example:\n  refimpl evaluate --rooms 25 --agents 8 --policy bm --missions 100 --seed 0",
        formatter_class=_formatter,
    )
    evaluate_parser.add_argument("--rooms", type=int, required=True, help="rooms in the building")
    evaluate_parser.add_argument("--agents", type=int, required=True, help="agents in the team")
    evaluate_parser.add_argument(
        "--policy",
        default="bm",
        help="bm (the greedy baseline of §IV-A)",
    )
    evaluate_parser.add_argument("--missions", type=int, default=100, help="number of missions (default 100)")
    evaluate_parser.add_argument("--seed", type=int, default=0, help="evaluation seed (default 0)")
    evaluate_parser.add_argument("--json", action="store_true", help="print one JSON object")
    _mission_options(evaluate_parser)
    evaluate_parser.set_defaults(handler=_cmd_evaluate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except (CliError, ValueError, TypeError, OSError) as exc:
        print(f"refimpl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
