"""The belief update (n = 10, 100, 1,000 states) beside pomdp_py's ``update_histogram_belief`` on the same
model, consensus, and the Q-network forward (one input and a batch of 1,024)."""

from __future__ import annotations

import numpy as np
import pytest

from refimpl.consensus import FOCUS_WEIGHT, average_consensus, novelty_biased_consensus
from refimpl.fast.kernels import belief_update_rows, novelty_biased_rows
from refimpl.firesearch import END, FireSearch
from refimpl.firesearch_values import DETECTION, END_OBSERVATION, NO_FIRE, U_SPREAD, U_STAY

STATES = (10, 100, 1_000)
SCOUT, OBSERVATION = 1, 2  # scout room 0, see nothing


def _updated(model: FireSearch, steps: int = 3) -> np.ndarray:
    belief = model.initial_belief()
    for k in range(steps):
        belief = model.belief_update(belief, 1 + k % model.n_rooms, 2)
    return belief


@pytest.mark.parametrize("n_states", STATES)
def test_belief_update(benchmark, n_states):
    model = FireSearch(n_states - 1)
    belief = _updated(model)
    benchmark.extra_info.update(n_states=n_states)
    benchmark(model.belief_update, belief, SCOUT, OBSERVATION)


def test_belief_update_rows_1024(benchmark):
    model = FireSearch(999)
    beliefs = np.tile(_updated(model), (1024, 1))
    actions, observations = np.full(1024, SCOUT), np.full(1024, OBSERVATION)
    benchmark.extra_info.update(n_states=1000, rows=1024)
    benchmark(belief_update_rows, model, beliefs, actions, observations)


def _pomdp_py_model(model: FireSearch):
    """The fire-search filter of ``model`` as pomdp_py objects: states 0 (u) … Δ, actions 0 (end) … Δ."""
    pomdp_py = pytest.importorskip("pomdp_py")

    class Index:
        def __init__(self, index: int) -> None:
            self.index = index

        def __hash__(self) -> int:
            return self.index

        def __eq__(self, other: object) -> bool:
            return isinstance(other, Index) and other.index == self.index

    class FireState(Index, pomdp_py.State):
        pass

    class Scout(Index, pomdp_py.Action):
        pass

    class Reading(Index, pomdp_py.Observation):
        pass

    class Drift(pomdp_py.TransitionModel):
        def probability(self, next_state, state, action):
            if action.index == END or state.index != 0:
                return float(next_state.index == state.index)
            return U_STAY if next_state.index == 0 else U_SPREAD / model.n_rooms

    class Sensor(pomdp_py.ObservationModel):
        def probability(self, observation, next_state, action):
            if action.index == END:
                return END_OBSERVATION[observation.index]
            table = DETECTION if next_state.index == action.index else NO_FIRE
            return table[observation.index]

    def histogram(belief: np.ndarray):
        return pomdp_py.Histogram({FireState(s): float(p) for s, p in enumerate(belief)})

    return pomdp_py.update_histogram_belief, histogram, Scout, Reading, Drift(), Sensor()


@pytest.mark.parametrize("n_states", STATES)
def test_belief_update_pomdp_py(benchmark, smoke, n_states):
    """pomdp_py on the same model and belief; its result must equal refimpl's to 1e-12."""
    if smoke and n_states > 100:
        pytest.skip("smoke run: pomdp_py at 1,000 states takes about a second per update")
    model = FireSearch(n_states - 1)
    belief = _updated(model)
    update, histogram, Scout, Reading, transition, sensor = _pomdp_py_model(model)
    current = histogram(belief)
    benchmark.extra_info.update(n_states=n_states)
    rounds = 5 if n_states == 1000 else 20
    updated = benchmark.pedantic(
        update, (current, Scout(SCOUT), Reading(OBSERVATION), sensor, transition), rounds=rounds
    )
    theirs = np.array([updated[s] for s in sorted(updated.get_histogram(), key=lambda s: s.index)])
    assert np.allclose(theirs, model.belief_update(belief, SCOUT, OBSERVATION), rtol=0, atol=1e-12)


def _beliefs(n_agents: int, n_states: int, rng: np.random.Generator) -> np.ndarray:
    b = rng.random((n_agents, n_states))
    return b / b.sum(axis=1, keepdims=True)


@pytest.mark.parametrize(("n_agents", "n_states"), [(3, 11), (8, 26)])
def test_consensus_novelty_biased(benchmark, n_agents, n_states):
    beliefs = _beliefs(n_agents, n_states, np.random.default_rng(0))
    components = np.arange(1, n_agents + 1)
    benchmark.extra_info.update(n_agents=n_agents, n_states=n_states)
    benchmark(novelty_biased_consensus, beliefs, components)


def test_consensus_novelty_biased_batched_1024(benchmark):
    rng = np.random.default_rng(0)
    beliefs = np.stack([_beliefs(3, 11, rng) for _ in range(1024)])
    components = np.tile(np.arange(1, 4), (1024, 1))
    members = np.ones((1024, 3), dtype=bool)
    benchmark.extra_info.update(n_agents=3, n_states=11, rows=1024)
    benchmark(novelty_biased_rows, beliefs, components, members, FOCUS_WEIGHT, "mean")


def test_consensus_average(benchmark):
    beliefs = _beliefs(3, 11, np.random.default_rng(0))
    benchmark.extra_info.update(n_agents=3, n_states=11)
    benchmark(average_consensus, beliefs, ~np.eye(3, dtype=bool))


def test_q_forward_single(benchmark, pse_networks):
    network = pse_networks[0]
    x = FireSearch(10).input_vector(10, FireSearch(10).initial_belief())
    benchmark.extra_info.update(layer_sizes=list(network.layer_sizes))
    benchmark(network.forward, x)


def test_q_forward_bare_numpy(benchmark, pse_networks):
    """The yardstick of ``test_q_forward_single`` (issue 15: ≤ 1.5×): the same weights as a bare
    three-matmul numpy MLP, no checks. Its BLAS products round by the kernel's order, the network's are
    exact digit sums (A-263), so the two agree to rounding, not bitwise."""
    (W0, b0), (W1, b1), (W2, b2) = pse_networks[0].layers
    x = FireSearch(10).input_vector(10, FireSearch(10).initial_belief())

    def bare(x):
        return np.maximum(np.maximum(x @ W0 + b0, 0.0) @ W1 + b1, 0.0) @ W2 + b2

    np.testing.assert_allclose(bare(x), pse_networks[0].forward(x), rtol=1e-12, atol=1e-12)
    benchmark(bare, x)


def test_q_forward_batch_1024(benchmark, pse_networks):
    network = pse_networks[0]
    x = np.random.default_rng(0).random((1024, network.n_inputs))
    benchmark.extra_info.update(layer_sizes=list(network.layer_sizes), rows=1024)
    benchmark(network.forward, x)
