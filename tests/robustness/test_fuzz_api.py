"""Fuzzing the public API: every public function, started from valid arguments, gets some of them replaced
by arbitrary values (wrong types, NaN, ±inf, empty, huge, wrong shapes, mutated arrays); only ``ValueError``
and ``TypeError`` may escape (and ``PolicyError`` where a policy is run).

Sizes (rooms, agents, steps, iterations …) are fuzzed only up to small values here; absurd sizes are the
CLI's up-front memory check (test_cli_one_line.py).
"""

import contextlib
import functools
import importlib
import importlib.util
import io
import math
import pkgutil
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

from refimpl import (
    _validation,
    completion,
    consensus,
    distribution,
    evaluation,
    experiments,
    fast,
    firesearch20,
    learning,
    network_file,
    plotting,
    policy_store,
    pomdp,
    readings,
    show,
    subenvironments,
    success,
    sweeps,
    training_seeds,
)
from refimpl.baselines import Greedy
from refimpl.firesearch import END, FireSearch
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.mission import Mission, replay_mission, run_mission
from refimpl.options import MissionOptions
from refimpl.policies import PolicyError, QPolicy, as_decision_rule
from refimpl.qnet import Adam, QNetwork, train_step
from refimpl.sensitivity import report as study_report
from refimpl.sensitivity import study as study_design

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
            "l": 1,  # N_w(0) = [1, 1]: l = 2 would be a fixed outcome (A-192)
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
    "belief_update_batched": Case(
        fast.belief_update_batched,
        lambda: {"model": MODEL, "beliefs": np.stack([B3, B3]), "actions": [0, 2], "observations": [3, 1]},
    ),
    "sample_observation_batched": Case(
        fast.sample_observation_batched,
        lambda: {"model": MODEL, "true_states": [0, 2], "actions": [1, 2], "uniforms": [0.1, 0.95]},
    ),
    "input_vector_batched": Case(
        fast.input_vector_batched,
        lambda: {"model": MODEL, "locations": [0, 3], "beliefs": np.stack([B3, B3]), "size": 5},
        {"size"},
    ),
    "reward_batched": Case(
        fast.reward_batched,
        lambda: {
            "model": MODEL,
            "beliefs": np.stack([B3, B3]),
            "locations": [0, 3],
            "agent": [0, 1],
            "n_agents": 2,
        },
    ),
    "greedy_action_batched": Case(
        fast.greedy_action_batched,
        lambda: {
            "model": MODEL,
            "beliefs": np.stack([B3, B3]),
            "locations": [0, 3],
            "agent": 0,
            "n_agents": 1,
        },
    ),
    "novelty_biased_consensus_batched": Case(
        fast.novelty_biased_consensus_batched,
        lambda: {
            "beliefs": np.stack([beliefs2(), beliefs2()]),
            "components": [[0, 1], [-1, 1]],
            "members": [[True, True], [True, False]],
            "focus_weight": 0.8,
        },
    ),
}

TINY_TRAINING = {
    "n_rooms": 2,
    "n_agents": 1,
    "transitions": 5,
    "hidden": (3,),
    "batch_size": 2,
    "memory_size": 4,
}
CASES["TrainingConfig"] = Case(
    TrainingConfig,
    lambda: TINY_TRAINING | {"max_steps": 3, "learning_rate": 1e-3, "beta": 0.98, "epsilon_decay": 0.995},
    {"n_rooms", "n_agents", "transitions", "hidden", "batch_size", "memory_size", "max_steps"},
)
CASES["train"] = Case(
    learning.train, lambda: {"config": TrainingConfig(**TINY_TRAINING), "seed": 0, "progress": None}
)
CASES["agent_paths"] = Case(plotting.agent_paths, lambda: {"record": RECORD})
CASES["belief_history"] = Case(plotting.belief_history, lambda: {"record": RECORD})


# The public functions the first table missed (issue 12), and the argument checkers themselves.
STORE = Path(tempfile.mkdtemp(prefix="refimpl-fuzz-")) / "set"


def npy_bytes(array):
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    return buffer.getvalue()


