"""The vectorised twin of :func:`refimpl.learning.train` (§II-B, eq. (2)).

The networks change only at a replay, every ``replay_every`` episodes, so the episodes between two replays
are independent given the networks and ε; each has its own generator (A-083). This twin plays such a group
of episodes in lockstep — one batched Q forward, reward, Bayes filter and NB consensus per agent per step
over the whole group — and hands the transitions to the replay memories in the reference's order (episode
by episode, step by step, agent by agent). Every batched operation is bitwise equal to the reference's
(:mod:`refimpl.fast.kernels`, A-090), so the trained networks are byte-identical to :func:`learning.train`'s;
``tests/test_fast_learning.py`` checks it. The inputs are built here and valid by construction, so the
unchecked kernels of :mod:`refimpl.fast.kernels` are called directly.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..firesearch import END, FireSearch
from ..learning import Learners, TrainingConfig, TrainingResult
from ..qnet import QNetwork
from .kernels import belief_update_rows as _belief_update
from .kernels import forward_rows
from .kernels import input_vector_rows as _input_vectors
from .kernels import novelty_biased_rows as _novelty_biased
from .kernels import reward_rows as _reward
from .kernels import sample_observation_rows as _sample_observations

__all__ = ["train_batched"]


class _Group:
    """``G`` episodes played in lockstep; per episode the transitions in the reference's order."""

    def __init__(self, model: FireSearch, n_agents: int, rngs: list[np.random.Generator]) -> None:
        self.model, self.rngs = model, rngs
        g = len(rngs)
        self.true_states = np.array([1 + int(rng.integers(model.n_rooms)) for rng in rngs])
        self.locations = np.full((g, n_agents), model.home, dtype=np.int64)
        self.beliefs = np.broadcast_to(model.initial_belief(), (g, n_agents, model.n_states)).copy()
        self.active = np.ones((g, n_agents), dtype=bool)
        self.steps = np.zeros(g, dtype=np.int64)
        self.transitions: list[list[tuple[int, np.ndarray, int, float, np.ndarray, bool]]] = [
            [] for _ in rngs
        ]

    def inputs(self, rows: np.ndarray, agent: int) -> np.ndarray:
        n = self.model.n_rooms
        return _input_vectors(n, self.locations[rows, agent], self.beliefs[rows, agent], n)


def _play_group(group: _Group, networks: tuple[QNetwork, ...], epsilon: float, max_steps: int) -> None:
    """Play every episode of the group to its end: the reference's ``_run_episode``, batched per agent."""
    model, n_agents = group.model, len(networks)
    while True:
        running = np.flatnonzero(group.active.any(axis=1) & (group.steps < max_steps))
        if running.size == 0:
            return
        acting = group.active[running]  # (R, m): who acts in this step
        position = np.cumsum(acting, axis=0) - 1  # row of (r, j) among agent j's acting rows
        inputs = [group.inputs(running[acting[:, j]], j) for j in range(n_agents)]
        q = [forward_rows(networks[j], inputs[j]) for j in range(n_agents)]

        actions = np.full(acting.shape, END, dtype=np.int64)
        for r, e in enumerate(running):  # each episode's own draws, in the reference's order
            for j in np.flatnonzero(acting[r]):
                if group.rngs[e].random() < epsilon:
                    actions[r, j] = group.rngs[e].integers(model.n_actions)
                else:
                    actions[r, j] = np.argmax(q[j][position[r, j]])
        rewards = np.zeros(acting.shape)
        for j in range(n_agents):
            rows = np.flatnonzero(acting[:, j])
            e_rows = running[rows]
            agent, team = np.full(rows.size, j), np.full(rows.size, n_agents)
            values = _reward(model.n_rooms, group.beliefs[e_rows, j], group.locations[e_rows, j], agent, team)
            rewards[rows, j] = values[np.arange(rows.size), actions[rows, j]]

        scouts = acting & (actions != END)
        uniforms = np.zeros(acting.shape)
        for r, e in enumerate(running):
            for j in np.flatnonzero(scouts[r]):
                uniforms[r, j] = group.rngs[e].random()
        for j in range(n_agents):
            rows = np.flatnonzero(scouts[:, j])
            e_rows, a = running[rows], actions[rows, j]
            o = _sample_observations(group.true_states[e_rows], a, uniforms[rows, j])
            group.locations[e_rows, j] = a - 1
            group.beliefs[e_rows, j] = _belief_update(model.n_rooms, group.beliefs[e_rows, j], a, o)[0]
        several = np.flatnonzero(scouts.sum(axis=1) > 1)
        if several.size:
            e_rows = running[several]
            components = np.where(scouts[several], 1 + group.locations[e_rows], -1)
            common = _novelty_biased(group.beliefs[e_rows], components, scouts[several], 0.8)
            for k, (r, e) in enumerate(zip(several, e_rows, strict=True)):
                group.beliefs[e, scouts[r]] = common[k]

        group.steps[running] += 1
        next_inputs = [group.inputs(running[acting[:, j]], j) for j in range(n_agents)]
        for r, e in enumerate(running):
            for j in np.flatnonzero(acting[r]):
                k, ended = position[r, j], bool(actions[r, j] == END)
                transition = (
                    int(j),
                    inputs[j][k],
                    int(actions[r, j]),
                    float(rewards[r, j]),
                    next_inputs[j][k],
                )
                group.transitions[e].append((*transition, ended))
                group.active[e, j] = not ended


def train_batched(
    config: TrainingConfig, seed: int, *, progress: Callable[[int], None] | None = None
) -> TrainingResult:
    """:func:`refimpl.learning.train`, vectorised over the episodes between two replays; same result."""
    learners = Learners.start(config, seed)
    while learners.within_budget:
        group = _Group(learners.model, config.n_agents, learners.episode_generators(config.replay_every))
        _play_group(group, learners.networks, learners.epsilon, config.max_steps)
        for transitions in group.transitions:  # episode by episode, as the reference adds them
            total = 0.0
            for j, x, a, r, x_next, ended in transitions:
                learners.memories[j].add(x, a, r, x_next, ended)
                total += r
            learners.finish_episode(total, len(transitions))
            if progress is not None:
                progress(learners.transitions)
            if not learners.within_budget:
                break
    return learners.result()
