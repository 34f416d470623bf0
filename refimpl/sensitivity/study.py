"""The sensitivity study of Table I (§IV-A): variants, paired missions, effects (A-220).

Table I is evaluated under the ``paper`` profile, under every other value of each reading of
``refimpl.readings.READINGS`` changed alone, and under the ``companion`` profile. Every variant of a
row runs the same missions — mission k of evaluation seed s on the generator ``mission_generators(s, M)[k]``
— so a row's change is a paired difference per mission (A-220), summarised by its mean and a 95 % interval
(A-221). A reading that changes the reward acts on a learned policy only through weights trained under it:
without such weights only BM's rows are evaluated for it (A-222). The tasks (one per row and variant) run
through :func:`refimpl.sweeps.sweep`, i.e. on local processes or on any executor such as a Dask cluster's.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from .._validation import check_int, fail
from ..completion import Eq12Reading, Single, fixed_outcome
from ..distribution import agent_counts
from ..evaluation import mission_generators
from ..experiments import PSE, SCENARIOS, engine_for, table_rows_for
from ..fast import run_mission_batched
from ..mission import run_mission
from ..options import MissionOptions
from ..policy_store import StoredPolicy, scenario_label
from ..readings import PROFILES, READINGS, Reading, profile
from ..subenvironments import partition_states
from ..sweeps import sweep
from ..training_profiles import untrained_readings
from .results import Contrast, Effect, Study, paired_interval

__all__ = ["MISSIONS", "SEEDS", "Variant", "sensitivity", "variants"]

SEEDS = (0, 1, 2, 3)  # evaluation seeds of the default study: 4 × 250 = 1,000 missions per row
MISSIONS = 250  # missions per seed
_BY_NAME = {reading.name: reading for reading in READINGS}


@dataclass(frozen=True)
class Variant:
    """A set of readings to evaluate Table I under: ``label`` is ``"paper"``, ``"NAME=VALUE"`` (one
    reading changed) or ``"companion"``; ``readings`` holds every reading's value."""

    label: str
    readings: Mapping[str, str]

    @property
    def changed(self) -> tuple[Reading, ...]:
        """The readings that differ from the paper profile."""
        return tuple(r for r in READINGS if self.readings[r.name] != r.paper)

    @property
    def retrain(self) -> bool:
        """Whether some changed reading changes the reward (it then needs retrained weights, A-222)."""
        return any(r.retrain for r in self.changed)


def variants(readings: Sequence[str] | None = None, *, companion: bool = True) -> list[Variant]:
    """``paper``, then every non-default value of each reading in ``readings`` (names of
    ``refimpl.readings.READINGS``; default: all, in its order) changed alone, then, if ``companion``,
    ``companion-eval`` (the companion's readings except those of the reward, which need retraining, A-222)
    and ``companion``."""
    chosen = [r.name for r in READINGS] if readings is None else list(_items("readings", readings))
    for name in chosen:
        if not isinstance(name, str):
            fail("readings", name, "must be reading names (str)", TypeError)
        if name not in _BY_NAME:
            fail("readings", name, f"must be reading names among {', '.join(_BY_NAME)}")
    if not isinstance(companion, (bool, np.bool_)):
        fail("companion", companion, "must be True or False", TypeError)
    out = [Variant("paper", profile("paper"))]
    for name in dict.fromkeys(chosen):
        for value in _BY_NAME[name].values[1:]:
            out.append(Variant(f"{name}={value}", profile("paper", {name: value})))
    if companion:
        inert = {r.name: r.paper for r in READINGS if r.retrain}
        out.append(Variant("companion-eval", profile("companion", inert)))
        out.append(Variant("companion", profile("companion")))
    return out


