"""One whole Table I evaluation (11 rows × 100 missions) with the twin and with the reference loop, and
the peak memory (tracemalloc) of one 100,000-room mission."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from scaling import SMOKE_LIMIT, agents_for

from refimpl.baselines import Greedy
from refimpl.evaluation import evaluate
from refimpl.experiments import PSE, SCENARIOS
from refimpl.fast import evaluate_batched, run_mission_batched
from refimpl.mission import run_mission
from refimpl.policies import QPolicy
from refimpl.policy_store import scenario_label


def _table_rows(policies) -> list[tuple[int, int, list, int]]:
    """(rooms, agents, team, pse_rooms) of every row of Table I, in the paper's order."""
    extended = [QPolicy(n, PSE[0]) for n in policies[scenario_label(*PSE)]]
    rows = []
    for rooms, agents in SCENARIOS:
        if (rooms, agents) != PSE:
            dedicated = [QPolicy(n, rooms) for n in policies[scenario_label(rooms, agents)]]
            rows.append((rooms, agents, dedicated, rooms))
        rows += [(rooms, agents, extended, PSE[0]), (rooms, agents, [Greedy()], rooms)]
    return rows


def _table(evaluate_row, policies, missions: int) -> list:
    return [
        evaluate_row(rooms, agents, team, missions=missions, seed=0, pse_rooms=pse, l=2)
        for rooms, agents, team, pse in _table_rows(policies)
    ]


def test_table_one_twin(benchmark, smoke, policies):
    missions = 2 if smoke else 100
    benchmark.extra_info.update(rows=11, missions_per_row=missions)
    result = benchmark.pedantic(_table, (evaluate_batched, policies, missions), rounds=3 if smoke else 7)
    assert len(result) == 11


def test_table_one_reference(benchmark, smoke, policies):
    """The reference loop on the same rows; its summaries must equal the twin's."""
    missions = 2 if smoke else 100
    benchmark.extra_info.update(rows=11, missions_per_row=missions)
    result = benchmark.pedantic(_table, (evaluate, policies, missions), rounds=1 if smoke else 3)
    assert result == _table(evaluate_batched, policies, missions)


@pytest.mark.parametrize("loop", ["twin", "reference"])
def test_peak_memory_100k_rooms(benchmark, smoke, pse_networks, loop):
    """Peak traced memory of one extended mission (trace without beliefs); timed under tracemalloc."""
    n_rooms = SMOKE_LIMIT if smoke else 100_000
    r = agents_for(n_rooms)
    team = [QPolicy(network, 10) for network in pse_networks]

    def traced() -> int:
        tracemalloc.start()
        try:
            if loop == "twin":
                run_mission_batched(n_rooms, r, team, [np.random.default_rng(0)], keep_beliefs=False)
            else:
                run_mission(n_rooms, r, team, rng=np.random.default_rng(0), keep_beliefs=False)
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    peak = benchmark.pedantic(traced, rounds=1)
    benchmark.extra_info.update(n_rooms=n_rooms, agents=r, peak_bytes=peak, peak_mib=peak / 2**20)
    assert peak > 0


MISSION_READINGS = {
    "paper": {},
    "same-step": {"timing": "same-step"},
    "by-script": {"success_rule": "by-script"},
    "companion-mission": {
        "timing": "same-step",
        "single": "uncoordinated",
        "alignment": "shifted",
        "all_on_one": "scaled",
        "success_rule": "by-script",
        "step_cap": "count-out",
        "fire": "subenvironment",
    },
}


@pytest.mark.parametrize("readings", list(MISSION_READINGS))
def test_twin_readings(benchmark, smoke, policies, readings):
    """The twin under the mission readings (A-235, A-236): 30 rooms × 9 agents, the 10Lx3A team extended,
    1,000 missions (the paper profile's row is the baseline)."""
    missions = 10 if smoke else 1000
    team = [QPolicy(n, PSE[0]) for n in policies[scenario_label(*PSE)]]
    options = {"pse_rooms": PSE[0], "keep_beliefs": False, **MISSION_READINGS[readings]}
    result = benchmark.pedantic(
        evaluate_batched, (30, 9, team), {"missions": missions, **options}, rounds=3 if smoke else 10
    )
    benchmark.extra_info.update(missions=missions, iterations_mean=result.iterations_mean)