NPY = npy_bytes(np.ones(3))
ONE_NET = (QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0)),)
policy_store.save_policies(
    [TrainingResult(TrainingConfig(**TINY_TRAINING), 0, ONE_NET, np.zeros(2), 5)], STORE
)
CASES["run_mission_batched"] = Case(
    fast.run_mission_batched,
    lambda: {"n_rooms": 6, "n_agents": 2, "team": [Greedy()], "rngs": evaluation.mission_generators(0, 2)},
    {"n_rooms", "n_agents"},
    escapes=WITH_POLICY,
    max_size=6,
)
CASES["evaluate_batched"] = Case(
    fast.evaluate_batched,
    lambda: {"n_rooms": 6, "n_agents": 2, "team": [Greedy()], "missions": 2, "seed": 0, "max_steps": 3},
    {"n_rooms", "n_agents", "missions", "max_steps"},
    escapes=WITH_POLICY,
    max_size=6,
)
CASES["train_batched"] = Case(
    fast.train_batched,
    lambda: {"config": TrainingConfig(**TINY_TRAINING), "seed": 0, "progress": None},
)
CASES["load_policies"] = Case(
    policy_store.load_policies, lambda: {"directory": STORE}, paths=frozenset({"directory"})
)
CASES["save_policies"] = Case(
    lambda results, force: policy_store.save_policies(results, STORE, force=force),
    lambda: {
        "results": [TrainingResult(TrainingConfig(**TINY_TRAINING), 0, ONE_NET, np.zeros(2), 5)],
        "force": True,
    },
)
CASES["check_target"] = Case(
    policy_store.check_target, lambda: {"directory": STORE, "force": True}, paths=frozenset({"directory"})
)
CASES["scenario_label"] = Case(policy_store.scenario_label, lambda: {"n_rooms": 10, "n_agents": 3})
CASES["table_one"] = Case(
    lambda missions, seed, l: experiments.table_one(
        policy_store.load_policies(), missions=missions, seed=seed, l=l, scenarios=[(10, 3)]
    ),
    lambda: {"missions": 1, "seed": 0, "l": 2},
    {"missions"},
    max_size=3,
)
CASES["train_scenarios"] = Case(  # the budget stays 5: None means the default 300,000 transitions (A-170)
    lambda seed: experiments.train_scenarios(
        5, seed, scenarios=[(2, 1)], executor=THREADS, hidden=(3,), batch_size=2, memory_size=4
    ),
    lambda: {"seed": 0},
)
CASES["format_table"] = Case(experiments.format_table, lambda: {"rows": []})
CASES["sweep"] = Case(
    sweeps.sweep, lambda: {"function": abs, "tasks": [1, -2], "executor": THREADS, "progress": None}
)
CASES["EvaluationTask"] = Case(
    sweeps.EvaluationTask,
    lambda: {"n_rooms": 6, "n_agents": 2, "team": (Greedy(),), "missions": 2, "seed": 0, "options": {}},
    {"n_rooms", "n_agents", "missions"},
)
CASES["run_evaluation"] = Case(
    sweeps.run_evaluation, lambda: {"task": sweeps.EvaluationTask(6, 2, (Greedy(),), 2)}
)
CASES["evaluate_sweep"] = Case(
    sweeps.evaluate_sweep,
    lambda: {"tasks": [sweeps.EvaluationTask(6, 2, (Greedy(),), 2)], "executor": THREADS},
)
CASES["decode_layers"] = Case(network_file.decode_layers, lambda: {"data": net().to_bytes(), "source": "x"})
CASES["read_npy"] = Case(network_file.read_npy, lambda: {"data": NPY, "source": "x", "kinds": "f"})
CASES["check_int"] = Case(
    lambda value: _validation.check_int("n", value, minimum=0, maximum=9), lambda: {"value": 3}
)
CASES["check_int_array"] = Case(
    lambda value: _validation.check_int_array("n", value), lambda: {"value": [3, 4]}
)
CASES["check_real_array"] = Case(
    lambda value: _validation.check_real_array("x", value, ndim=1), lambda: {"value": [0.5]}
)
CASES["check_probability_vector"] = Case(
    lambda value: _validation.check_probability_vector("p", value), lambda: {"value": [0.5, 0.5]}
)
CASES["Greedy"] = Case(Greedy, dict)
CASES["coordination_applies"] = Case(
    completion.coordination_applies, lambda: {"eta": 2, "single": "uncoordinated"}
)
CASES["fixed_outcome"] = Case(
    completion.fixed_outcome,
    lambda: {"initial_counts": [3, 2], "l": 2, "reading": "half", "single": "coordinated"},
)
CASES["profile"] = Case(readings.profile, lambda: {"name": "companion", "overrides": {}})
CASES["training_profile"] = Case(readings.training_profile, lambda: {"name": "companion", "overrides": {}})
CASES["trained_under"] = Case(readings.trained_under, lambda: {"configs": [TrainingConfig()]})
CASES["untrained_readings"] = Case(
    readings.untrained_readings,
    lambda: {"configs": [TrainingConfig()], "chosen": readings.profile("companion")},
)
CASES["twin_trains"] = Case(fast.twin_trains, lambda: {"config": TrainingConfig(end_tour="added")})
CASES["MissionOptions"] = Case(
    MissionOptions,
    lambda: {
        "pse_rooms": 5,
        "l": 2,
        "reading": "half",
        "max_steps": 4,
        "consensus": "average",
        "message_loss": 0.1,
    },
    {"pse_rooms", "max_steps"},
)


