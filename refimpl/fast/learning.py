"""The vectorised twin of :func:`refimpl.learning.train` (§II-B, Eq. (2)).

The networks change only at a replay, every ``replay_every`` episodes, so the episodes between two replays
are independent given the networks and ε; each has its own generator (A-083). This twin plays such a group
of episodes in lockstep — per step one batched reward, Bayes filter, NB consensus and input encoding over
every acting agent of every episode, and one Q forward per agent — and hands the transitions to the replay
memories in the reference's order (episode by episode, step by step). The replays of all agents run
together: their parameters and Adam moments are stacked, so one matrix product or one elementwise Adam
operation serves every agent. Every batched operation repeats the reference's floating-point operations
per element, in the same order (:mod:`refimpl.fast.kernels`, A-090): matrix products are
:func:`refimpl.products.matmul`, whose entries depend only on their own row and column (A-263),
elementwise operations are unchanged by stacking, reductions run along the same axes. So the trained
networks are byte-identical to :func:`learning.train`'s under every training reading;
``tests/test_fast_learning.py`` checks it. The learners' model and consensus readings (A-241, A-280) reach
the kernels with the model and the config: the twin runs every reading of the catalogue. The inputs are
built here and valid by construction, so the unchecked kernels are called directly.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import time
from collections.abc import Callable

import numpy as np

from ..consensus import FOCUS_WEIGHT
from ..firesearch import END
from ..learning import Learners, TrainingConfig, TrainingResult, memory_capacity
from ..products import Factor, matmul, split_columns
from ..qnet import Adam, QNetwork
from .checkpoints import Checkpointing, capture, resume
from .kernels import (
    belief_update_rows,
    input_vector_rows,
    novelty_biased_rows,
    reward_rows,
    sample_observation_rows,
)
from .memories import StackedMemories

__all__ = ["train_batched"]

_ALIGN = 8  # float64 entries per 64 bytes: every stacked parameter array starts on a 64-byte boundary


def _aligned_zeros(rows: int, columns: int) -> np.ndarray:
    """A zeroed (rows, columns) float64 array whose data starts on a 64-byte boundary."""
    raw = np.zeros(rows * columns + _ALIGN)
    start = (-raw.ctypes.data % 64) // 8
    return raw[start : start + rows * columns].reshape(rows, columns)


class _Team:
    """The m networks of a team with their parameters, gradients and Adam moments stacked, one row of a
    (m, P) array per agent: ``W[l]`` is an (m, n_in, n_out) view, ``b[l]`` an (m, 1, n_out) view.

    The networks are rebound to views of the rows (:meth:`QNetwork.adopt`), so they always hold the
    current parameters. :meth:`step` is :func:`refimpl.qnet.train_step` of every agent of a slice at once:
    the same gradient and Adam arithmetic (A-052 – A-055), element by element.
    """

    def __init__(self, networks: tuple[QNetwork, ...], optimizer: Adam) -> None:
        self.networks = networks
        m, shapes = len(networks), [W.shape for W, _ in networks[0].layers]
        offsets, total = [], 0
        for n_in, n_out in shapes:
            offsets.append((total, total + -(-(n_in * n_out) // _ALIGN) * _ALIGN))
            total = offsets[-1][1] + -(-n_out // _ALIGN) * _ALIGN
        self.theta, self.grad = _aligned_zeros(m, total), _aligned_zeros(m, total)
        self.moment1, self.moment2 = np.zeros((m, total)), np.zeros((m, total))
        self.buffer1, self.buffer2 = np.zeros((m, total)), np.zeros((m, total))
        self.W: list[np.ndarray] = []
        self.b: list[np.ndarray] = []
        self.dW: list[np.ndarray] = []
        self.db: list[np.ndarray] = []
        for (n_in, n_out), (w_at, b_at) in zip(shapes, offsets, strict=True):
            for array, weights, biases in ((self.theta, self.W, self.b), (self.grad, self.dW, self.db)):
                weights.append(array[:, w_at : w_at + n_in * n_out].reshape(m, n_in, n_out))
                biases.append(array[:, b_at : b_at + n_out].reshape(m, 1, n_out))
        for j, network in enumerate(networks):
            for l, (W, b) in enumerate(network.layers):
                self.W[l][j], self.b[l][j, 0] = W, b
            network.adopt([(W[j], b[j, 0]) for W, b in zip(self.W, self.b, strict=True)])
        self.lr, self.beta1, self.beta2, self.eps = (
            optimizer.lr,
            optimizer.beta1,
            optimizer.beta2,
            optimizer.eps,
        )
        self.steps = [0] * m
        self._factors: list[Factor] | None = None

    def restore(self, theta: np.ndarray, moment1: np.ndarray, moment2: np.ndarray, steps: list[int]) -> None:
        """Take a checkpoint's parameters, Adam moments and step counts (:mod:`refimpl.fast.checkpoints`)."""
        self.theta[...], self.moment1[...], self.moment2[...] = theta, moment1, moment2
        self.steps = list(steps)
        self._changed()

    def _changed(self) -> None:
        self._factors = None  # the parameters changed
        for network in self.networks:
            network._changed()

    def factors(self, agents: slice | None = None) -> list[Factor]:
        """Every layer's stacked ``W`` split for :func:`refimpl.products.matmul` (A-263), computed once per
        update; ``agents`` selects a slice of the team. Each agent's columns are split on their own, so a
        slice equals the split of that agent's network."""
        if self._factors is None:
            self._factors = [split_columns(W) for W in self.W]
        if agents is None:
            return self._factors
        return [factor[agents] for factor in self._factors]

    def forward(self, agents: slice, x: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """The activations and Q of the agents' (k, B, n) inputs: ``network(x)`` of each agent."""
        activations, h = [x], x
        factors = self.factors(agents)
        for factor, b in zip(factors[:-1], self.b[:-1], strict=True):
            h = matmul(h, factor)
            h += b[agents]
            np.maximum(h, 0.0, out=h)
            activations.append(h)
        q = matmul(h, factors[-1])
        q += self.b[-1][agents]
        return activations, q

    def greedy_rows(self, agents: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The argmax of Q (ties lowest) of each input row ``x[i]`` under agent ``agents[i]``'s network.
        The rows are stacked per agent into an (m, R, n) array, padded with zeros; a row's products do not
        depend on the other rows (A-263), so each equals its single forward."""
        order = np.argsort(agents, kind="stable")
        counts = np.bincount(agents, minlength=len(self.networks))
        sorted_agents = agents[order]
        slot = np.arange(agents.size) - (np.cumsum(counts) - counts)[sorted_agents]
        h = np.zeros((counts.size, counts.max(), x.shape[1]))
        h[sorted_agents, slot] = x[order]
        _, q = self.forward(slice(None), h)
        greedy = np.empty(agents.size, dtype=np.int64)
        greedy[order] = np.argmax(q[sorted_agents, slot], axis=1)
        return greedy

    def step(self, agents: slice, activations: list[np.ndarray], error: np.ndarray, count: float) -> None:
        """One gradient step per agent, given ``mask * (q - targets)`` and ``sum(mask)``: the gradient of
        :meth:`QNetwork.loss_and_gradients` and one :meth:`Adam.step`, into the stacked rows in place."""
        delta = error
        delta *= 2.0 / count
        for depth in range(len(self.W) - 1, -1, -1):
            a_prev = activations[depth]
            self.dW[depth][agents] = matmul(a_prev.transpose(0, 2, 1), delta)
            np.sum(delta, axis=1, keepdims=True, out=self.db[depth][agents])
            if depth > 0:
                delta = matmul(delta, self.W[depth][agents].transpose(0, 2, 1))
                delta *= a_prev > 0.0
        self._changed()  # the parameters change below
        first = agents.start or 0
        self.steps[agents] = [self.steps[first] + 1] * len(self.steps[agents])
        correction1 = 1.0 - self.beta1 ** self.steps[first]
        correction2 = 1.0 - self.beta2 ** self.steps[first]
        theta, g = self.theta[agents], self.grad[agents]
        m, v, work, root = (
            self.moment1[agents],
            self.moment2[agents],
            self.buffer1[agents],
            self.buffer2[agents],
        )
        m *= self.beta1
        np.multiply(g, 1.0 - self.beta1, out=work)
        m += work
        v *= self.beta2
        np.multiply(g, g, out=work)
        work *= 1.0 - self.beta2
        v += work
        np.divide(m, correction1, out=work)
        work *= self.lr
        np.divide(v, correction2, out=root)
        np.sqrt(root, out=root)
        root += self.eps
        work /= root
        theta -= work


def _forward_with_next(
    team: _Team, agents: slice, x: np.ndarray, x_next: np.ndarray
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """The activations and Q of ``x`` and the Q of ``x_next`` from one forward of both: each row's result
    does not depend on the rows beside it (A-263), so this equals two forwards."""
    activations, q = team.forward(agents, np.concatenate([x, x_next], axis=1))
    b = x.shape[1]
    return [a[:, :b] for a in activations], q[:, :b], q[:, b:]


def _targets(
    q: np.ndarray, q_next: np.ndarray, batch: tuple[np.ndarray, ...], config: TrainingConfig
) -> np.ndarray:
    """:func:`refimpl.learning.q_target` of every agent's minibatch, (k, B, n_out), given its Q values, the
    Q values of its next inputs and the minibatch's (actions, rewards, ended)."""
    actions, rewards, ended = batch
    targets = q.copy()
    k, b = np.indices(actions.shape)
    bootstrap = np.where(ended, 0.0, config.gamma * q_next.max(axis=2))
    taken = (1.0 - config.beta) * q[k, b, actions] + config.beta * (rewards + bootstrap)
    targets[k, b, actions] = np.where(ended, rewards, taken) if config.end_target == "reward" else taken
    return targets


def _replay(team: _Team, memories: StackedMemories, config: TrainingConfig, rng: np.random.Generator) -> None:
    """Every agent's replay (:func:`refimpl.learning._replay`), the agents stacked; the minibatches are
    drawn first, in the reference's order (agent by agent, step by step)."""
    m = len(team.networks)
    if config.replay == "history":
        samples = [
            rng.choice(size, size=min(config.batch_size, size), replace=False) for size in memories.size
        ]
        same = all(len(s) == len(samples[0]) for s in samples)
        groups = (
            [(slice(None), np.stack(samples))]
            if same
            else [(slice(j, j + 1), s[None]) for j, s in enumerate(samples)]
        )
        for agents, batch in groups:
            x, x_next, actions, rewards, ended = memories.gather(np.arange(m)[agents], batch)
            activations, q, q_next = _forward_with_next(team, agents, x, x_next)
            targets = _targets(q, q_next, (actions, rewards, ended), config)
            count = float(targets.shape[1] * targets.shape[2])
            for step in range(config.updates_per_replay):
                if step:
                    activations, q = team.forward(agents, x)
                q -= targets  # mask * (q - targets) with the all-ones mask
                team.step(agents, activations, q, count)
        return
    samples = np.array(
        [
            [rng.integers(size, size=config.batch_size) for _ in range(config.updates_per_replay)]
            for size in memories.size
        ]
    ).transpose(1, 0, 2)  # (steps, m, B)
    xs, next_xs, actions, rewards, ended = memories.gather(np.arange(m), samples)
    k, b = np.indices(actions.shape[1:])
    everyone = slice(None)
    for step in range(config.updates_per_replay):
        activations, q, q_next = _forward_with_next(team, everyone, xs[step], next_xs[step])
        targets = _targets(q, q_next, (actions[step], rewards[step], ended[step]), config)
        mask = np.zeros_like(targets)
        mask[k, b, actions[step]] = 1.0
        q -= targets
        q *= mask
        team.step(everyone, activations, q, float(config.batch_size))


class _Group:
    """``G`` episodes of m agents played in lockstep; row ``e·m + j`` is agent j of episode e."""

    def __init__(self, learners: Learners, rngs: list[np.random.Generator]) -> None:
        model, m = learners.model, learners.config.n_agents
        self.model, self.m, self.rngs = model, m, rngs
        g = len(rngs)
        self.true_states = np.array([1 + int(rng.integers(model.n_rooms)) for rng in rngs])
        self.locations = np.full(g * m, model.home, dtype=np.int64)
        self.beliefs = np.broadcast_to(model.initial_belief(), (g * m, model.n_states)).copy()
        self.active = np.ones(g * m, dtype=bool)
        self.steps = np.zeros(g, dtype=np.int64)
        self.agents = np.tile(np.arange(m), g)
        self.team = np.full(g * m, m)
        self.current = self.inputs(np.arange(g * m))  # every agent's input for its next decision
        self.log: list[tuple[np.ndarray, ...]] = []  # per step: rows, x, a, r, x', ended

    def inputs(self, rows: np.ndarray) -> np.ndarray:
        n = self.model.n_rooms
        return input_vector_rows(n, self.locations[rows], self.beliefs[rows], n)


def _play_group(group: _Group, team: _Team, epsilon: float, config: TrainingConfig) -> None:
    """Play every episode of the group to its end: the reference's ``run_episode``, batched over the
    acting agents of all episodes, the draws from each episode's generator in the reference's order."""
    model, m = group.model, group.m
    n_actions, rng_random = model.n_actions, [rng.random for rng in group.rngs]
    rng_integers = [rng.integers for rng in group.rngs]
    while True:
        running = group.active.reshape(-1, m).any(axis=1) & (group.steps < config.max_steps)
        episodes = np.flatnonzero(running)
        if episodes.size == 0:
            return
        rows = np.flatnonzero(group.active & np.repeat(running, m))  # episode by episode, agent by agent
        agents = group.agents[rows]
        x = group.current[rows]
        greedy = team.greedy_rows(agents, x)

        actions, uniforms, at = greedy.tolist(), [], 0
        for e, count in zip(episodes.tolist(), np.bincount(rows // m)[episodes].tolist(), strict=True):
            random, integers = rng_random[e], rng_integers[e]
            for i in range(at, at + count):  # ε-greedy, agent by agent (learning._choose)
                if random() < epsilon:
                    actions[i] = int(integers(n_actions))
            for i in range(at, at + count):  # then the scouts' observation uniforms
                if actions[i] != END:
                    uniforms.append(random())
            at += count
        a = np.array(actions, dtype=np.int64)
        rewards = reward_rows(model, group.beliefs[rows], group.locations[rows], agents, group.team[rows])
        r = rewards[np.arange(rows.size), a]

        scouting = np.flatnonzero(a != END)
        scouts, scout_actions = rows[scouting], a[scouting]
        o = sample_observation_rows(group.true_states[scouts // m], scout_actions, np.array(uniforms))
        group.locations[scouts] = scout_actions - 1
        group.beliefs[scouts] = belief_update_rows(model, group.beliefs[scouts], scout_actions, o)[0]
        if config.next_state == "own":  # A-161: s' before consensus
            x_next = group.inputs(rows)
        scouting_rows = np.zeros(group.active.shape, dtype=bool)
        scouting_rows[scouts] = True
        members = scouting_rows.reshape(-1, m)
        several = np.flatnonzero(members.sum(axis=1) > 1)
        if several.size:
            beliefs = group.beliefs.reshape(-1, m, model.n_states)
            chosen = members[several]
            shift = 0 if config.alignment == "shifted" else 1  # A-188, as learning.run_episode
            components = np.where(chosen, shift + group.locations.reshape(-1, m)[several], -1)
            common = novelty_biased_rows(
                beliefs[several], components, chosen, FOCUS_WEIGHT, config.all_on_one
            )
            which, j = np.nonzero(chosen)
            beliefs[several[which], j] = common[which]
        group.current[rows] = group.inputs(rows)
        if config.next_state == "consensus":
            x_next = group.current[rows]

        group.steps[episodes] += 1
        ended = a == END
        group.active[rows[ended]] = False
        group.log.append((rows, x, a, r, x_next, ended))


def _take(learners: Learners, group: _Group, memories: StackedMemories) -> bool:
    """Book the group's episodes while the budget lasts and store their transitions, episode by episode and
    step by step (the reference's order); True when a replay is due."""
    m = group.m
    rows, x, a, r, x_next, ended = (np.concatenate(column) for column in zip(*group.log, strict=True))
    episode = rows // m
    order = np.argsort(episode, kind="stable")  # per episode: step by step, agent by agent
    counts = np.bincount(episode, minlength=len(group.rngs)).tolist()
    rewards, at, taken, due = r[order].tolist(), 0, 0, False
    for count in counts:
        if not learners.within_budget:
            break
        total = 0.0
        for value in rewards[at : at + count]:  # the reference's running sum
            total += value
        due = learners.book(total, count)
        at, taken = at + count, taken + 1
    keep = episode < taken
    order = np.argsort((rows % m * len(group.rngs) + episode)[keep], kind="stable")
    index = np.flatnonzero(keep)[order]
    agents = rows[index] % m
    starts = np.searchsorted(agents, np.arange(m + 1))
    for j in range(m):
        mine = index[starts[j] : starts[j + 1]]
        memories.add(j, x[mine], a[mine], r[mine], x_next[mine], ended[mine])
    return due


def train_batched(
    config: TrainingConfig,
    seed: int,
    *,
    progress: Callable[[int], None] | None = None,
    checkpoint: Checkpointing | None = None,
) -> TrainingResult:
    """:func:`refimpl.learning.train`, vectorised over the episodes between two replays; same result.

    ``progress`` is called with the number of transitions done after each group of ``replay_every``
    episodes (an episode batch). With ``checkpoint`` the run's state is written to its file between
    batches (:class:`refimpl.fast.checkpoints.Checkpointing`), and a run that finds the file there resumes
    from it: the result is the same bytes as an uninterrupted run's.
    """
    clock, spent = time.process_time(), 0.0  # the CPU time this run and the runs it resumes took
    learners = Learners.start(config, seed)  # checks the config and seed
    fingerprint = None if checkpoint is None else _fingerprint(config, seed)
    team = _Team(learners.networks, learners.optimizers[0])
    memories = StackedMemories(config.n_agents, memory_capacity(config), learners.networks[0].n_inputs)
    if checkpoint is not None and os.path.lexists(checkpoint.path):
        spent = resume(checkpoint.path, learners, team, memories, fingerprint)
    written = time.monotonic()
    while learners.within_budget:
        group = _Group(learners, learners.episode_generators(config.replay_every))
        _play_group(group, team, learners.epsilon, config)
        if _take(learners, group, memories):
            _replay(team, memories, config, learners.replay_rng)
            learners.decay()
        if checkpoint is not None and (
            not learners.within_budget or time.monotonic() - written >= checkpoint.every
        ):
            cpu_seconds = spent + time.process_time() - clock
            capture(learners, team, memories, cpu_seconds).save(checkpoint.path, config, seed, fingerprint)
            written = time.monotonic()
        if progress is not None:
            progress(learners.transitions)
    return learners.result(spent + time.process_time() - clock)


def _fingerprint(config: TrainingConfig, seed: int) -> str:
    """The arithmetic this refimpl trains ``config`` with, as 16 hex digits: the SHA-256 of the networks and
    rewards of a probe of the same scenario, readings and seed — two episodes of at most 8 steps, a replay
    of two steps on four samples after each. A checkpoint keeps it, and a refimpl whose probe gives other
    bytes refuses to resume it. It sees a change of the products, networks, optimiser, episode loop or
    readings; not one that shows only later in a long run."""
    probe = dataclasses.replace(
        config,
        transitions=None,
        episodes=2,
        replay_every=1,
        updates_per_replay=2,
        batch_size=4,
        memory_size=min(config.memory_size, 64),
        max_steps=min(config.max_steps, 8),
    )
    result = train_batched(probe, seed)
    digest = hashlib.sha256()
    for network in result.networks:
        digest.update(network.to_bytes())
    digest.update(result.episode_rewards.astype(np.float64).tobytes())
    return digest.hexdigest()[:16]
