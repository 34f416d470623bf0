"""The fuzz registry of tests/robustness/test_fuzz_api.py, first table: the equations, the model, the
policies and the mission, each as a :class:`Case` (a function and its valid arguments)."""

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from refimpl import (
    completion,
    consensus,
    distribution,
    evaluation,
    pomdp,
    subenvironments,
)
from refimpl.baselines import Greedy
from refimpl.firesearch import END, FireSearch
from refimpl.mission import Mission, replay_mission, run_mission
from refimpl.policies import PolicyError, QPolicy, as_decision_rule
from refimpl.qnet import Adam, QNetwork, train_step

# --- 1. fuzzing -----------------------------------------------------------------------------------------

DOCUMENTED = (ValueError, TypeError)
THREADS = ThreadPoolExecutor(2)


@dataclass(frozen=True)
class Case:
    """A public callable, a factory of valid keyword arguments, and how to fuzz them."""

    call: Callable[..., Any]
    valid: Callable[[], dict[str, Any]]
    sizes: frozenset[str] = frozenset()  # integer arguments that set the amount of work
    paths: frozenset[str] = frozenset()  # file paths: fuzzed only with values that are not paths
    escapes: tuple[type[Exception], ...] = DOCUMENTED
    max_size: int = 12


def beliefs2():
    return np.array([[0.5, 0.5], [0.25, 0.75]])


def net():
    return QNetwork.init(4, 3, (5,), rng=np.random.default_rng(0))


RECORD = run_mission(
    12, 4, [Greedy()], rng=np.random.default_rng(1), pse_rooms=5, max_steps=4, allow_fixed_outcome=True
)


MODEL = FireSearch(3)
B3 = MODEL.initial_belief()
P2 = FireSearch(2).to_pomdp()
ADJACENT = ~np.eye(2, dtype=bool)
D5 = distribution.distribution_matrix(5, 2)
WITH_POLICY = (*DOCUMENTED, PolicyError)


def agent_args(**extra):
    return lambda: {"model": MODEL, "location": 1, "belief": B3, "agent": 0, "n_agents": 2} | extra