@functools.cache
def shipped():
    """The shipped policy set, read once."""
    return policy_store.load_policies()


@functools.cache
def pse_rows():
    """Table I's rows of the PSE's building (10L x 3A), one mission each."""
    return tuple(experiments.table_one(shipped(), missions=1, scenarios=[experiments.PSE]))


CASES["smoothed"] = Case(plotting.smoothed, lambda: {"values": np.linspace(-5.0, 5.0, 7), "window": 3})
CASES["reward_limits"] = Case(plotting.reward_limits, lambda: {"rewards": np.linspace(-5.0, 5.0, 7)})
CASES["budget_text"] = Case(plotting.budget_text, lambda: {"policies": list(shipped().values())})
CASES["bar_kind"] = Case(plotting.bar_kind, lambda: {"row": pse_rows()[0]})
CASES["episodes_text"] = Case(plotting.episodes_text, lambda: {"n": 3})
CASES["mean_label"] = Case(plotting.mean_label, lambda: {"n": 30, "window": 10})
CASES["replay_frames"] = Case(show.replay_frames, lambda: {"record": RECORD})
CASES["replay_page"] = Case(show.replay_page, lambda: {"record": RECORD, "title": "a mission"})
CASES["write_replay"] = Case(
    show.write_replay,
    lambda: {"record": RECORD, "path": STORE.parent / "replay.html", "title": None},
    paths=frozenset({"path"}),
)
HAS_MATPLOTLIB = importlib.util.find_spec("matplotlib") is not None
FIGURES = STORE.parent / "figures"
if HAS_MATPLOTLIB:  # the plot extra: without it the figure writers are exempt (see EXEMPT)
    CASES["plot_mission"] = Case(plotting.plot_mission, lambda: {"record": RECORD, "path": None})
    CASES["write_figures"] = Case(
        plotting.write_figures,
        lambda: {"policies": dict(shipped()), "rows": list(pse_rows()), "folder": FIGURES},
        paths=frozenset({"folder"}),
    )


def tiny_study_args():
    """The sensitivity study at its smallest: the PSE's building, the spread reading, 2 seeds x 1 mission."""
    return {
        "policies": dict(shipped()),
        "seeds": (0, 1),
        "missions": 1,
        "readings": ("spread",),
        "companion": False,
        "l": 2,
        "scenarios": ((10, 3),),
        "trained": None,
        "executor": THREADS,
        "progress": None,
    }


@functools.cache
def tiny_study():
    return study_design.sensitivity(**tiny_study_args())


def entered_executor(scheduler, workers):
    with study_design.dask_executor(scheduler, workers) as executor:
        return executor


CASES["sensitivity"] = Case(study_design.sensitivity, tiny_study_args, {"missions"}, max_size=3)
CASES["variants"] = Case(study_design.variants, lambda: {"readings": ("spread", "drift"), "companion": True})
CASES["dask_executor"] = Case(entered_executor, lambda: {"scheduler": None, "workers": None})
CASES["format_study"] = Case(study_report.format_study, lambda: {"study": tiny_study()})
CASES["iteration_gap"] = Case(study_report.iteration_gap, lambda: {"study": tiny_study()})
CASES["study_json"] = Case(study_report.study_json, lambda: {"study": tiny_study()})
CASES["signed"] = Case(study_report.signed, lambda: {"value": -0.3, "digits": 0})
CASES["variant_meaning"] = Case(study_report.variant_meaning, lambda: {"label": "alignment=shifted"})
CASES["paper_difference"] = Case(study_report.paper_difference, lambda: {"effect": tiny_study().effects[0]})
CASES["running_reward"] = Case(
    plotting.running_reward, lambda: {"values": np.array([1.0, -2.0]), "rate": 0.05}
)
CASES["t_quantile_975"] = Case(training_seeds.t_quantile_975, lambda: {"df": 4}, {"df"})
CASES["training_interval"] = Case(training_seeds.training_interval, lambda: {"values": [0.9, 0.92, 0.88]})
CASES["seed_rows"] = Case(
    training_seeds.seed_rows,
    lambda: {"sets": {0: dict(shipped())}, "missions": 1, "seeds": (0,)},
    {"missions"},
    max_size=2,
)
CASES["format_seed_study"] = Case(
    training_seeds.format_seed_study,
    lambda: {
        "rows": [
            training_seeds.SeedRow(
                10, 3, "10Lx3A", (0, 1), (0.9, 0.92), (5.8, 5.9), (0.02, 0.02), (0.1, 0.1), 1000
            )
        ]
    },
)
if HAS_MATPLOTLIB:
    CASES["write_heatmap"] = Case(
        study_report.write_heatmap,
        lambda: {"study": tiny_study(), "path": FIGURES / "sensitivity.png"},
        paths=frozenset({"path"}),
    )