def _items(name: str, value: Any) -> tuple[Any, ...]:
    """The entries of a sequence argument (not a str, bytes or mapping)."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        fail(name, value, "must be a sequence", TypeError)
    try:
        return tuple(value)
    except TypeError:  # a 0-d array
        fail(name, value, "must be a sequence", TypeError)


def _buildings(scenarios: Any) -> tuple[tuple[int, int], ...]:
    """One or more distinct (rooms, agents) buildings of Table I: the report sets each beside the
    paper's row (A-250)."""
    chosen = []
    for item in _items("scenarios", scenarios):
        if not (isinstance(item, (tuple, list)) or (isinstance(item, np.ndarray) and item.ndim == 1)):
            fail("scenarios", scenarios, f"must hold (rooms, agents) pairs, got {item!r}", TypeError)
        pair = tuple(item)
        if len(pair) != 2:
            fail("scenarios", scenarios, f"must hold (rooms, agents) pairs, got {item!r}")
        building = (check_int("scenarios", pair[0], minimum=1), check_int("scenarios", pair[1], minimum=1))
        if building not in SCENARIOS:
            fail("scenarios", scenarios, f"must be buildings of Table I {SCENARIOS} (A-250), got {building}")
        chosen.append(building)
    if not chosen or len(set(chosen)) != len(chosen):
        fail("scenarios", scenarios, "must be one or more distinct buildings of Table I")
    return tuple(chosen)


def _policy_set(name: str, policies: Any, buildings: Sequence[tuple[int, int]]) -> dict[str, StoredPolicy]:
    """A policy set (label -> StoredPolicy) holding the PSE's team and that of every building."""
    if not isinstance(policies, Mapping):
        fail(name, policies, "must be a policy set: a mapping of scenario label to StoredPolicy", TypeError)
    labels = list(dict.fromkeys(scenario_label(*b) for b in [PSE, *buildings]))
    if missing := [label for label in labels if label not in policies]:
        fail(name, policies, f"lacks the teams of {missing}, which these buildings' rows need")
    for label in labels:
        if not isinstance(policies[label], StoredPolicy):
            fail(
                f"{name}[{label!r}]",
                policies[label],
                "must be a refimpl.policy_store.StoredPolicy",
                TypeError,
            )
    return dict(policies)


@dataclass(frozen=True)
class _Task:
    """One row of Table I under one variant: the missions of every seed, in (seed, index) order."""

    rooms: int
    agents: int
    team: tuple[Any, ...]
    pse_rooms: int
    l: int
    readings: tuple[tuple[str, str], ...]  # the mission readings that differ from the paper profile
    seeds: tuple[int, ...]
    missions: int
    engine: str


def _mission_options(task: _Task) -> dict[str, Any]:
    """The options of :func:`refimpl.mission.run_mission` for a task: its readings are option fields."""
    return {"pse_rooms": task.pse_rooms, "l": task.l, "keep_beliefs": False} | dict(task.readings)


def _run_task(task: _Task) -> tuple[np.ndarray, np.ndarray]:
    """(success, iterations) of every mission of ``task``, by the twin or by the reference loop."""
    rngs = [rng for seed in task.seeds for rng in mission_generators(seed, task.missions)]
    options = _mission_options(task)
    if task.engine == "fast":
        records = run_mission_batched(task.rooms, task.agents, list(task.team), rngs, **options)
    else:
        records = [run_mission(task.rooms, task.agents, list(task.team), rng=rng, **options) for rng in rngs]
    success = np.array([record.success for record in records], dtype=bool)
    return success, np.array([record.iterations for record in records], dtype=np.int64)


def _fixed(rooms: int, agents: int, pse_rooms: int, l: int, readings: Mapping[str, str]) -> str | None:
    counts = agent_counts(agents, len(partition_states(rooms, pse_rooms)))
    reading, single = cast(Eq12Reading, readings["reading"]), cast(Single, readings["single"])
    return fixed_outcome(counts, l, reading=reading, single=single)


