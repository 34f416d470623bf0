"""§IV: the experiments of the paper — Table I and Figs. 2–3.

Four scenarios (10Lx3A, the PSE, and the buildings 18Lx5A, 20Lx6A, 25Lx8A). In each building three teams
are evaluated over 100 missions with l = 2: the dedicated policy trained for the building (η = 1), the PSE
policy extended by §III (sub-environments of 10 rooms, ASRP, Eq. (12)), and the greedy baseline BM on the
whole building. Training gives every scenario the same budget of agent transitions (A-080).
Table I comes from the fast twin or the plain loop, which agree bitwise (A-090).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ._validation import fail
from .baselines import Greedy
from .evaluation import Evaluation, evaluate
from .fast import evaluate_batched, train_batched, twin_can_run
from .fast.checkpoints import Checkpointing
from .learning import TrainingConfig, TrainingResult
from .options import MissionOptions
from .policies import QPolicy
from .policy_store import StoredPolicy, scenario_label
from .sweeps import note, pool_map, sweep

__all__ = [
    "BUDGET",
    "EVALUATORS",
    "PAPER_TABLE_I",
    "PSE",
    "SCENARIOS",
    "TRAINING_SEED",
    "Engine",
    "TableRow",
    "engine_for",
    "format_table",
    "table_one",
    "train_scenarios",
]

Engine = Literal["fast", "reference"]
EVALUATORS: dict[str, Callable[..., Evaluation]] = {"fast": evaluate_batched, "reference": evaluate}
"""The engines of an evaluation: the vectorised twin and the plain loop, which agree bitwise."""

PSE = (10, 3)
SCENARIOS: tuple[tuple[int, int], ...] = (PSE, (18, 5), (20, 6), (25, 8))
BUDGET = 300_000  # agent transitions per scenario
TRAINING_SEED = 0
EVALUATION_SEED = 0

# Table I of the paper: (rooms, agents, policy) -> (success %, iterations mean, iterations std)
PAPER_TABLE_I: dict[tuple[int, int, str], tuple[float, float, float]] = {
    (10, 3, "10Lx3A"): (86, 6.62, 2.93),
    (10, 3, "BM"): (90, 7.08, 2.74),
    (18, 5, "18Lx5A"): (81, 8.26, 4.41),
    (18, 5, "10Lx3A extended"): (89, 6.38, 2.19),
    (18, 5, "BM"): (94, 7.16, 1.89),
    (20, 6, "20Lx6A"): (80, 9.54, 7.69),
    (20, 6, "10Lx3A extended"): (92, 6.49, 2.09),
    (20, 6, "BM"): (94, 7.86, 4.45),
    (25, 8, "25Lx8A"): (76, 10.18, 8.03),
    (25, 8, "10Lx3A extended"): (88, 5.94, 1.03),
    (25, 8, "BM"): (90, 8.54, 4.39),
}


_REPORTS = False  # in the workers of train_scenarios' own process pool: whether to report progress


def _start_worker(reports: bool) -> None:
    global _REPORTS
    _REPORTS = reports


def _units(config: TrainingConfig) -> int:
    """The budget of one training in its own unit: agent transitions, or episodes (A-080)."""
    return config.transitions if config.transitions is not None else int(config.episodes or 0)


def _replay_work(config: TrainingConfig) -> float:
    """The replay work per episode: gradient steps × samples per replay, over the episodes between
    replays. The paper profile gives every scenario the same; the companion's 20-room training (A-281)
    about five times the 10-room one."""
    return config.updates_per_replay * config.batch_size / config.replay_every


_Task = tuple[TrainingConfig, int, int, Checkpointing | None]


def _train_one(task: _Task) -> TrainingResult:
    """One scenario's training with the vectorised twin (byte-identical to :func:`refimpl.learning.train`
    under every reading, A-241, A-280), checkpointed when asked; reports its progress after each episode
    batch when asked."""
    config, seed, index, checkpoint = task
    if not _REPORTS:
        return train_batched(config, seed, checkpoint=checkpoint)
    batches, episodes_per_tick = 0, config.replay_every

    def report(transitions: int) -> None:
        nonlocal batches
        batches += 1
        done = transitions if config.transitions is not None else batches * episodes_per_tick
        note((index, min(done, _units(config))))

    return train_batched(config, seed, progress=report, checkpoint=checkpoint)


def train_scenarios(
    budget: int | None = BUDGET,
    seed: int = TRAINING_SEED,
    *,
    scenarios: Sequence[tuple[int, int]] = SCENARIOS,
    executor: Executor | None = None,
    progress: Callable[[int], None] | None = None,
    per_scenario: Mapping[tuple[int, int], Mapping[str, Any]] | None = None,
    checkpoints: str | os.PathLike[str] | None = None,
    **config: Any,
) -> list[TrainingResult]:
    """Train the PSE and the dedicated teams, one task per scenario (§IV, A-080), with the vectorised
    training twin, and return the results in scenario order. Results do not depend on the executor: each
    task is seeded (A-093). ``budget`` is in agent transitions; for a budget in episodes pass
    ``budget=None, episodes=N``.

    A training run cannot be split (every replay needs all earlier episodes), so the tasks are handed out
    longest first — the most replay work per episode first (:func:`_replay_work`), then fewest agents: a
    smaller team completes more, shorter episodes in the same budget, and the twin's cost grows with the
    number of episode batches — which keeps both cores of a 2-core machine busy until near the end. By
    default a process pool on the local cores runs them; ``executor`` may be any
    :class:`concurrent.futures.Executor` instead.

    ``per_scenario`` maps a scenario (rooms, agents) to config keywords of its own, on top of ``config``
    (a training profile per scenario, :func:`refimpl.training_profiles.training_profile`, A-281).

    ``checkpoints`` is a folder where each training keeps a checkpoint (``<scenario>-seed<seed>.npz``,
    written every :data:`refimpl.fast.checkpoints.CHECKPOINT_SECONDS` and at the end) and resumes from the
    one it finds there: a stopped run started again ends in the same bytes.

    ``progress`` is called with the work done so far, summed over the scenarios, in the budget's unit
    (at most ``budget × len(scenarios)``): after every episode batch of every scenario with the default
    pool, after every finished scenario with another executor.
    """
    own = _checked_per_scenario(per_scenario)
    configs = [
        TrainingConfig(n_rooms=n, n_agents=r, transitions=budget, **(config | dict(own.get((n, r), {}))))
        for n, r in scenarios
    ]
    folder = None if checkpoints is None else Path(checkpoints)
    tasks: list[_Task] = [
        (c, seed, k, None if folder is None else Checkpointing(folder / _checkpoint_name(c, seed)))
        for k, c in enumerate(configs)
    ]
    order = sorted(range(len(tasks)), key=lambda k: (-_replay_work(configs[k]), configs[k].n_agents, k))
    if not tasks:
        return []
    if executor is not None:
        done = 0

        def finished(result: TrainingResult) -> None:
            nonlocal done
            done += _units(result.config)
            if progress is not None:
                progress(done)

        in_order = sweep(_train_one, [tasks[k] for k in order], executor=executor, progress=finished)
        results = dict(zip(order, in_order, strict=True))
        return [results[k] for k in range(len(tasks))]
    return _train_in_pool(tasks, order, progress)


def _checkpoint_name(config: TrainingConfig, seed: int) -> str:
    return f"{scenario_label(config.n_rooms, config.n_agents)}-seed{seed}.npz"


def _checked_per_scenario(per_scenario: Any) -> Mapping[tuple[int, int], Mapping[str, Any]]:
    if per_scenario is None:
        return {}
    if not isinstance(per_scenario, Mapping) or not all(
        isinstance(v, Mapping) for v in per_scenario.values()
    ):
        fail(
            "per_scenario",
            per_scenario,
            "must map (rooms, agents) to a mapping of config keywords",
            TypeError,
        )
    return per_scenario


def _train_in_pool(
    tasks: list[_Task], order: list[int], progress: Callable[[int], None] | None
) -> list[TrainingResult]:
    """:func:`train_scenarios` on a process pool of its own, its workers reporting every episode batch."""
    done = [0] * len(tasks)

    def report() -> None:
        if progress is not None:
            progress(sum(done))

    def noted(payload: tuple[int, int]) -> None:
        index, units = payload
        if units > done[index]:
            done[index] = units
            report()

    def finished(position: int, result: TrainingResult) -> None:
        done[order[position]] = _units(result.config)
        report()

    workers = min(len(tasks), os.cpu_count() or 1)
    in_order = pool_map(  # Ctrl-C, SIGTERM or a dead worker stops every worker at once
        _train_one,
        [tasks[k] for k in order],
        workers,
        initializer=_start_worker,
        initargs=(progress is not None,),
        on_result=finished,
        on_note=noted,
    )
    results = dict(zip(order, in_order, strict=True))
    return [results[k] for k in range(len(tasks))]


@dataclass(frozen=True)
class TableRow:
    """One row of Table I: ours beside the paper's."""

    rooms: int
    agents: int
    policy: str
    result: Evaluation
    paper: tuple[float, float, float]