CASES["tour_row_20"] = Case(firesearch20.tour_row_20, lambda: {"location": 20, "agent": 1})


def claim_args():
    """A finished mission of 5 rooms (sub-environments of 3 and 2) and 3 agents, two in the first."""
    return {
        "rule": "scaled",
        "models": [FireSearch(3), FireSearch(2)],
        "starts": [0, 3],
        "subenv": [0, 1, 0],
        "local": [0, 0, 1],
        "beliefs": [
            np.array([0.1, 0.6, 0.2, 0.1]),
            np.array([0.2, 0.5, 0.3]),
            np.array([0.4, 0.3, 0.2, 0.1]),
        ],
        "fire_room": 2,
    }


CASES["claim"] = Case(success.claim, claim_args)

try:
    from refimpl.parallel_env import FireSearchParallelEnv
except ImportError:  # the pettingzoo extra is absent
    FireSearchParallelEnv = None

if FireSearchParallelEnv is not None:

    def env_step(a0, a1, a2):
        env = FireSearchParallelEnv(12, 3, pse_rooms=5, l=1)  # N_w(0) = [1, 1, 1] (A-192)
        env.reset(seed=0)
        return env.step({"agent_0": a0, "agent_1": a1, "agent_2": a2})

    CASES["FireSearchParallelEnv"] = Case(
        FireSearchParallelEnv,
        lambda: {"n_rooms": 12, "n_agents": 3, "pse_rooms": 5, "l": 2, "reading": "half", "max_steps": 5},
        {"n_rooms", "n_agents", "pse_rooms", "max_steps"},
    )
    CASES["FireSearchParallelEnv.reset"] = Case(
        lambda seed, options: FireSearchParallelEnv(12, 3, pse_rooms=5, l=1).reset(
            seed=seed, options=options
        ),
        lambda: {"seed": 0, "options": {}},
    )
    CASES["FireSearchParallelEnv.step"] = Case(env_step, lambda: {"a0": 1, "a1": 2, "a2": END})


HUGE_INTS = (2**31, 2**63 - 1, 2**63, 2**64, 10**30, -(2**63) - 1, -(10**30))
FIXED = (
    None,
    True,
    False,
    0,
    -1,
    1,
    2,
    0.0,
    -0.0,
    0.5,
    1.5,
    -1e-300,
    5e-324,
    1e308,
    math.nan,
    math.inf,
    -math.inf,
    1j,
    "",
    "1",
    "end",
    b"1",
    [],
    [[]],
    [1, [2]],
    (),
    {},
    {"a": 1},
    set(),
    object(),
    Fraction(1, 2),
    Decimal("NaN"),
    range(3),
    len,
    lambda *args: np.nan,
    np.float64(np.nan),
    np.int64(2),
    np.bool_(True),
    np.array(np.nan),
    np.array([]),
    np.zeros((0, 3)),
    np.full(3, np.nan),
    np.array([np.inf, -np.inf]),
    np.array([0.5, 0.5]),
    np.array([1e308, 1e308]),
    np.array([0.5, 0.5], dtype=np.float32),
    np.array([1, 0], dtype=bool),
    np.array(["a", "b"]),
    np.array([1 + 2j]),
    np.array([None, 1], dtype=object),
    np.ones((2, 2, 2)),
    np.arange(3),
    np.datetime64("2020-01-01"),
)

ARRAYS = st.one_of(
    arrays(np.float64, array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)),
    arrays(np.int64, array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=4)),
    arrays(np.bool_, array_shapes(min_dims=1, max_dims=2, min_side=0, max_side=4)),
    arrays(np.complex128, array_shapes(min_dims=1, max_dims=1, min_side=1, max_side=3)),
)


def not_a_path(value):
    return not isinstance(value, (str, Path))