def _summarise(
    rooms: int, agents: int, policy: str, variant: Variant, engine: str, ours: Any, base: Any
) -> Effect:
    success, iterations = ours
    ddof = 0 if variant.readings["spread"] == "population" else 1
    std = float(iterations.std(ddof=ddof)) if iterations.size > 1 else 0.0
    return Effect(
        rooms,
        agents,
        policy,
        variant.label,
        "run",
        engine,
        missions=int(success.size),
        success_rate=float(success.mean()),
        iterations_mean=float(iterations.mean()),
        iterations_std=std,
        d_success=paired_interval(success.astype(np.float64) - base[0]),
        d_iterations=paired_interval(iterations.astype(np.float64) - base[1]),
    )


def sensitivity(
    policies: Mapping[str, StoredPolicy],
    *,
    seeds: Sequence[int] = SEEDS,
    missions: int = MISSIONS,
    readings: Sequence[str] | None = None,
    companion: bool = True,
    l: int = 2,
    scenarios: Sequence[tuple[int, int]] = SCENARIOS,
    trained: Mapping[str, Mapping[str, StoredPolicy]] | None = None,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Study:
    """Table I under each variant of :func:`variants` (``readings``, ``companion``) and its paired change
    from the ``paper`` profile per row, §IV-A (A-220–A-223).

    Each row of the buildings ``scenarios`` (one or more of Table I's, A-250) runs ``missions`` missions
    for each evaluation seed of ``seeds``, the same ones under every variant. ``trained`` maps a variant
    label (``"end_tour=added"``, ``"companion"``) to a policy set trained under it, used for that
    variant's learned rows; without one, a variant that changes the reward leaves the learned rows
    unevaluated (A-222). A learned row whose weights' manifest records other reward readings than the
    variant's is run, its ``note`` saying so (A-241). Tasks run through :func:`refimpl.sweeps.sweep` on
    ``executor`` (default: local processes); ``progress(done, total)`` is called as each task finishes.
    """
    scenarios = _buildings(scenarios)
    policies = _policy_set("policies", policies, scenarios)
    seeds = tuple(check_int("seeds", seed, minimum=0) for seed in _items("seeds", seeds))
    if not seeds or len(set(seeds)) != len(seeds):
        fail("seeds", seeds, "must be one or more distinct evaluation seeds")
    missions = check_int("missions", missions, minimum=1)
    l = check_int("l", l, minimum=1)
    chosen = variants(readings, companion=companion)
    if trained is not None and not isinstance(trained, Mapping):
        fail("trained", trained, "must be None or a mapping of variant label to policy set", TypeError)
    trained = dict(trained or {})
    for label in trained:
        if label not in [v.label for v in chosen]:
            fail("trained", label, f"must name variants of this study ({', '.join(v.label for v in chosen)})")
        trained[label] = _policy_set(f"trained[{label!r}]", trained[label], scenarios)
    if executor is not None and not isinstance(executor, Executor):
        fail("executor", executor, "must be None or a concurrent.futures.Executor", TypeError)
    if progress is not None and not callable(progress):
        fail("progress", progress, "must be None or a callable progress(done, total)", TypeError)

    plan: list[tuple[Variant, int, int, str, Any]] = []  # (variant, rooms, agents, policy, task or why)
    tasks: dict[_Task, int] = {}
    notes: dict[tuple[str, int, int, str], str] = {}  # learned rows run on weights of another reward
    for variant in chosen:
        rows = _study_rows(policies, scenarios)
        extra = _study_rows(trained[variant.label], scenarios) if variant.label in trained else None
        used_set = trained.get(variant.label, policies)
        mission = tuple(
            (r.name, variant.readings[r.name])
            for r in READINGS
            if r.scope != "summary" and variant.readings[r.name] != r.paper
        )
        engine = engine_for(MissionOptions.of(**dict(mission)))
        for k, (rooms, agents, name, team, pse_rooms) in enumerate(rows):
            learned = name != "BM"
            if extra is not None and learned:
                team = extra[k][3]
            reason = _fixed(rooms, agents, pse_rooms, l, variant.readings)
            if reason is not None:
                plan.append((variant, rooms, agents, name, ("fixed outcome", reason)))
            elif variant.retrain and learned and extra is None:
                why = ", ".join(r.name for r in variant.changed if r.retrain)
                note = f"{why} changes the reward: evaluate with weights trained under it (trained=)"
                plan.append((variant, rooms, agents, name, ("needs retrained weights", note)))
            else:
                task = _Task(rooms, agents, tuple(team), pse_rooms, l, mission, seeds, missions, engine)
                plan.append((variant, rooms, agents, name, tasks.setdefault(task, len(tasks))))
                weights = [used_set[name.removesuffix(" extended")].config] if learned else []
                untrained = untrained_readings(weights, variant.readings)
                if untrained is not None:
                    notes[(variant.label, rooms, agents, name)] = untrained
    task_list = list(tasks)
    done = iter(range(1, len(task_list) + 1))
    report = None if progress is None else (lambda _: progress(next(done), len(task_list)))
    results = sweep(_run_task, task_list, executor=executor, progress=report)

    base: dict[tuple[int, int, str], tuple[np.ndarray, ...]] = {}
    for variant, rooms, agents, name, key in plan:
        if variant.label == "paper" and isinstance(key, int):
            base[(rooms, agents, name)] = tuple(x.astype(np.float64) for x in results[key])
    effects: list[Effect] = []
    for variant, rooms, agents, name, key in plan:
        if not isinstance(key, int):
            effects.append(Effect(rooms, agents, name, variant.label, key[0], note=key[1]))
            continue
        used = task_list[key].engine
        if all(r.scope == "summary" for r in variant.changed) and variant.changed:
            used = "summary"
        paired = base.get((rooms, agents, name))
        if paired is None:
            why = "the paper profile's outcome is fixed here (A-192): no missions to pair with"
            effects.append(Effect(rooms, agents, name, variant.label, "fixed outcome", note=why))
            continue
        effect = _summarise(rooms, agents, name, variant, used, results[key], paired)
        untrained = notes.get((variant.label, rooms, agents, name))
        effects.append(effect if untrained is None else replace(effect, note=untrained))
    contrasts = tuple(
        _contrast(variant.label, rooms, agents, results[extended], results[dedicated])
        for variant, rooms, agents, extended, dedicated in _pairs(plan)
        if variant.label in PROFILES or variant.label == "companion-eval"
    )
    labels = tuple(v.label for v in chosen)
    return Study(seeds, missions, l, labels, tuple(effects), contrasts, tuple(trained))


def _pairs(
    plan: Sequence[tuple[Variant, int, int, str, Any]],
) -> Iterator[tuple[Variant, int, int, int, int]]:
    """(variant, rooms, agents, extended task, dedicated task) for each building with both rows run."""
    keys = {
        (v.label, rooms, agents, name): key for v, rooms, agents, name, key in plan if isinstance(key, int)
    }
    for variant, rooms, agents, name, key in plan:
        if isinstance(key, int) and name.endswith(" extended"):
            dedicated = keys.get((variant.label, rooms, agents, f"{rooms}Lx{agents}A"))
            if dedicated is not None:
                yield variant, rooms, agents, key, dedicated


def _contrast(variant: str, rooms: int, agents: int, extended: Any, dedicated: Any) -> Contrast:
    return Contrast(
        rooms,
        agents,
        variant,
        float(extended[0].mean()),
        float(dedicated[0].mean()),
        paired_interval(extended[0].astype(np.float64) - dedicated[0]),
        paired_interval(extended[1].astype(np.float64) - dedicated[1]),
    )


def _study_rows(
    policies: Mapping[str, StoredPolicy], scenarios: Sequence[tuple[int, int]]
) -> list[tuple[int, int, str, Sequence[Any], int]]:
    """(rooms, agents, policy name, team, PSE rooms) of every row of Table I, in its order."""
    return [
        (rooms, agents, name, team, pse_rooms)
        for rooms, agents in scenarios
        for name, team, pse_rooms in table_rows_for(rooms, agents, dict(policies))
    ]