def table_rows_for(
    rooms: int, agents: int, policies: dict[str, StoredPolicy]
) -> list[tuple[str, Sequence[object], int]]:
    """(policy name, team, PSE rooms) for the teams of one building, in Table I's order."""
    pse = policies[scenario_label(*PSE)]
    extended = [QPolicy(n, PSE[0]) for n in pse.networks]
    if (rooms, agents) == PSE:
        return [(scenario_label(*PSE), extended, PSE[0]), ("BM", [Greedy()], rooms)]
    dedicated = policies[scenario_label(rooms, agents)]
    return [
        (dedicated.label, [QPolicy(n, rooms) for n in dedicated.networks], rooms),
        (f"{pse.label} extended", extended, PSE[0]),
        ("BM", [Greedy()], rooms),
    ]


def engine_for(options: MissionOptions, *, reference: bool = False) -> Engine:
    """The one engine choice: the twin where it runs ``options`` (A-236), else the reference loop; the
    loop too when ``reference`` asks for it."""
    if not isinstance(options, MissionOptions):
        fail("options", options, "must be a refimpl.options.MissionOptions", TypeError)
    if not isinstance(reference, bool):
        fail("reference", reference, "must be True or False", TypeError)
    return "reference" if reference or not twin_can_run(options) else "fast"