def small(limit):
    return lambda value: not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value <= limit


@st.composite
def mutated(draw, value, is_size):
    """The valid ``value`` with one thing broken: an entry, the dtype or the shape."""
    try:
        array = np.array(value)
    except ValueError:  # ragged, e.g. a list of (W, b) pairs
        return draw(st.sampled_from(FIXED))
    if array.dtype.kind not in "biuf" or array.ndim == 0:
        return draw(st.sampled_from(FIXED))
    kind = draw(st.sampled_from(["entry", "dtype", "shape"]))
    if kind == "entry" and array.size:
        broken = array.astype(np.float64)
        index = tuple(draw(st.integers(0, n - 1)) for n in broken.shape)
        pool = [math.nan, math.inf, -math.inf, -1e-300, 1e308, -1.0, 0.0, 2.0]
        broken[index] = draw(st.sampled_from(pool if is_size else [*pool, 1e30]))
        return broken
    if kind == "dtype":
        return array.astype(
            draw(st.sampled_from([np.float32, np.int64, np.bool_, np.complex128, np.str_, object]))
        )
    shapes = [array[..., :-1], array[None], array.ravel(), array.T, np.empty((0, *array.shape[1:]))]
    return draw(st.sampled_from(shapes))


def bad_values(value, is_size, is_path, max_size):
    huge = st.nothing() if is_size else st.sampled_from(HUGE_INTS)
    integers = st.integers(-(2**70), max_size) if is_size else st.integers()
    pool = st.one_of(
        st.sampled_from(FIXED),
        huge,
        integers,
        st.floats(),
        ARRAYS,
        mutated(value, is_size) if value is not None else st.nothing(),
    )
    pool = pool.filter(not_a_path) if is_path else pool
    return pool.filter(small(max_size)) if is_size else pool


@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz_cases_start_from_valid_arguments(name):
    case = CASES[name]
    if case.paths:
        pytest.skip("a path case has no valid starting value that leaves no file behind")
    case.call(**case.valid())


@pytest.mark.parametrize("name", sorted(CASES))
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_only_documented_errors_escape(name, data):
    case = CASES[name]
    kwargs = case.valid()
    names = sorted(kwargs)
    if not names:
        return  # nothing to fuzz: the case takes no argument
    replaced = data.draw(st.lists(st.sampled_from(names), min_size=1, unique=True), label="replaced")
    for arg in replaced:
        values = bad_values(kwargs[arg], arg in case.sizes, arg in case.paths, case.max_size)
        kwargs[arg] = data.draw(values, label=arg)
    with contextlib.suppress(*case.escapes):
        case.call(**kwargs)


# Bugs the fuzzing found in other modules, fixed; these tests keep them fixed.


def test_greedy_act_checks_its_model():
    with pytest.raises(TypeError, match=r"model=None"):
        Greedy().act(None, 1, B3, 0, 2)


def test_qpolicy_act_checks_its_model():
    with pytest.raises(TypeError, match=r"model=None"):
        QPolicy(lambda x: x[:4], 3).act(None, 1, B3, 0, 2)


def test_replay_mission_checks_its_record():
    with pytest.raises(TypeError, match=r"record=None"):
        replay_mission(None, [Greedy()])


def test_summarise_checks_its_records():
    with pytest.raises(TypeError, match=r"records"):
        evaluation.summarise(["not a record"])


@pytest.mark.parametrize("broken", ["network", "optimizer"])
def test_train_step_checks_network_and_optimizer(broken):
    kwargs = {"network": net(), "optimizer": Adam(), "x": np.ones((2, 4)), "targets": np.zeros((2, 3))}
    kwargs[broken] = None
    with pytest.raises(TypeError, match=rf"{broken}=None"):
        train_step(**kwargs)


def test_agent_counts_rejects_counts_beyond_int64():
    with pytest.raises(ValueError, match=r"r="):
        distribution.agent_counts(2**63, 1)


@pytest.mark.parametrize("function", [fast.reward_batched, fast.greedy_action_batched])
def test_batch_team_arguments_beyond_int64(function):
    with pytest.raises(ValueError, match=r"agents?=\d+: must be <= 9223372036854775807"):
        function(MODEL, np.stack([B3, B3]), [0, 3], 2**63, 2**64)


@pytest.mark.parametrize(
    ("location", "agent", "pattern"),
    [(25, 0, r"location=25: must be <= 20 \(rooms 0 … 19, home 20\)"), (3, -1, r"agent=-1: must be >= 0")],
)
def test_tour_row_20_checks_location_and_agent(location, agent, pattern):
    with pytest.raises(ValueError, match=pattern):
        firesearch20.tour_row_20(location, agent)


