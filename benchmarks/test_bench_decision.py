"""Time per decision of the extended policy and of BM in buildings of n = 10 … 100,000 rooms.

Reference decisions get exactly what the mission loop passes to ``act``: for the extended policy the
agent's sub-environment (eq. (5)), its location and belief there, its index and team size (eq. (8));
for BM the whole building (η = 1). The belief is the initial one after one scout and one observation.
The twin's figure is one global step of all r agents (decide, observe, update, agree) divided by r.
"""

from __future__ import annotations

import numpy as np
import pytest
from scaling import SIZES, SMOKE_LIMIT, agents_for

from refimpl.baselines import Greedy
from refimpl.distribution import agent_counts
from refimpl.fast import run_mission_batched
from refimpl.firesearch import FireSearch
from refimpl.policies import QPolicy
from refimpl.subenvironments import partition_states


def _skip_in_smoke(smoke: bool, n_rooms: int) -> None:
    if smoke and n_rooms > SMOKE_LIMIT:
        pytest.skip(f"smoke run: n = {n_rooms} > {SMOKE_LIMIT}")


def _state(model: FireSearch) -> tuple[int, np.ndarray]:
    """Location and belief after scouting room 0 and seeing nothing."""
    return 0, model.belief_update(model.initial_belief(), 1, 2)


@pytest.mark.parametrize("n_rooms", SIZES)
def test_decision_extended(benchmark, smoke, pse_networks, n_rooms):
    _skip_in_smoke(smoke, n_rooms)
    r = agents_for(n_rooms)
    blocks = partition_states(n_rooms, 10)
    agent = r - 1  # the last agent: sub-environment (r − 1) mod η, index (r − 1) // η there
    w, local = agent % len(blocks), agent // len(blocks)
    model = FireSearch(len(blocks[w]))
    location, belief = _state(model)
    policy = QPolicy(pse_networks[local % len(pse_networks)], 10)
    n_local = int(agent_counts(r, len(blocks))[w])
    benchmark.extra_info.update(n_rooms=n_rooms, agents=r, per="decision")
    action = benchmark(policy.act, model, location, belief, local, n_local)
    assert 0 <= action < model.n_actions


@pytest.mark.parametrize("n_rooms", SIZES)
def test_decision_bm(benchmark, smoke, n_rooms):
    _skip_in_smoke(smoke, n_rooms)
    r = agents_for(n_rooms)
    model = FireSearch(n_rooms)
    location, belief = _state(model)
    benchmark.extra_info.update(n_rooms=n_rooms, agents=r, per="decision")
    action = benchmark(Greedy().act, model, location, belief, r - 1, r)
    assert 0 <= action < model.n_actions


@pytest.mark.parametrize("n_rooms", SIZES)
def test_step_extended_twin(benchmark, smoke, pse_networks, n_rooms):
    """One global step of a whole mission with the twin (``max_steps=1``), setup included."""
    _skip_in_smoke(smoke, n_rooms)
    r = agents_for(n_rooms)
    team = [QPolicy(network, 10) for network in pse_networks]
    benchmark.extra_info.update(n_rooms=n_rooms, agents=r, per="step of all agents")

    def one_step():
        return run_mission_batched(
            n_rooms, r, team, [np.random.default_rng(0)], max_steps=1, keep_beliefs=False
        )

    (record,) = benchmark.pedantic(one_step, rounds=3 if smoke else 7, warmup_rounds=0 if smoke else 1)
    assert record.iterations == 1