CASES = {
    "num_subenvironments": Case(
        subenvironments.num_subenvironments,
        lambda: {"dim_s_env": 25, "delta_s": 10},
        {"dim_s_env", "delta_s"},
    ),
    "partition_states": Case(
        subenvironments.partition_states, lambda: {"dim_s_env": 25, "delta_s": 10}, {"dim_s_env", "delta_s"}
    ),
    "asrp_action": Case(subenvironments.asrp_action, lambda: {"q": np.linspace(0, 1, 11), "e": 6}),
    "agent_counts": Case(distribution.agent_counts, lambda: {"r": 8, "eta": 3}, {"r", "eta"}),
    "distribution_matrix": Case(distribution.distribution_matrix, lambda: {"r": 8, "eta": 3}, {"r", "eta"}),
    "counts_from_matrix": Case(distribution.counts_from_matrix, lambda: {"D": D5}),
    "record_end": Case(completion.record_end, lambda: {"D": D5, "ended": 1}),
    "mission_complete": Case(
        completion.mission_complete,
        lambda: {"counts": [3, 2], "l": 2, "reading": "half", "initial_counts": [3, 2]},
    ),
    "coordinated_action": Case(
        completion.coordinated_action,
        lambda: {
            "policy_action": 3,
            "counts": [3, 2],
            "l": 2,
            "end_action": END,
            "reading": "example",
            "initial_counts": [3, 2],
        },
    ),
    "consensus_step": Case(
        consensus.consensus_step,
        lambda: {"beliefs": beliefs2(), "alpha": np.full((2, 2), 0.3), "adjacency": ADJACENT},
    ),
    "average_consensus": Case(
        consensus.average_consensus,
        lambda: {
            "beliefs": beliefs2(),
            "adjacency": ADJACENT,
            "gain": 0.05,
            "tol": 3e-5,
            "max_iter": 50,
            "drop_probability": 0.1,
            "rng": np.random.default_rng(0),
        },
        {"max_iter"},
    ),
    "novelty_biased_consensus": Case(
        consensus.novelty_biased_consensus,
        lambda: {"beliefs": beliefs2(), "components": [0, -1], "focus_weight": 0.8},
    ),
    "POMDP": Case(
        pomdp.POMDP,
        lambda: {
            "states": P2.states,
            "actions": P2.actions,
            "observations": P2.observations,
            "T": P2.T,
            "O": P2.O,
            "R": np.zeros((3, 3)),
            "gamma": 0.9,
        },
    ),
    "absolute_transition_pomdp": Case(
        pomdp.absolute_transition_pomdp,
        lambda: {
            "states": ("a", "b"),
            "actions": ("x",),
            "observations": ("o", "p"),
            "T_abs": [[0.5, 0.5]],
            "O": [[[1.0, 0.0], [0.0, 1.0]]],
            "R": None,
            "gamma": 0.9,
        },
    ),
    "pomdp.belief_update": Case(
        pomdp.belief_update,
        lambda: {"belief": B3[:3] / B3[:3].sum(), "action": 1, "observation": 0, "pomdp": P2},
    ),
    "pomdp.predict": Case(pomdp.predict, lambda: {"belief": [0.2, 0.3, 0.5], "action": 1, "pomdp": P2}),
    "is_absolute": Case(pomdp.is_absolute, lambda: {"pomdp": P2, "atol": 0.0}),
    "FireSearch": Case(FireSearch, lambda: {"n_rooms": 3}, {"n_rooms"}),
    "FireSearch.predict": Case(MODEL.predict, lambda: {"belief": B3}),
    "FireSearch.observation_probabilities": Case(
        MODEL.observation_probabilities, lambda: {"true_state": 1, "action": 2}
    ),
    "FireSearch.belief_update": Case(
        MODEL.belief_update, lambda: {"belief": B3, "action": 2, "observation": 1}
    ),
    "FireSearch.sample_observation": Case(
        MODEL.sample_observation, lambda: {"true_state": 1, "action": 2, "u": 0.3}
    ),
    "FireSearch.input_vector": Case(
        MODEL.input_vector, lambda: {"location": 3, "belief": B3, "size": 5}, {"size"}
    ),
    "FireSearch.tour_row": Case(MODEL.tour_row, lambda: {"location": 1, "agent": 1, "n_agents": 3}),
    "FireSearch.tour_table": Case(MODEL.tour_table, lambda: {"agent": 1, "n_agents": 3}),
    "FireSearch.room_ranks": Case(MODEL.room_ranks, lambda: {"belief": B3}),
    "FireSearch.u_leads": Case(MODEL.u_leads, lambda: {"belief": B3}),
    "FireSearch.reward_case": Case(MODEL.reward_case, lambda: {"belief": B3}),
    "FireSearch.confidence": Case(MODEL.confidence, lambda: {"belief": B3}),
    "FireSearch.claimed_room": Case(MODEL.claimed_room, lambda: {"belief": B3}),
    "FireSearch.reward": Case(MODEL.reward, lambda: {"belief": B3, "location": 1, "agent": 0, "n_agents": 2}),
    "FireSearch.greedy_action": Case(
        MODEL.greedy_action, lambda: {"belief": B3, "location": 1, "agent": 0, "n_agents": 2}
    ),
    "QNetwork": Case(
        QNetwork, lambda: {"layers": [(np.ones((4, 2)), np.zeros(2)), (np.ones((2, 3)), np.zeros(3))]}
    ),
    "QNetwork.init": Case(
        QNetwork.init,
        lambda: {"n_inputs": 4, "n_outputs": 3, "hidden": (5,), "rng": np.random.default_rng(0)},
        {"n_inputs", "n_outputs", "hidden"},
    ),
    "QNetwork.forward": Case(lambda x: net().forward(x), lambda: {"x": np.ones((2, 4))}),
    "QNetwork.loss_and_gradients": Case(
        lambda x, targets, mask: net().loss_and_gradients(x, targets, mask),
        lambda: {"x": np.ones((2, 4)), "targets": np.zeros((2, 3)), "mask": np.eye(2, 3)},
    ),
    "QNetwork.from_bytes": Case(QNetwork.from_bytes, lambda: {"data": net().to_bytes()}),
    "QNetwork.load": Case(QNetwork.load, lambda: {"path": None}, paths=frozenset({"path"})),
    "QNetwork.save": Case(lambda path: net().save(path), lambda: {"path": None}, paths=frozenset({"path"})),
    "Adam": Case(Adam, lambda: {"lr": 1e-3, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8}),
    "Adam.step": Case(
        lambda network, grads: Adam().step(network, grads),
        lambda: {"network": net(), "grads": [(np.ones((4, 5)), np.ones(5)), (np.ones((5, 3)), np.ones(3))]},
    ),
    "train_step": Case(
        train_step,
        lambda: {
            "network": net(),
            "optimizer": Adam(),
            "x": np.ones((2, 4)),
            "targets": np.zeros((2, 3)),
            "mask": None,
        },
    ),
    "QPolicy": Case(QPolicy, lambda: {"q_function": lambda x: x[:4], "pse_rooms": 3}, {"pse_rooms"}),
    "QPolicy.act": Case(QPolicy(lambda x: x[:4], 3).act, agent_args(), escapes=WITH_POLICY),
    "as_decision_rule": Case(as_decision_rule, lambda: {"policy": Greedy(), "pse_rooms": 3}, {"pse_rooms"}),
    "Greedy.act": Case(Greedy().act, agent_args()),
    "run_mission": Case(
        run_mission,
        lambda: {
            "n_rooms": 12,
            "n_agents": 4,
            "team": [Greedy()],
            "rng": np.random.default_rng(0),
            "pse_rooms": 5,
            "l": 2,
            "reading": "half",
            "max_steps": 5,
            "consensus": "average",
        },
        {"n_rooms", "n_agents", "pse_rooms", "max_steps"},
        escapes=WITH_POLICY,
    ),
    "Mission": Case(
        Mission,
        lambda: {
            "n_rooms": 6,
            "n_agents": 2,
            "team": [Greedy()],
            "pse_rooms": 3,
            "l": 1,  # N_w(0) = [1, 1]: l = 2 would be a fixed outcome
            "replay": (4, np.zeros((3, 2), int)),
        },
        {"n_rooms", "n_agents", "pse_rooms"},
    ),
    "replay_mission": Case(
        replay_mission,
        lambda: {"record": RECORD, "team": [Greedy()]},
        escapes=WITH_POLICY,
    ),
    "wilson_interval": Case(evaluation.wilson_interval, lambda: {"successes": 3, "trials": 10, "z": 1.96}),
    "summarise": Case(evaluation.summarise, lambda: {"records": [RECORD, RECORD]}),
    "mission_generators": Case(
        evaluation.mission_generators, lambda: {"seed": 0, "missions": 3}, {"missions"}
    ),
    "evaluate": Case(
        evaluation.evaluate,
        lambda: {"n_rooms": 6, "n_agents": 2, "team": [Greedy()], "missions": 2, "seed": 0, "max_steps": 3},
        {"n_rooms", "n_agents", "missions", "max_steps"},
        escapes=WITH_POLICY,
        max_size=4,
    ),
}
