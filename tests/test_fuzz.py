"""Robustness and security of the public API (issue 7).

1. Fuzzing: every public function, started from valid arguments, gets some of them replaced by arbitrary
   values (wrong types, NaN, ±inf, empty, huge, wrong shapes, mutated arrays); only ``ValueError`` and
   ``TypeError`` may escape (and ``PolicyError`` where a policy is run, ``OSError`` from the file system).
2. Beliefs never become NaN: 10^6 Bayes updates, and observations of tiny probability.
3. Policy files: pickled, truncated and mismatched payloads give clear errors and never run code.
4. Security (docs/security.md): no pickle, eval, exec or network code in the package.
5. The optional extras fail with an ImportError that names the extra.

Sizes (rooms, agents, steps, iterations …) are fuzzed only up to small values: a valid but enormous size
asks for more memory or time than exists, which is a resource limit, not a validation question.
"""

import ast
import contextlib
import hashlib
import importlib
import io
import json
import math
import os
import pickle
import re
import subprocess
import sys
import tempfile
import tracemalloc
import zipfile
from collections.abc import Callable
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
    completion,
    consensus,
    distribution,
    evaluation,
    fast,
    learning,
    plotting,
    pomdp,
    subenvironments,
)
from refimpl.baselines import Greedy
from refimpl.conformance.vectors import VECTORS_DIR, load_file
from refimpl.firesearch import END, NONE, THERMAL, UNKNOWN, VIDEO, FireSearch
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.mission import Mission, replay_mission, run_mission
from refimpl.policies import PolicyError, QPolicy, as_decision_rule
from refimpl.policy_store import load_policies, save_policies
from refimpl.qnet import Adam, QNetwork, train_step

PACKAGE = Path(__file__).resolve().parents[1] / "refimpl"
DOCUMENTED = (ValueError, TypeError)

# --- 1. fuzzing -----------------------------------------------------------------------------------------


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

try:
    from refimpl.parallel_env import FireSearchParallelEnv
except ImportError:  # the pettingzoo extra is absent
    FireSearchParallelEnv = None

if FireSearchParallelEnv is not None:

    def env_step(a0, a1, a2):
        env = FireSearchParallelEnv(12, 3, pse_rooms=5, l=1)  # N_w(0) = [1, 1, 1]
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


# --- 2. beliefs never become NaN ------------------------------------------------------------------------


def test_the_batched_filter_is_the_reference_filter():
    """The 10^6-update tests run the batched twin; it is bitwise the reference update (A-090)."""
    rng = np.random.default_rng(0)
    for n_rooms in (1, 2):
        model = FireSearch(n_rooms)
        beliefs = rng.dirichlet(np.ones(n_rooms + 1), size=300)
        actions = rng.integers(0, n_rooms + 1, size=300)
        observations = np.where(actions == END, UNKNOWN, rng.integers(0, 4, size=300))
        twin = fast.belief_update_batched(model, beliefs, actions, observations)
        reference = [model.belief_update(*row) for row in zip(beliefs, actions, observations, strict=True)]
        assert np.array_equal(twin, np.array(reference))


def million_updates(n_rooms, choose):
    """10^6 Bayes updates: 1000 independent agents × 1000 steps; ``choose(t, rng)`` picks the actions and
    observations. Each call re-validates every belief it receives (finite, >= 0, sum 1 within 1e-9)."""
    model, rng = FireSearch(n_rooms), np.random.default_rng(n_rooms)
    beliefs = np.tile(model.initial_belief(), (1000, 1))
    fire = rng.integers(0, n_rooms + 1, size=1000)
    for t in range(1000):
        actions, observations = choose(t, rng, model, fire)
        beliefs = fast.belief_update_batched(model, beliefs, actions, observations)
    return beliefs


def sampled(t, rng, model, fire):
    """Random actions (``end`` included) and observations drawn from the sensor model."""
    actions = rng.integers(0, model.n_actions, size=fire.size)
    return actions, fast.sample_observation_batched(model, fire, actions, rng.random(fire.size))


