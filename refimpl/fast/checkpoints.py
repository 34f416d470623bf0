"""Checkpoints of the training twin: a run's whole state between two episode batches, written to one file,
so that a long training (the companion's 20-room run takes hours, A-281) resumes where it stopped and
ends in the same bytes as a run that never stopped.

A checkpoint holds what the next batch reads: the stacked parameters, Adam moments and step counts, the
replay memories, the episode rewards so far, ε, the transitions done, how many episode generators were
spawned and the replay generator's state (A-083), and the CPU seconds the training has taken so far,
across resumes (a measurement: it leaves the training's bytes alone). It is a ``.npz`` of plain arrays,
read as a network file is (:func:`refimpl.network_file.read_npz`: headers first, nothing unpickled), with
a JSON header naming the format, the training's config, its seed and the fingerprint of the arithmetic
that wrote it; a file written for another training, by a refimpl that trains the config to other bytes,
or not by refimpl, is refused with the rule it breaks. (A checkpoint written before the fingerprint,
which names none, is resumed as before.)
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ..files import always, open_regular, write_file
from ..learning import Learners
from ..network_file import read_npz
from ..training_config import TrainingConfig
from .memories import StackedMemories

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_SECONDS", "Checkpointing", "TrainingState", "capture", "resume"]

CHECKPOINT_FORMAT = "refimpl-training-checkpoint/1"
CHECKPOINT_SECONDS = 600.0
"""The default wall time between two checkpoints of one training: a stop loses at most this much work."""


@dataclass(frozen=True)
class Checkpointing:
    """Where one training keeps its checkpoint, and how often it writes it: after the first episode batch
    that ends ``every`` seconds or more after the last write (0: after every batch), and at the end."""

    path: Path
    every: float = CHECKPOINT_SECONDS

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, os.PathLike)):
            raise TypeError(f"path={self.path!r}: must be a path")
        object.__setattr__(self, "path", Path(self.path))
        if isinstance(self.every, bool) or not isinstance(self.every, (int, float)):
            raise TypeError(f"every={self.every!r}: must be a number of seconds")
        if not self.every >= 0:
            raise ValueError(f"every={self.every!r}: must be a number of seconds >= 0")


_ARRAYS = {  # name: (dtype, dimensions)
    "theta": (np.float64, 2),
    "moment1": (np.float64, 2),
    "moment2": (np.float64, 2),
    "adam_steps": (np.int64, 1),
    "inputs": (np.float64, 3),
    "next_inputs": (np.float64, 3),
    "actions": (np.int64, 2),
    "memory_rewards": (np.float64, 2),
    "ended": (np.bool_, 2),
    "memory_size": (np.int64, 1),
    "memory_cursor": (np.int64, 1),
    "rewards": (np.float64, 1),
}


@dataclass
class TrainingState:
    """The state of a training twin's run between two episode batches (see the module's docstring)."""

    theta: np.ndarray
    moment1: np.ndarray
    moment2: np.ndarray
    adam_steps: np.ndarray
    inputs: np.ndarray
    next_inputs: np.ndarray
    actions: np.ndarray
    memory_rewards: np.ndarray
    ended: np.ndarray
    memory_size: np.ndarray
    memory_cursor: np.ndarray
    rewards: np.ndarray
    epsilon: float
    transitions: int
    spawned: int
    replay_rng: dict[str, Any]
    cpu_seconds: float = 0.0

    def save(self, path: Path, config: TrainingConfig, seed: int, numerics: str | None = None) -> None:
        """Write the state as ``path`` (replacing the previous checkpoint whole, never in part), with the
        fingerprint ``numerics`` of the arithmetic that trains it when given."""
        header = {
            "format": CHECKPOINT_FORMAT,
            "config": config.to_dict(),
            "seed": seed,
            **({} if numerics is None else {"numerics": numerics}),
            "epsilon": self.epsilon.hex(),
            "transitions": self.transitions,
            "spawned": self.spawned,
            "replay_rng": self.replay_rng,
            "cpu_seconds": round(self.cpu_seconds, 3),
        }
        buffer = io.BytesIO()
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        np.savez(buffer, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8), **arrays)
        write_file(path, buffer.getvalue(), replace=always)

    @classmethod
    def load(
        cls, path: Path, config: TrainingConfig, seed: int, numerics: str | None = None
    ) -> TrainingState:
        """The state in ``path``, refused unless it is a checkpoint of this config and seed, whole, and —
        when both name one — written by the arithmetic of the fingerprint ``numerics``."""
        with open_regular(path, name="checkpoint") as handle:
            data = handle.read()
        stored = read_npz(data, f"checkpoint={str(path)!r}", kinds="biuf")  # nothing unpickled
        header = _header(path, stored.pop("header", None))
        _same_training(path, header, config, seed)
        _same_numerics(path, header, numerics)
        state = cls(
            **{name: _array(path, stored, name) for name in _ARRAYS},
            epsilon=_float_hex(path, header.get("epsilon")),
            transitions=_count(path, header, "transitions"),
            spawned=_count(path, header, "spawned"),
            replay_rng=_generator_state(path, header.get("replay_rng")),
            cpu_seconds=_seconds(path, header.get("cpu_seconds", 0.0)),  # none before 2026-12-20: 0
        )
        if set(stored) != set(_ARRAYS):
            _refuse(path, f"holds the arrays {sorted(stored)}, not {sorted(_ARRAYS)}")
        return state

    def check_fits(
        self,
        path: Path,
        shape: tuple[int, ...],
        n_inputs: int,
        capacity: int | None,
        replay_rng: np.random.Generator,
        n_actions: int,
    ) -> None:
        """Refuse the state read from ``path`` unless it fits a run whose stacked parameters have ``shape``
        (agents, P), whose inputs have ``n_inputs`` entries, whose memories are rings of ``capacity`` (None:
        the whole history, A-160), whose replay generator is of ``replay_rng``'s kind and whose networks
        have ``n_actions`` outputs."""
        m, rows = shape[0], self.inputs.shape[1]
        size, cursor = self.memory_size, self.memory_cursor
        rule = None
        if any(getattr(self, name).shape != shape for name in ("theta", "moment1", "moment2")):
            rule = f"its parameters and moments must have the shape {shape} of this training's networks"
        elif self.inputs.shape != (m, rows, n_inputs) or self.next_inputs.shape != self.inputs.shape:
            rule = f"its memories must hold {m} agents' inputs of {n_inputs} entries"
        elif any(a.shape != (m, rows) for a in (self.actions, self.memory_rewards, self.ended)):
            rule = f"its memories must hold {m} agents' actions, rewards and ends, one per input"
        elif any(a.shape != (m,) or (a < 0).any() for a in (self.adam_steps, size, cursor)):
            rule = f"its Adam steps, memory sizes and cursors must be {m} counts >= 0 each"
        elif (size > rows).any() or not (
            (capacity is None and (cursor == size).all() and int(size.sum()) == self.transitions)
            or (capacity is not None and rows == capacity and (cursor < capacity).all())
        ):
            rule = "its memories do not fit this training's replay memory (A-160) and transitions"
        elif ((self.actions < 0) | (self.actions >= n_actions)).any():
            rule = f"its memories' actions must lie in [0, {n_actions})"
        elif self.rewards.size > self.spawned:
            rule = f"it books {self.rewards.size} episodes but spawned {self.spawned} episode generators"
        elif not _fits_generator(self.replay_rng, replay_rng):
            rule = f"its replay generator must be a {type(replay_rng.bit_generator).__name__} state"
        if rule is not None:
            _refuse(path, rule)


def _fits_generator(state: dict[str, Any], rng: np.random.Generator) -> bool:
    kind = type(rng.bit_generator)
    if state.get("bit_generator") != kind.__name__:
        return False
    try:
        kind().state = state
    except (TypeError, ValueError, KeyError, OverflowError):
        return False
    return True


def capture(
    learners: Learners, team: Any, memories: StackedMemories, cpu_seconds: float = 0.0
) -> TrainingState:
    """The state of a run of the training twin (:mod:`refimpl.fast.learning`: its learners, stacked team
    and memories) between two episode batches, which has taken ``cpu_seconds`` of CPU so far."""
    inputs, next_inputs, actions, rewards, ended = memories.in_use()
    return TrainingState(
        theta=team.theta,
        moment1=team.moment1,
        moment2=team.moment2,
        adam_steps=np.array(team.steps, dtype=np.int64),
        inputs=inputs,
        next_inputs=next_inputs,
        actions=actions,
        memory_rewards=rewards,
        ended=ended,
        memory_size=np.array(memories.size, dtype=np.int64),
        memory_cursor=np.array(memories.cursor, dtype=np.int64),
        rewards=np.array(learners.rewards, dtype=np.float64),
        epsilon=learners.epsilon,
        transitions=learners.transitions,
        spawned=learners.episode_seeds.n_children_spawned,
        replay_rng=dict(learners.replay_rng.bit_generator.state),
        cpu_seconds=cpu_seconds,
    )


def resume(
    path: Path, learners: Learners, team: Any, memories: StackedMemories, numerics: str | None = None
) -> float:
    """Put the checkpoint ``path`` into a fresh run of the training twin (:func:`capture`'s objects), after
    checking that it was written for the same config and seed (by the arithmetic of the fingerprint
    ``numerics``, when given) and fits the run; return the CPU seconds the training had taken."""
    state = TrainingState.load(path, learners.config, learners.seed, numerics)
    n_actions = team.networks[0].n_outputs
    shape, n_inputs = team.theta.shape, memories.inputs.shape[2]
    state.check_fits(path, shape, n_inputs, memories.capacity, learners.replay_rng, n_actions)
    team.restore(state.theta, state.moment1, state.moment2, state.adam_steps.tolist())
    columns = (state.inputs, state.next_inputs, state.actions, state.memory_rewards, state.ended)
    memories.restore(columns, state.memory_size.tolist(), state.memory_cursor.tolist())
    learners.rewards = state.rewards.tolist()
    learners.epsilon, learners.transitions = state.epsilon, state.transitions
    seeds = learners.episode_seeds
    learners.episode_seeds = np.random.SeedSequence(
        seeds.entropy, spawn_key=seeds.spawn_key, pool_size=seeds.pool_size, n_children_spawned=state.spawned
    )
    learners.replay_rng.bit_generator.state = state.replay_rng
    return state.cpu_seconds


def _generator_state(path: Path, state: Any) -> dict[str, Any]:
    if not isinstance(state, dict):
        _refuse(path, "its replay generator's state must be a JSON object")
    return state


def _refuse(path: Path, rule: str) -> NoReturn:
    raise ValueError(f"checkpoint={str(path)!r}: {rule}")


def _header(path: Path, raw: np.ndarray | None) -> dict[str, Any]:
    if raw is None or raw.dtype != np.uint8 or raw.ndim != 1:
        _refuse(path, "has no header: not a refimpl training checkpoint")
    try:
        header = json.loads(raw.tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError):
        _refuse(path, "its header is not JSON: not a refimpl training checkpoint")
    if not isinstance(header, dict) or header.get("format") != CHECKPOINT_FORMAT:
        _refuse(path, f"its format must be {CHECKPOINT_FORMAT!r}")
    return header


def _same_training(path: Path, header: dict[str, Any], config: TrainingConfig, seed: int) -> None:
    written = header.get("config")
    if not isinstance(written, dict):
        _refuse(path, "its header names no training config")
    wanted = config.to_dict()
    for name in sorted(set(written) | set(wanted)):
        if written.get(name) != wanted.get(name):
            _refuse(
                path,
                f"was written for another training ({name}: {written.get(name)!r}, not "
                f"{wanted.get(name)!r}); remove it or keep this training's checkpoints elsewhere",
            )
    if header.get("seed") != seed:
        _refuse(path, f"was written for training seed {header.get('seed')!r}, not {seed}")


def _same_numerics(path: Path, header: dict[str, Any], wanted: str | None) -> None:
    if "numerics" not in header:
        return  # written before checkpoints named their arithmetic: resumed as before
    written = header["numerics"]
    if not isinstance(written, str):
        _refuse(path, f"its numerics must be a fingerprint string, got {written!r}")
    if wanted is not None and written != wanted:
        _refuse(
            path,
            f"was written by a refimpl that trains this config to other bytes (numerics {written}, this "
            f"refimpl's {wanted}); resume it with the refimpl that wrote it, or remove it to start again",
        )


def _array(path: Path, stored: dict[str, np.ndarray], name: str) -> np.ndarray:
    dtype, ndim = _ARRAYS[name]
    array = stored.get(name)
    if array is None or array.dtype != dtype or array.ndim != ndim:
        _refuse(path, f"its array {name!r} must be {np.dtype(dtype).name} with {ndim} dimensions")
    if array.dtype == np.float64 and not np.isfinite(array).all():
        _refuse(path, f"its array {name!r} must be finite")
    return array


def _float_hex(path: Path, value: Any) -> float:
    try:
        number = float.fromhex(value)
    except (TypeError, ValueError):
        _refuse(path, f"its epsilon must be a float in hex notation, got {value!r}")
    if not 0.0 <= number <= 1.0:
        _refuse(path, f"its epsilon must lie in [0, 1], got {number!r}")
    return number


def _seconds(path: Path, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < float("inf"):
        _refuse(path, f"its cpu_seconds must be a finite number >= 0, got {value!r}")
    return float(value)


def _count(path: Path, header: dict[str, Any], name: str) -> int:
    value = header.get(name)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        _refuse(path, f"its {name} must be an integer >= 0, got {value!r}")
    return value