@pytest.mark.parametrize(
    ("arg", "value", "pattern"),
    [
        ("starts", [0, 2], r"starts=\[0, 2\]: starts\[1\] must be 3: 0, then each start plus"),
        ("subenv", [0, 2, 0], r"subenv=\[0, 2, 0\]: subenv\[1\] must name one of the 2 sub-environments"),
        ("subenv", [0, 0, 0], r"subenv=\[0, 0, 0\]: must give every sub-environment an agent"),
        ("local", [0, 0, 2], r"local=\[0, 0, 2\]: sub-environment 0 must hold agents 0, 1, … once each"),
        ("beliefs", [np.ones(4) / 4] * 3, r"beliefs\[1\]=.*: must have its model's n_rooms \+ 1 = 3 entries"),
        ("beliefs", [np.ones(4) / 4, np.ones(3), np.ones(4)], r"beliefs\[1\]=.*: must sum to 1 within"),
        ("beliefs", [np.ones(4) / 4, np.ones(3) / 3, np.array([np.nan, 1, 0, 0])], r"beliefs\[2\]=.*finite"),
        ("beliefs", [np.array([1.5, -0.5, 0, 0]), np.ones(3) / 3, np.ones(4) / 4], r"beliefs\[0\]=.*>= 0"),
        ("fire_room", 5, r"fire_room=5: must be a room of the building, < 5"),
        ("rule", "best", r"rule='best': must be one of"),
    ],
)
def test_claim_checks_the_layout_and_beliefs_it_is_given(arg, value, pattern):
    """A-187: claim used to check only the rule, and answered for a layout no mission has."""
    with pytest.raises(ValueError, match=pattern):
        success.claim(**claim_args() | {arg: value})


@pytest.mark.parametrize(
    ("call", "error", "pattern"),
    [
        (lambda: plotting.budget_text([]), ValueError, r"policies=\[\]: must hold at least one trained team"),
        (
            lambda: plotting.budget_text(shipped()),
            TypeError,
            r"policies=.*: must be an iterable of StoredPolicy",
        ),
        (
            lambda: plotting.smoothed([True, False]),
            TypeError,
            r"values=\[True, False\]: must be an array of real",
        ),
        (lambda: plotting.smoothed([1.0], window=0), ValueError, r"window=0: must be >= 1"),
        (lambda: plotting.reward_limits([]), ValueError, r"rewards=.*: must hold at least one episode"),
        (
            lambda: plotting.reward_limits([1e308, -1e308]),
            ValueError,
            r"rewards=.*: must sum within the float64",
        ),
        (lambda: plotting.bar_kind(None), TypeError, r"row=None: must be a refimpl.experiments.TableRow"),
        (
            lambda: plotting.write_figures({"10Lx3A": shipped()["10Lx3A"]}, pse_rows(), FIGURES),
            ValueError,
            r"policies=.*: lacks the teams of \['18Lx5A', '20Lx6A', '25Lx8A'\]",
        ),
        (
            lambda: plotting.write_figures(shipped(), [], FIGURES),
            ValueError,
            r"rows=\[\]: must be one or more",
        ),
        (lambda: plotting.write_figures(shipped(), pse_rows(), 3), TypeError, r"folder=3: must be a str"),
    ],
)
def test_figure_helpers_check_their_arguments(call, error, pattern):
    """Issue 14's figure helpers: a set without a scenario was a KeyError, no team "different budgets", no
    reward an IndexError, overflowing rewards inf limits."""
    with pytest.raises(error, match=pattern):
        call()


@pytest.mark.parametrize(
    ("arg", "value", "error", "pattern"),
    [
        (
            "scenarios",
            ((12, 4),),
            ValueError,
            r"scenarios=\(\(12, 4\),\): must be buildings of Table I .*A-250",
        ),
        ("scenarios", (10, 3), TypeError, r"scenarios=\(10, 3\): must hold \(rooms, agents\) pairs, got 10"),
        ("scenarios", ((10, 3), (10, 3)), ValueError, r"must be one or more distinct buildings of Table I"),
        ("policies", {}, ValueError, r"policies=\{\}: lacks the teams of \['10Lx3A'\]"),
        ("seeds", 3, TypeError, r"seeds=3: must be a sequence"),
        ("readings", "spread", TypeError, r"readings='spread': must be a sequence"),
        ("companion", 1, TypeError, r"companion=1: must be True or False"),
        ("trained", {"paper": {}}, ValueError, r"trained\['paper'\]=\{\}: lacks the teams of"),
        ("executor", 1, TypeError, r"executor=1: must be None or a concurrent.futures.Executor"),
        ("progress", 1, TypeError, r"progress=1: must be None or a callable"),
    ],
)
def test_sensitivity_checks_its_arguments_before_any_mission(arg, value, error, pattern):
    """The study read a policy set without a building's team as a KeyError, a progress that is not callable
    failed after the first task, and a building outside Table I broke the report (KeyError)."""
    with pytest.raises(error, match=pattern):
        study_design.sensitivity(**tiny_study_args() | {arg: value})


