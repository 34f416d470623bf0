"""The fuzz registry, second table: the tools around the paper (training, stored policies and their files,
figures, the replay page, the sensitivity study, the environment) and the argument checkers themselves.
Importing it adds them to :data:`fuzz_cases.CASES`."""

import functools
import importlib
import importlib.util
import io
import tempfile
from pathlib import Path

import numpy as np
from fuzz_cases import CASES, RECORD, THREADS, WITH_POLICY, Case, net

from refimpl import (
    _validation,
    completion,
    consensus,
    evaluation,
    experiments,
    fast,
    figures,
    firesearch20,
    learning,
    network_file,
    plotting,
    policy_saving,
    policy_store,
    readings,
    show,
    success,
    sweeps,
    training_profiles,
    training_seeds,
)
from refimpl.baselines import Greedy
from refimpl.fast import checkpoints as fast_checkpoints
from refimpl.firesearch import END, FireSearch
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.options import MissionOptions
from refimpl.qnet import QNetwork
from refimpl.sensitivity import cluster as study_cluster
from refimpl.sensitivity import report as study_report
from refimpl.sensitivity import study as study_design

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
policy_saving.save_policies(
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
CASES["Checkpointing"] = Case(
    fast_checkpoints.Checkpointing,
    lambda: {"path": STORE / "run.npz", "every": 60.0},
    paths=frozenset({"path"}),
)
CASES["load_policies"] = Case(
    policy_store.load_policies, lambda: {"directory": STORE}, paths=frozenset({"directory"})
)
CASES["save_policies"] = Case(
    lambda results, force: policy_saving.save_policies(results, STORE, force=force),
    lambda: {
        "results": [TrainingResult(TrainingConfig(**TINY_TRAINING), 0, ONE_NET, np.zeros(2), 5)],
        "force": True,
    },
)
CASES["check_target"] = Case(
    policy_saving.check_target, lambda: {"directory": STORE, "force": True}, paths=frozenset({"directory"})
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
CASES["read_npz"] = Case(
    network_file.read_npz, lambda: {"data": net().to_bytes(), "source": "x", "kinds": "iuf"}
)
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
    lambda value: _validation.check_probability_vector("p", value, atol=1e-9), lambda: {"value": [0.5, 0.5]}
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
CASES["check_reading"] = Case(readings.check_reading, lambda: {"name": "drift", "value": "per-room"})
CASES["checked_overrides"] = Case(readings.checked_overrides, lambda: {"overrides": {"drift": "per-room"}})
CASES["training_profile"] = Case(
    training_profiles.training_profile, lambda: {"name": "companion", "overrides": {}}
)
CASES["trained_under"] = Case(training_profiles.trained_under, lambda: {"configs": [TrainingConfig()]})
CASES["untrained_readings"] = Case(
    training_profiles.untrained_readings,
    lambda: {"configs": [TrainingConfig()], "chosen": readings.profile("companion")},
)
CASES["running_reward"] = Case(
    figures.running_reward, lambda: {"values": np.linspace(-5.0, 5.0, 7), "rate": 0.5}
)
CASES["t_quantile_975"] = Case(training_seeds.t_quantile_975, lambda: {"df": 3}, {"df"})
CASES["training_interval"] = Case(training_seeds.training_interval, lambda: {"values": [1.0, 2.0, 4.0]})
CASES["member_gain"] = Case(consensus.member_gain, lambda: {"n_members": 3}, {"n_members"})
CASES["engine_for"] = Case(experiments.engine_for, lambda: {"options": MissionOptions(), "reference": True})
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


CASES["smoothed"] = Case(figures.smoothed, lambda: {"values": np.linspace(-5.0, 5.0, 7), "window": 3})
CASES["reward_limits"] = Case(figures.reward_limits, lambda: {"rewards": np.linspace(-5.0, 5.0, 7)})
CASES["budget_text"] = Case(figures.budget_text, lambda: {"policies": list(shipped().values())})
CASES["bar_kind"] = Case(figures.bar_kind, lambda: {"row": pse_rows()[0]})
CASES["episodes_text"] = Case(figures.episodes_text, lambda: {"n": 3})
CASES["mean_label"] = Case(figures.mean_label, lambda: {"n": 30, "window": 10})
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
        figures.write_figures,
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
    with study_cluster.dask_executor(scheduler, workers) as executor:
        return executor


CASES["sensitivity"] = Case(study_design.sensitivity, tiny_study_args, {"missions"}, max_size=3)
CASES["variants"] = Case(study_design.variants, lambda: {"readings": ("spread", "drift"), "companion": True})
CASES["dask_executor"] = Case(entered_executor, lambda: {"scheduler": None, "workers": None})
CASES["format_study"] = Case(study_report.format_study, lambda: {"study": tiny_study()})
CASES["iteration_gap"] = Case(study_report.iteration_gap, lambda: {"study": tiny_study()})
CASES["study_json"] = Case(study_report.study_json, lambda: {"study": tiny_study()})
CASES["signed"] = Case(study_report.signed, lambda: {"value": -0.3, "digits": 0})
CASES["variant_meaning"] = Case(study_report.variant_meaning, lambda: {"label": "alignment=shifted"})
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
