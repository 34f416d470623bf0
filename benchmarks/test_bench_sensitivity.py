"""The full default sensitivity study of Table I (every reading × 11 rows × 1,000 paired missions, on
the local cores), and the share of it the twin runs (issue 11 §3; target ≤ 2 minutes on 2 cores).

Each benchmark runs once (a study is minutes, not microseconds). Under ``--benchmark-disable`` (the smoke
run) it is one building, 2 seeds × 3 missions. Readings the twin does not run yet fall back to the
reference loop (the study says which), so the full figure includes that cost; ``twin_only`` measures the
variants the twin runs.
"""

from __future__ import annotations

from refimpl.fast import twin_can_run
from refimpl.options import MissionOptions
from refimpl.policy_store import load_policies
from refimpl.readings import READINGS
from refimpl.sensitivity import sensitivity

SMOKE = {"seeds": (0, 1), "missions": 3, "scenarios": ((18, 5),)}


def _run(smoke: bool, readings: tuple[str, ...] | None = None, companion: bool = True) -> None:
    sizes = SMOKE if smoke else {}
    study = sensitivity(load_policies(), readings=readings, companion=companion, **sizes)
    assert all(effect.status != "run" or effect.missions > 0 for effect in study.effects)


def test_full_default_study(benchmark, smoke):
    benchmark.pedantic(_run, args=(smoke,), rounds=1, iterations=1)


def test_twin_only_study(benchmark, smoke):
    """The variants the twin runs today: paper and every reading all of whose values it runs."""
    twin = tuple(
        r.name for r in READINGS if all(twin_can_run(MissionOptions(**{r.name: v})) for v in r.values)
    )
    benchmark.pedantic(_run, args=(smoke, twin, False), rounds=1, iterations=1)