def table_one(
    policies: dict[str, StoredPolicy],
    *,
    missions: int = 100,
    seed: int = EVALUATION_SEED,
    scenarios: Sequence[tuple[int, int]] = SCENARIOS,
    engine: Engine = "fast",
    progress: Callable[[str], None] | None = None,
    **options: Any,
) -> list[TableRow]:
    """Evaluate every row of Table I, §IV-A (same seed, so every team of a building faces the same fires).

    ``engine="fast"`` runs the vectorised twin, ``"reference"`` the plain loop of :mod:`refimpl.mission`;
    both give the same rows. ``options`` are mission options (:class:`refimpl.options.MissionOptions`,
    Table I uses the defaults: l = 2).
    """
    if engine not in EVALUATORS:
        fail("engine", engine, f"must be one of {tuple(EVALUATORS)}")
    run = EVALUATORS[engine]
    rows = []
    for rooms, agents in scenarios:
        for name, team, pse_rooms in table_rows_for(rooms, agents, policies):
            if progress is not None:
                progress(f"{rooms}L x {agents}A, {name}")
            result = run(rooms, agents, team, missions=missions, seed=seed, pse_rooms=pse_rooms, **options)
            rows.append(TableRow(rooms, agents, name, result, PAPER_TABLE_I[(rooms, agents, name)]))
    return rows


def format_table(rows: Sequence[TableRow]) -> str:
    """Table I as text, refimpl's figures beside the paper's."""
    if isinstance(rows, (str, bytes)) or not all(isinstance(row, TableRow) for row in rows):
        raise TypeError(f"rows={rows!r:.100}: must be a sequence of TableRow")
    header = (
        f"{'loc.':>4} {'agents':>6}  {'policy':<16} {'success (95 % CI)':>20} {'paper':>6}  "
        f"{'iterations':>13} {'paper':>13}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        r = row.result
        low, high = r.success_interval
        success = f"{100 * r.success_rate:.0f} % ({100 * low:.0f}–{100 * high:.0f})"
        paper_success, paper_mean, paper_std = row.paper
        lines.append(
            f"{row.rooms:>4} {row.agents:>6}  {row.policy:<16} {success:>20} {paper_success:>4.0f} %  "
            f"{r.iterations_mean:>6.2f} ± {r.iterations_std:<5.2f} {paper_mean:>6.2f} ± {paper_std:<5.2f}"
        )
    return "\n".join(line.rstrip() for line in lines)