@pytest.mark.parametrize(
    ("scheduler", "workers", "pattern"),
    [
        ("end", None, r"scheduler='end': must be 'local' or an address scheme://host:port or host:port"),
        (None, 2, r"workers=2: sets the processes of scheduler='local' only, not of None"),
        ("local", 0, r"workers=0: must be >= 1"),
    ],
)
def test_dask_executor_checks_before_reaching_a_cluster(scheduler, workers, pattern):
    """A scheduler 'end' waited for a connection timeout; --workers without --scheduler local was ignored."""
    with pytest.raises(ValueError, match=pattern):
        study_design.dask_executor(scheduler, workers)  # at the call, before the with statement


@pytest.mark.parametrize(
    "report", [study_report.format_study, study_report.iteration_gap, study_report.study_json]
)
def test_the_reports_need_a_study_paired_with_the_paper_profile(report):
    with pytest.raises(TypeError, match=r"study=None: must be a refimpl.sensitivity.Study"):
        report(None)
    unpaired = study_design.Study((0,), 1, 2, ("reading=half",), ())
    with pytest.raises(ValueError, match=r"study=.*: must have the 'paper' variant first"):
        report(unpaired)


# --- completeness: every public name is fuzzed, or exempt with its reason ---------------------------------

RECORDS = "a frozen record of results the package builds; its consumers are fuzzed with broken ones"
HARNESS = (
    "the conformance harness: driven with broken adapters and vector files by tests/test_conformance*.py"
)
EXEMPT = {
    **dict.fromkeys(
        [
            "MissionRecord",
            "StepRecord",
            "Evaluation",
            "TableRow",
            "ConsensusResult",
            "TrainingResult",
            "StoredPolicy",
            "RewardCase",
            "Variant",
            "Effect",
            "Contrast",
            "Study",
            "Gap",
        ],
        RECORDS,
    ),
    "read_bounded": "a file reader: oversized and sparse files in test_hostile_files.py",
    "open_regular": "the one reader's open: FIFOs, devices, folders in test_files_kept.py",
    "write_file": "the one writer: links and users' files in test_files_kept.py",
    "write_figure": "draws a matplotlib figure through write_file: test_plotting.py, test_sensitivity.py",
    "always": "a replace rule of write_file that answers True: test_files_kept.py",
    "is_marked_png": "the figure mark's check: test_cli_one_line.py (figures replaced only if refimpl's)",
    "marked_png": "the figure mark: takes refimpl's own PNG bytes; test_cli_one_line.py",
    "printable": "shows any text on one line: test_files_kept.py (the banner of train)",
    "signals_deferred": "a context manager of no argument: test_atomic_saves.py (saves killed mid-swap)",
    "blocked": "a context manager of signal numbers: test_shutdown.py (workers started under it)",
    "exit_on_signals": "installs the command line's start-up handlers: test_shutdown.py",
    "note": "a worker's progress report, refused outside a pool: test_sweeps.py",
    "pool_map": "the local pool: its failures and interrupts in test_sweeps.py and test_shutdown.py",
    "locked_target": "check_target's checks, fuzzed, then the lock: test_files_kept.py",
    "read_json": "a file reader: deep and broken JSON in test_hostile_files.py",
    "read_network_file": "a file reader: hostile network files in test_hostile_files.py",
    "write_network_file": "QNetwork.save, fuzzed, is this function",
    "encode_layers": "QNetwork.to_bytes: takes only the checked layers of a QNetwork",
    "fail": "raises by design: it is how every check reports",
    "main": "the command line: driven with hostile input by test_cli_one_line.py",
    "register": "adds the sensitivity subcommand to main's parser: its errors, test_sensitivity.py",
    "guarded": "the command line's error handler: test_cli_one_line.py",
    "check_figure_targets": "the command line's --out check: test_cli_one_line.py",
    "write_marked_figures": "the command line's figure writer: test_cli_one_line.py",
    "check_memory": "the command line's size check: test_cli_one_line.py",
    "available_memory": "takes no argument",
    "Terminated": "an exception class",
    "PolicyError": "an exception class",
    "DecisionRule": "a typing Protocol, not callable code",
    "Learners": "the state of one training run, built only by train() and train_batched(), both fuzzed",
    "ReplayMemory": "part of a training run's state, built only by train(), fuzzed",
    "q_target": "a training kernel fed only by train() with checked arrays; train is fuzzed",
    "decide": "mission plumbing exported for the twin (issue 13 §2 stops exporting it)",
    "twin_runs": "the twin's own decision which rules it batches (issue 13 §2), fuzzed through table_one",
    "Reading": "a record of one selectable reading (a NamedTuple of the readings table)",
    "Consensus": "a typing Literal of the consensus rule names, not callable code",
    "memory_capacity": "a one-line reading of a TrainingConfig, which is fuzzed",
    "assign_team": "the mission's team check, fuzzed through run_mission and Mission (team and pse_rooms)",
    "Layout": "built by the mission from checked sizes (Layout.check_sizes); fuzzed through Mission",
    "check_model": "the model check every policy runs: fuzzed through QPolicy.act and Greedy.act",
    "require_scenarios": "the reproduce check: test_policy_store.py, test_a_missing_scenario_is_refused…",
    "VariantResult": RECORDS,
    "check": "runs the command line in child processes under each BLAS kernel: tests/test_portability.py",
    "variants": "reads the CPU's flags (or the ones given): tests/test_portability.py",
    "cpu_flags": "parses /proc/cpuinfo text: tests/test_portability.py",
    "one_blas_thread": "takes no argument",
    "SeedRow": RECORDS,
    "policy_sets": "trains whole policy sets (process pools): its checks in tests/test_training_seeds.py",
}

