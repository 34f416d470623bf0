"""The ``refimpl`` command line.

Every command has ``--help`` with an example; errors print one line (``refimpl: error: …``) and exit 2;
``--json`` prints machine-readable output where a script would read it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import __version__
from .baselines import Greedy
from .blas_threads import one_blas_thread
from .cli_options import (
    CliError,
    Parser,
    chosen_options,
    chosen_readings,
    formatter,
    mission_options,
    profile_options,
    settings,
)
from .cli_safety import check_figure_targets, check_sizes, guarded, write_marked_figures
from .conformance.commands import register as register_conformance
from .evaluation import Evaluation
from .experiments import (
    BUDGET,
    EVALUATION_SEED,
    EVALUATORS,
    PSE,
    SCENARIOS,
    TRAINING_SEED,
    engine_for,
    format_table,
    table_one,
    train_scenarios,
)
from .fast.checkpoints import CHECKPOINT_SECONDS
from .figures import FIG2_CURVES, write_figures
from .files import printable
from .layout import Layout
from .learning import TrainingConfig
from .options import MissionOptions
from .policies import QPolicy
from .policy_saving import locked_target, save_policies
from .policy_store import (
    SHIPPED,
    load_policies,
    require_scenarios,
    scenario_label,
)
from .portability import register as register_portability
from .progress import progress_bar
from .sensitivity.command import register as register_sensitivity
from .show.command import register as register_show
from .training_profiles import training_profile, untrained_readings
from .training_seeds import register as register_training_seeds

__all__ = ["main"]

Handler = Callable[[argparse.Namespace], int]


def _note_weights(configs: Sequence[Any], args: argparse.Namespace) -> None:
    """Say on stderr when the learned policies were trained under other reward readings (A-222, A-241)."""
    note = untrained_readings(configs, chosen_readings(args))
    if note is not None:
        print(f"note: {note}", file=sys.stderr)


POLICIES = ("bm", "extended", "dedicated")


def _team(policy: str, rooms: int, agents: int, weights: Path) -> tuple[list[object], int, list[Any]]:
    """The decision rules, the PSE size and the training configs of the weights for a named policy."""
    if policy == "bm":
        return [Greedy()], rooms, []
    stored = load_policies(weights)
    label = scenario_label(*PSE) if policy == "extended" else scenario_label(rooms, agents)
    if label not in stored:
        raise CliError(f"--policy={policy!r}: no trained {label} team in {weights} (have {sorted(stored)})")
    pse_rooms = PSE[0] if policy == "extended" else rooms
    rules: list[object] = [QPolicy(network, pse_rooms) for network in stored[label].networks]
    return rules, pse_rooms, [stored[label].config]


def _labelled(result: Evaluation) -> dict[str, Any]:
    """An Evaluation as JSON fields, each named (the interval's ends too)."""
    low, high = result.success_interval
    return result.to_dict() | {"success_interval": {"low": low, "high": high, "confidence": 0.95}}


def _paper_row(paper: tuple[float, float, float]) -> dict[str, float]:
    success, mean, std = paper
    return {"success": success, "iterations_mean": mean, "iterations_std": std}


def _readings_json(args: argparse.Namespace) -> dict[str, Any]:
    """The profile and the readings changed from the paper's (Eq. (12)'s ``reading`` apart), as JSON."""
    changed = {
        k: v for k, v in MissionOptions(**chosen_readings(args)).changed_readings().items() if k != "reading"
    }
    return {"profile": args.profile} | ({"readings": changed} if changed else {})


def _print_evaluation(title: str, result: Evaluation, args: argparse.Namespace, engine: str) -> None:
    if args.json:
        settings = {name: getattr(args, name) for name in ("rooms", "agents", "policy", "seed", "l")}
        chosen = MissionOptions(**chosen_readings(args))
        options = {"reading": chosen.reading, "consensus": chosen.consensus, "max_steps": args.max_steps}
        run = {"version": __version__, "engine": engine}
        print(json.dumps(run | settings | options | _readings_json(args) | _labelled(result)))
        return
    low, high = result.success_interval
    print(
        f"{title}: success {100 * result.success_rate:.0f} % (95 % CI {100 * low:.0f}–{100 * high:.0f} %), "
        f"iterations {result.iterations_mean:.2f} ± {result.iterations_std:.2f} "
        f"over {result.missions} missions"
    )


def _mission_setup(args: argparse.Namespace) -> tuple[list[object], dict[str, Any]]:
    """The team and the mission's options of ``evaluate`` (and ``show``, which replays its missions)."""
    if args.policy not in POLICIES:
        raise CliError(f"--policy={args.policy!r}: must be one of {', '.join(POLICIES)}")
    team, pse_rooms, configs = _team(args.policy, args.rooms, args.agents, args.weights)
    _note_weights(configs, args)
    options = {"pse_rooms": pse_rooms, **chosen_options(args)}
    Layout.check_sizes(args.rooms, args.agents)  # first, as the mission checks them
    return team, options


def _cmd_evaluate(args: argparse.Namespace) -> int:
    team, options = _mission_setup(args)
    engine = engine_for(MissionOptions(**options))  # either gives one result
    run = EVALUATORS[engine]
    result = run(args.rooms, args.agents, team, missions=args.missions, seed=args.seed, **options)
    _print_evaluation(f"{args.rooms}L x {args.agents}A, {args.policy}", result, args, engine)
    return 0


def _train(args: argparse.Namespace, folder: Path, shown: Path) -> None:
    """Train every scenario into the policy set ``folder`` (``shown`` as the user spelled it)."""
    if args.episodes is None:
        budget, unit, options = args.budget, "agent transitions", {}
    else:
        budget, unit, options = args.episodes, "episodes", {"episodes": args.episodes}
    chosen = settings(args, training=True)  # A-160 …; a scenario's own settings, A-281
    readings = {scenario: training_profile(args.profile, chosen, scenario) for scenario in SCENARIOS}
    for rooms, agents in SCENARIOS:  # every config checked before the banner: one line for a bad one
        TrainingConfig(n_rooms=rooms, n_agents=agents, transitions=None if options else budget,
                       **options, **readings[rooms, agents])  # fmt: skip
    checkpoints = _checkpoint_folder(getattr(args, "checkpoints", None), folder, shown)
    print(
        f"training {len(SCENARIOS)} scenarios, {budget:,} {unit} each, seed {args.seed} -> "
        f"{printable(shown)}",
        file=sys.stderr,
    )
    started = time.perf_counter()
    with progress_bar(budget * len(SCENARIOS), "training", unit=unit) as bar:
        results = train_scenarios(  # ticks after every episode batch of every scenario
            None if options else budget,
            args.seed,
            progress=lambda done: bar.update(done - bar.n),
            per_scenario=readings,
            checkpoints=checkpoints,
            **options,
        )
    save_policies(results, folder, force=args.force)
    cpu = sum(result.cpu_seconds for result in results)
    resumed = " (summed across their resumes)" if checkpoints is not None else ""
    print(
        f"trained in {time.perf_counter() - started:.0f} s; the trainings took {cpu:,.0f} CPU-s{resumed}",
        file=sys.stderr,
    )


def _checkpoint_folder(folder: Path | None, policy_set: Path, shown: Path) -> Path | None:
    """``--checkpoints``: created when missing; refused when it is not a folder or lies in the policy
    set's folder (which holds the set alone), before any training."""
    if folder is None:
        return None
    if folder.exists() and not folder.is_dir():
        raise CliError(f"--checkpoints={printable(folder)!r}: must be a folder, not a file")
    inside, target = folder.resolve(), policy_set.resolve()
    if inside == target or target in inside.parents:
        raise CliError(
            f"--checkpoints={printable(folder)!r}: must lie outside the policy set's folder "
            f"{printable(shown)!r}, which holds the set alone"
        )
    folder.mkdir(parents=True, exist_ok=True)
    return folder


FIGURES = ("fig2_training_reward.png", "fig3_success_rate.png")


def _cmd_train(args: argparse.Namespace) -> int:
    with locked_target(args.out, force=args.force) as folder:  # a second train --out waits for nothing
        _train(args, folder, args.out)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    weights = args.out / "weights" if args.train else args.weights
    check_figure_targets(args.out, FIGURES)
    if args.train:
        chosen_readings(args)  # the evaluation's readings checked before the training
        with locked_target(weights, force=args.force) as folder:
            _train(args, folder, weights)
    policies = load_policies(weights)
    require_scenarios(policies, [scenario_label(*s) for s in SCENARIOS], str(Path(weights) / "manifest.json"))
    _note_weights([policies[scenario_label(*s)].config for s in SCENARIOS], args)
    started = time.perf_counter()
    n_rows = sum(2 if s == PSE else 3 for s in SCENARIOS)
    with progress_bar(n_rows, "Table I", unit="rows") as bar:

        def advance(label: str) -> None:
            bar.update(1)

        readings = chosen_readings(args)
        engine = engine_for(MissionOptions(**readings), reference=args.reference)
        rows = table_one(
            policies,
            missions=args.missions,
            seed=args.eval_seed,
            engine=engine,
            progress=advance,
            **readings,
        )
    seconds = time.perf_counter() - started
    if args.json:
        seeds = {"evaluation": args.eval_seed} | ({"training": args.seed} if args.train else {})
        table = [
            {"rooms": r.rooms, "agents": r.agents, "policy": r.policy, "paper": _paper_row(r.paper)}
            | _labelled(r.result)
            for r in rows
        ]
        run = {"version": __version__, "engine": engine, "seeds": seeds}
        setting = {"missions": args.missions, "l": MissionOptions().l}  # no run time: the same bytes each run
        print(json.dumps(run | setting | _readings_json(args) | {"rows": table}))
        print(f"(evaluated in {seconds:.1f} s)", file=sys.stderr)
    else:
        l = MissionOptions().l
        chosen = "".join(f", {k}={v}" for k, v in MissionOptions(**readings).changed_readings().items())
        profile_note = "" if args.profile == "paper" else f", profile {args.profile}"
        print(
            f"Table I — {args.missions} missions per row, l = {l}, evaluation seed {args.eval_seed}"
            + profile_note
            + chosen
        )
        print(format_table(rows))
        print(f"(evaluated in {seconds:.1f} s)")
    try:
        paths = write_marked_figures(
            lambda folder: write_figures(policies, rows, folder, fig2=args.fig2), args.out
        )
    except ImportError as exc:
        print(f"figures skipped: {exc}", file=sys.stderr)
    else:
        print("figures: " + ", ".join(printable(p) for p in paths), file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="refimpl",
        description="Reference implementation of the Extended Co-RL-POMDP.",
        formatter_class=formatter,
    )
    parser.add_argument("--version", action="version", version=f"refimpl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    evaluate_parser = sub.add_parser(
        "evaluate",
        help="run missions in one building and print success rate and iterations",
        description="Run --missions missions in a building of --rooms rooms with a team of --agents agents,\n"
        "the fire placed at random in each (seeded from --seed), and print the success rate with its\n"
        "95 % Wilson interval and the iterations, mean ± std (one row of Table I, §IV-A).",
        epilog="examples:\n  refimpl evaluate --rooms 25 --agents 8 --policy bm --missions 100 --seed 0\n"
        "  refimpl evaluate --rooms 25 --agents 8 --policy extended --json",
        formatter_class=formatter,
    )
    _building_options(evaluate_parser)
    evaluate_parser.add_argument("--missions", type=int, default=100, help="number of missions")
    evaluate_parser.add_argument(
        "--json", action="store_true", help="print one JSON object, every field named, instead of a line"
    )
    evaluate_parser.set_defaults(handler=_cmd_evaluate)

    reproduce_parser = sub.add_parser(
        "reproduce",
        help="Table I and Figs. 2-3 of the paper",
        description="Evaluate all 11 rows of Table I (100 missions each, l = 2) beside the paper's numbers "
        "and write Fig. 2 and Fig. 3 as PNG files. With --train, retrain every policy first.",
        epilog="examples:\n  refimpl reproduce\n  refimpl reproduce --train --out out/",
        formatter_class=formatter,
    )
    reproduce_parser.add_argument(
        "--train", action="store_true", help="retrain the PSE and dedicated policies"
    )
    reproduce_parser.add_argument(
        "--out", type=Path, default=Path("out"), help="output folder (default out/)"
    )
    reproduce_parser.add_argument(
        "--weights", type=Path, default=SHIPPED, help="policy set (default: shipped)"
    )
    reproduce_parser.add_argument("--missions", type=int, default=100, help="missions per row (default 100)")
    reproduce_parser.add_argument("--eval-seed", type=int, default=EVALUATION_SEED, help="evaluation seed")
    reproduce_parser.add_argument(
        "--reference",
        action="store_true",
        help="evaluate with the plain reference loop instead of its vectorised twin (same table, slower)",
    )
    reproduce_parser.add_argument(
        "--fig2",
        choices=FIG2_CURVES,
        default="mean",
        help="Fig. 2's curve: the 100-episode mean, or the companion code's running reward (A-283)",
    )
    _training_options(reproduce_parser)
    reproduce_parser.add_argument("--json", action="store_true", help="print the table as JSON")
    reproduce_parser.set_defaults(handler=_cmd_reproduce)

    train_parser = sub.add_parser(
        "train",
        help="train the PSE and dedicated policies into a policy set",
        description="Train one Q-network per agent for 10Lx3A, 18Lx5A, 20Lx6A and 25Lx8A (§II-B) with the "
        "same budget of agent transitions, and write the policy set (the shipped one is made this way). "
        "--profile companion trains as the authors' code: FireModel_ver2.py's replay, targets, reward and NB "
        "consensus (A-160, A-161, A-240, A-241, A-280), and for 20Lx6A FireModel_ver2_POMDP20x6.py's "
        "settings: γ 0.05, ε from 0.3, a replay every 30 episodes of 512 samples and 4,024 steps, 51-step "
        "episodes (A-281; hours of CPU at the default budget).",
        epilog="example (regenerates the shipped weights):\n  refimpl train --out refimpl/weights",
        formatter_class=formatter,
    )
    train_parser.add_argument("--out", type=Path, required=True, help="folder for the policy set")
    train_parser.add_argument(
        "--checkpoints",
        type=Path,
        metavar="DIR",
        help=f"keep each scenario's training state in DIR (every {CHECKPOINT_SECONDS / 60:.0f} minutes and "
        "at the end) and resume from the checkpoints found there: a stopped training started again with "
        "the same flags ends in the same policy set",
    )
    _training_options(train_parser)
    train_parser.set_defaults(handler=_cmd_train)

    register_show(sub, _building_options, _mission_setup)
    register_conformance(sub)
    register_sensitivity(sub)
    register_portability(sub)
    register_training_seeds(sub)
    return parser


def _building_options(parser: argparse.ArgumentParser) -> None:
    """The building, the team, the evaluation seed and the mission's options (evaluate, show)."""
    parser.add_argument("--rooms", type=int, required=True, help="rooms in the building")
    parser.add_argument("--agents", type=int, required=True, help="agents in the team")
    parser.add_argument(
        "--policy",
        default="bm",
        metavar="POLICY",
        help="bm = the greedy baseline BM (§IV-A); extended = the 10Lx3A policy extended by §III; dedicated "
        "= the policy trained for this building (10Lx3A, 18Lx5A, 20Lx6A or 25Lx8A)",
    )
    parser.add_argument("--weights", type=Path, default=SHIPPED, help="policy set (default: the shipped one)")
    parser.add_argument("--seed", type=int, default=0, help="evaluation seed")
    mission_options(parser)


def _training_options(parser: argparse.ArgumentParser) -> None:
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument("--budget", type=int, default=BUDGET, help=f"agent transitions (default {BUDGET:,})")
    budget.add_argument("--episodes", type=int, help="budget in episodes instead of agent transitions")
    parser.add_argument("--seed", type=int, default=TRAINING_SEED, help="training seed (default 0)")
    parser.add_argument("--force", action="store_true", help="replace an existing policy set")
    profile_options(parser)  # one --profile / --set for training and (reproduce) evaluation


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line: every failure is one line on stderr (``refimpl.cli_safety``, A-154)."""
    parser = build_parser()
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error (anywhere on the line)"
    )
    words = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in words
    args = parser.parse_args([word for word in words if word != "--debug"])
    handler: Handler = args.handler

    def run() -> int:
        check_sizes(args)
        one_blas_thread()  # results do not depend on it; speed does
        return handler(args)

    return guarded(run, debug=debug)


if __name__ == "__main__":
    sys.exit(main())