def adversarial(t, rng, model, fire):
    """Room 0 is scouted for ever: 500 steps of `video` (the other values underflow to exactly 0), then
    500 steps of the contradicting `none`, and a random quarter of the agents see `unknown` throughout."""
    observations = np.where(rng.random(fire.size) < 0.25, UNKNOWN, VIDEO if t < 500 else NONE)
    return np.ones(fire.size, dtype=np.int64), observations


@pytest.mark.parametrize("choose", [sampled, adversarial])
@pytest.mark.parametrize("n_rooms", [1, 2])
def test_a_million_updates_never_give_nan(n_rooms, choose):
    beliefs = million_updates(n_rooms, choose)
    assert np.all(np.isfinite(beliefs)) and np.all(beliefs >= 0)
    assert np.max(np.abs(beliefs.sum(axis=1) - 1.0)) <= 1e-12


def test_the_reference_filter_over_ten_thousand_adversarial_steps():
    model, belief = FireSearch(2), FireSearch(2).initial_belief()
    for t in range(10_000):
        belief = model.belief_update(belief, 1 + t % 2, (VIDEO, NONE, THERMAL, UNKNOWN)[(t // 7) % 4])
    assert np.all(np.isfinite(belief)) and abs(belief.sum() - 1.0) <= 1e-12


TINY = st.sampled_from([0.0, 5e-324, 1e-320, 1e-310, 1e-300, 1e-200, 1e-20, 0.5, 1.0])


@settings(max_examples=150, deadline=None)
@given(
    likelihood=st.lists(TINY, min_size=3, max_size=3),
    weights=st.lists(TINY, min_size=3, max_size=3).filter(lambda w: sum(w) > 0),
    drift=st.booleans(),
)
def test_observations_of_tiny_probability_give_a_belief_or_a_clear_error(likelihood, weights, drift):
    """A POMDP observation o whose probability is tiny (down to subnormal) in every state: the filter
    returns a valid belief or raises ValueError for an observation of probability 0 (A-023); never NaN."""
    O = np.array([[[p, 1.0 - p] for p in likelihood]])
    T = np.full((1, 3, 3), 1 / 3) if drift else np.eye(3)[None]
    model = pomdp.POMDP(("a", "b", "c"), ("x",), ("o", "p"), T, O, None, 0.9)
    belief = np.array(weights) / sum(weights)
    try:
        posterior = pomdp.belief_update(belief, 0, 0, model)
    except ValueError as exc:
        assert "observation=0: has probability 0" in str(exc)
        assert not np.any(O[0, :, 0] * (belief @ T[0]))  # it underflowed to exactly 0 in float64
    else:
        assert np.all(np.isfinite(posterior)) and np.all(posterior >= 0)
        assert abs(posterior.sum() - 1.0) <= 1e-12
        pomdp.predict(posterior, 0, model)  # and it is a belief the filter accepts again


def test_subnormal_evidence_keeps_the_posterior_exact():
    p, q = 1e-320, 1.7e-320
    model = pomdp.POMDP(
        ("a", "b"), ("x",), ("o", "p"), np.eye(2)[None], [[[p, 1 - p], [q, 1 - q]]], None, 0.9
    )
    np.testing.assert_allclose(
        pomdp.belief_update([0.5, 0.5], 0, 0, model), [p / (p + q), q / (p + q)], rtol=1e-9
    )


class DropsOut:
    """BM, except that agent j of each sub-environment drops out (plays `end`) at its step ``leave[j]``."""

    def __init__(self, leave):
        self.leave, self.steps = leave, {}

    def act(self, model, location, belief, agent, n_agents):
        key = (id(model), agent)
        self.steps[key] = self.steps.get(key, 0) + 1
        if self.steps[key] == self.leave[agent]:
            return END
        return model.greedy_action(belief, location, agent, n_agents)


@settings(max_examples=30, deadline=None)
@given(
    layout=st.sampled_from([(10, 3), (18, 5), (25, 8)]),
    leave=st.lists(st.integers(1, 8), min_size=3, max_size=3),
    consensus=st.sampled_from(["nb", "average", "none"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_missions_survive_agents_that_drop_out(layout, leave, consensus, seed):
    rooms, agents = layout
    record = run_mission(
        rooms, agents, [DropsOut(leave)], rng=np.random.default_rng(seed), consensus=consensus
    )
    # eq. (12), equation reading, l = 2: in every layout here some sub-environment is below 2 agents once
    # two of j = 0, 1, 2 have dropped out, and everyone ends at the next step.
    assert 1 <= record.iterations <= sorted(leave)[1] + 1
    for step in record.trace:
        for belief in step.beliefs:
            assert np.all(np.isfinite(belief)) and abs(sum(belief) - 1.0) <= 1e-9


# --- 3. policy files ------------------------------------------------------------------------------------


class Trap:
    """Unpickling this object creates a directory: proof that a loader ran code from a file."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def npz_with(**arrays):
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def npy_with(array):
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


PICKLED = {
    "raw pickle": lambda trap: pickle.dumps(trap),
    "pickled network dict": lambda trap: pickle.dumps({"W0": np.ones((2, 2)), "trap": trap}),
    ".npy object array": lambda trap: npy_with(np.array([trap, None], dtype=object)),
    ".npz object member": lambda trap: npz_with(
        format_version=np.array(1), layer_sizes=np.array([1, 1]), W0=np.array([trap], dtype=object)
    ),
}


@pytest.mark.parametrize("kind", sorted(PICKLED))
def test_loaders_refuse_pickled_payloads_without_running_them(tmp_path, kind):
    marker = tmp_path / "code-ran"
    content = PICKLED[kind](Trap(marker))
    path = tmp_path / "policy.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: not a readable .npz archive")):
        QNetwork.load(path)
    with pytest.raises(ValueError, match=r"data=<\d+ bytes>: not a readable \.npz archive"):
        QNetwork.from_bytes(content)
    assert not marker.exists(), "a loader unpickled the payload"


def test_the_trap_works():
    """The test above can fail: unpickling the payload does run its code."""
    with tempfile.TemporaryDirectory() as folder:
        marker = Path(folder) / "code-ran"
        pickle.loads(pickle.dumps(Trap(marker)))  # on purpose, on our own payload
        assert marker.is_dir()


def saved(tmp_path, n_inputs, n_outputs, scale=1.0):
    network = QNetwork.init(n_inputs, n_outputs, (4,), rng=np.random.default_rng(0))
    layers = [(W * scale, b) for W, b in network.layers]
    path = tmp_path / "policy.npz"
    QNetwork(layers).save(path)
    return QNetwork.load(path)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the 1e300 weights, on purpose
@pytest.mark.parametrize(
    ("n_inputs", "n_outputs", "scale", "problem"),
    [
        (20, 11, 1.0, r"x=.*must have shape \(20,\) or \(B, 20\), got \(22,\)"),
        (22, 9, 1.0, r"q_function returned .*expected 11 finite action values"),
        (22, 11, 1e300, r"q_function returned array\(\[ inf, -inf.*expected 11 finite action values"),
    ],
)
def test_a_mismatched_or_overflowing_policy_file_fails_the_mission_naming_agent_and_step(
    tmp_path, n_inputs, n_outputs, scale, problem
):
    network = saved(tmp_path, n_inputs, n_outputs, scale)
    with pytest.raises(PolicyError, match=r"(?s)agent 0 at step 1: its policy failed: " + problem):
        run_mission(10, 3, [network], rng=np.random.default_rng(0))


def test_a_directory_or_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(IsADirectoryError):
        QNetwork.load(tmp_path)
    with pytest.raises(FileNotFoundError):
        QNetwork.load(tmp_path / "nothing.npz")


def tiny_policy_set(folder):
    """A one-agent policy set of a 2-room PSE, written by the public writer."""
    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=1, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0))
    save_policies([TrainingResult(config, 0, (network,), np.zeros(2), 1)], folder)
    return folder


def replace_file(folder, name, content):
    """Overwrite a policy file and update its digest, as someone who controls the folder could."""
    (folder / name).write_bytes(content)
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest["scenarios"]["2Lx1A"]["sha256"][name] = hashlib.sha256(content).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")


@pytest.mark.parametrize(
    ("name", "kind", "problem"),
    [
        ("2Lx1A-agent0.npz", "raw pickle", r"not a readable \.npz archive"),
        ("2Lx1A-agent0.npz", ".npz object member", r"not a readable \.npz archive .*[Oo]bject arrays"),
        ("2Lx1A-rewards.npy", ".npy object array", r"is not a plain \.npy array, nothing is unpickled"),
        ("2Lx1A-rewards.npy", "raw pickle", r"is not a plain \.npy array, nothing is unpickled"),
    ],
)
def test_the_policy_store_refuses_pickles_with_valid_digests(tmp_path, name, kind, problem):
    folder = tiny_policy_set(tmp_path / "set")
    assert load_policies(folder)["2Lx1A"].networks[0].layer_sizes == (6, 3, 3)
    marker = tmp_path / "code-ran"
    replace_file(folder, name, PICKLED[kind](Trap(marker)))
    with pytest.raises(ValueError, match=re.escape(name) + r".*: " + problem):
        load_policies(folder)
    assert not marker.exists(), "the policy store unpickled the payload"


@pytest.mark.parametrize("name", ["/etc/passwd", "../set/2Lx1A-agent0.npz", "sub/2Lx1A-agent0.npz", "", 7])
def test_the_policy_store_reads_only_plain_names_inside_its_folder(tmp_path, name):
    folder = tiny_policy_set(tmp_path / "set")
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest["scenarios"]["2Lx1A"]["networks"] = [name]
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
    with pytest.raises(
        ValueError, match=r"manifest file name=.*: must be a plain file name listed with its sha256"
    ):
        load_policies(folder)


def vector_file(tmp_path, edit):
    """A copy of a shipped conformance vector file, broken by ``edit`` (text -> text)."""
    source = next(p for p in sorted(VECTORS_DIR.glob("*.json")) if p.name != "schema.json")
    path = tmp_path / source.name
    path.write_text(edit(source.read_text(encoding="utf-8")), encoding="utf-8")
    return path


def test_a_vector_file_that_is_not_one_is_refused_naming_the_path(tmp_path):
    path = vector_file(tmp_path, lambda text: "[1, 2]")
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: is not a vector file")):
        load_file(path)


def test_a_truncated_vector_file_names_the_path(tmp_path):
    path = vector_file(tmp_path, lambda text: text[: len(text) // 2])
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}")):
        load_file(path)


@pytest.mark.parametrize("key", ['"functions"', '"id"'])
def test_a_vector_file_missing_a_key_is_a_clear_value_error(tmp_path, key):
    path = vector_file(tmp_path, lambda text: text.replace(key, '"renamed"', 1))
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}")):
        load_file(path)


def deflated_bomb(n_floats):
    """A valid-looking .npz whose one compressed member inflates to ``n_floats`` float64 zeros."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (n_floats,)}
    )
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive, archive.open("W0.npy", "w") as member:
        member.write(header.getvalue())
        zeros = bytes(1 << 20)
        for _ in range(8 * n_floats >> 20):
            member.write(zeros)
    return buffer.getvalue()


def test_a_compressed_bomb_is_refused_before_it_inflates():
    content = deflated_bomb(5 << 20)
    assert len(content) < 100_000
    tracemalloc.start()
    try:
        with pytest.raises(ValueError):
            QNetwork.from_bytes(content)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * len(content) + (1 << 20), f"peak {peak} bytes for a {len(content)}-byte file"


# --- 4. security (docs/security.md) ---------------------------------------------------------------------

FORBIDDEN_MODULES = {
    "pickle",
    "_pickle",
    "cPickle",
    "dill",
    "cloudpickle",
    "joblib",
    "marshal",
    "shelve",
    "subprocess",
    "socket",
    "ssl",
    "urllib",
    "http",
    "ftplib",
    "requests",
    "ctypes",
}
FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "system", "popen", "execv", "execve", "spawnv"}


def findings(source, filename="<source>"):
    """Every use of pickle-like, network, process or code-running machinery in ``source``, as text."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            names = []
        found += [
            f"{filename}:{node.lineno}: imports {n}" for n in names if n.split(".")[0] in FORBIDDEN_MODULES
        ]
        if isinstance(node, ast.Call):
            called = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "")
            if called in FORBIDDEN_CALLS:
                found.append(f"{filename}:{node.lineno}: calls {called}")
            for keyword in node.keywords:
                if keyword.arg == "allow_pickle" and not (
                    isinstance(keyword.value, ast.Constant) and keyword.value.value is False
                ):
                    found.append(f"{filename}:{node.lineno}: allow_pickle is not the literal False")
            on_numpy = any(isinstance(n, ast.Name) and n.id == "np" for n in ast.walk(node.func))
            if (
                on_numpy
                and called in ("load", "save")
                and not any(k.arg == "allow_pickle" for k in node.keywords)
            ):
                found.append(f"{filename}:{node.lineno}: np.{called} without allow_pickle=False")
    return found


def test_the_package_has_no_pickle_eval_exec_or_network_code():
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        problems += findings(path.read_text(encoding="utf-8"), str(path.relative_to(PACKAGE.parent)))
    assert problems == []


@pytest.mark.parametrize(
    ("source", "problem"),
    [
        ("import pickle\n", "imports pickle"),
        ("from urllib.request import urlopen\n", "imports urllib.request"),
        ("import subprocess as sp\n", "imports subprocess"),
        ("eval('1')\n", "calls eval"),
        ("exec(text)\n", "calls exec"),
        ("os.system('ls')\n", "calls system"),
        ("np.load(path)\n", "np.load without allow_pickle=False"),
        ("np.save(path, a)\n", "np.save without allow_pickle=False"),
        ("np.load(path, allow_pickle=True)\n", "allow_pickle is not the literal False"),
        ("np.save(path, a, allow_pickle=flag)\n", "allow_pickle is not the literal False"),
    ],
)
def test_the_scan_finds_what_it_looks_for(source, problem):
    assert findings(source) == [f"<source>:1: {problem}"]


def test_the_scan_accepts_the_safe_forms():
    assert findings("np.load(f, allow_pickle=False)\nnp.save(f, a, allow_pickle=False)\nimport json\n") == []


# --- 5. optional extras ---------------------------------------------------------------------------------


def test_import_refimpl_needs_no_optional_extra():
    code = (
        "import sys, refimpl, refimpl.plotting, refimpl.mission, refimpl.qnet\n"
        "extras = ('matplotlib', 'pettingzoo', 'gymnasium', 'tqdm', 'dask')\n"
        "print(sorted(m for m in extras if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.stdout.strip() == "[]", result.stderr


@pytest.mark.parametrize("missing", ["pettingzoo", "gymnasium"])
def test_the_parallel_env_without_its_extra_names_the_extra(monkeypatch, missing):
    monkeypatch.setitem(sys.modules, missing, None)
    monkeypatch.delitem(sys.modules, "refimpl.parallel_env", raising=False)
    with pytest.raises(
        ImportError, match=r"needs the optional 'pettingzoo' extra .*pip install 'refimpl\[pettingzoo\]'"
    ):
        importlib.import_module("refimpl.parallel_env")