NEEDS_PLOT = "draws with matplotlib, the plot extra, absent here: fuzzed where it is installed"
if not HAS_MATPLOTLIB:
    EXEMPT |= dict.fromkeys(["plot_mission", "write_figures", "write_heatmap"], NEEDS_PLOT)


EXEMPT_PACKAGES = {
    "refimpl.conformance": HARNESS,
    "refimpl.fast.kernels": "unchecked kernels, package-internal (issue 13 §2): callers check first",
    "refimpl.fast.checks": "the fast twin's input checks, fuzzed through every fast function that uses them",
    "refimpl.paper": "the paper's index as data and its lookups, held against the docs by its own test",
    "refimpl.products": "unchecked arithmetic (A-263): its callers check first; tests/test_products.py",
}


def public_callables():
    """(module, name) of every callable in every refimpl module's ``__all__``, but for the packages of
    :data:`EXEMPT_PACKAGES`."""
    import refimpl

    found = []
    for info in pkgutil.walk_packages(refimpl.__path__, "refimpl."):
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # a module of an absent extra
            continue
        if info.name.startswith(tuple(EXEMPT_PACKAGES)):
            continue
        found += [(info.name, n) for n in getattr(module, "__all__", []) if callable(getattr(module, n))]
    return found


def test_every_public_callable_is_fuzzed_or_exempt_with_a_reason():
    """Data in ``__all__`` (constants, tables) is not callable and needs no fuzzing."""
    missing = [
        f"{module}.{name}"
        for module, name in public_callables()
        if name not in CASES and f"{module.rsplit('.', 1)[-1]}.{name}" not in CASES and name not in EXEMPT
    ]
    assert missing == []
    assert all(len(reason) > 10 for reason in EXEMPT.values())
    stale = sorted(set(EXEMPT) - {name for _, name in public_callables()})
    assert stale == []  # an exemption for a name that no longer exists is removed


# --- every fuzz case rejects an argument that is invalid for any parameter -------------------------------

ACCEPTS_ANYTHING = {
    ("coordinated_action", "policy_action"),  # returned as given: any action type (eq. (12))
    ("coordinated_action", "end_action"),
    ("decode_layers", "source"),
}


class Alien:
    """A value no parameter of the package accepts: not a number, array, string, path, callable or model."""

    def __repr__(self):
        return "Alien()"


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_fuzz_case_rejects_an_invalid_argument(name):
    case = CASES[name]
    for arg in sorted(case.valid()):
        if (name, arg) in ACCEPTS_ANYTHING:
            continue
        kwargs = case.valid() | {arg: Alien()}
        with pytest.raises((TypeError, ValueError), match=r"\S"):
            case.call(**kwargs)
            pytest.fail(f"{name}({arg}=Alien()) was accepted")
