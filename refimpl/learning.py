"""§II-B: independent learners — one Q-network per agent, trained by Q-learning with experience replay.

Eq. (2), §II-B: every agent i learns its own policy π_i. Training follows [1] (docs/case-study-model.md):
an episode places the fire in one room, chosen uniformly; every agent starts at home with the initial
belief; each step every active agent picks an ε-greedy action from its own network, receives the reward of
[1] for its belief and location, scouts (or ends), updates its belief, and the scouting agents agree on a
novelty-biased belief (§II-C; which entry a room biases and the all-on-one case are the consensus readings,
A-188, A-189, A-280). The transition (input, action, reward, next input, ended) goes to the agent's
replay memory. Every ``replay_every`` episodes each network takes ``updates_per_replay`` gradient steps on
minibatches (the replay regime is a reading, A-160) with the target of [1]

    target = (1 − β) Q(s, a) + β (r + γ max_a' Q(s', a')),     (the bootstrap γ max dropped at a = end)

or, as a reading, r alone at ``end`` (A-240), and ε decays by ``epsilon_decay`` down to ``epsilon_min``.
The same network predicts Q(s', ·) (no target network, A-081); s' is the next input after the step's
consensus, or, as a reading, before it (A-161). The Eq. (12) coordinated end is not part of training
(A-082). The learners' model is ``FireSearch(n_rooms)`` with the config's model readings (A-241).

The budget is a number of agent transitions (or, if asked, of episodes), the same for every scenario
(A-080): larger buildings with
more agents complete fewer episodes in it, as in Fig. 2. Everything random is drawn from generators spawned
from one seed — one generator per episode, so episodes between two replays could run in any order or in
parallel — and the same config and seed give byte-identical networks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from ._validation import check_int, fail
from .consensus import novelty_biased_consensus
from .firesearch import END, FireSearch
from .qnet import Adam, QNetwork, train_step
from .training_config import (
    COMPANION_REPLAY,
    CONSENSUS_READINGS,
    END_TARGETS,
    MODEL_READINGS,
    NEXT_STATES,
    REPLAYS,
    TrainingConfig,
)

__all__ = [
    "COMPANION_REPLAY",
    "CONSENSUS_READINGS",
    "END_TARGETS",
    "MODEL_READINGS",
    "NEXT_STATES",
    "REPLAYS",
    "Learners",
    "ReplayMemory",
    "TrainingConfig",
    "TrainingResult",
    "memory_capacity",
    "q_target",
    "train",
]


class ReplayMemory:
    """One agent's transitions (input, action, reward, next input, ended): a ring buffer of ``capacity``
    entries, or, with ``capacity=None``, the whole history (A-160)."""

    def __init__(self, capacity: int | None, n_inputs: int) -> None:
        self.capacity = None if capacity is None else check_int("capacity", capacity, minimum=1)
        rows = 1024 if capacity is None else capacity
        self.inputs = np.zeros((rows, n_inputs))
        self.next_inputs = np.zeros((rows, n_inputs))
        self.actions = np.zeros(rows, dtype=np.int64)
        self.rewards = np.zeros(rows)
        self.ended = np.zeros(rows, dtype=bool)
        self.size = 0
        self._next = 0

    def add(self, x: np.ndarray, action: int, reward: float, x_next: np.ndarray, ended: bool) -> None:
        k = self._next
        if self.capacity is None and k == len(self.actions):  # the whole history: grow by doubling
            for name in ("inputs", "next_inputs", "actions", "rewards", "ended"):
                array = getattr(self, name)
                setattr(self, name, np.concatenate([array, np.zeros_like(array)]))
        self.inputs[k], self.actions[k], self.rewards[k] = x, action, reward
        self.next_inputs[k], self.ended[k] = x_next, ended
        self._next = k + 1 if self.capacity is None else (k + 1) % self.capacity
        self.size = self._next if self.capacity is None else min(self.size + 1, self.capacity)

    def sample(self, rng: np.random.Generator, batch_size: int) -> np.ndarray:
        """Indices of a minibatch drawn uniformly with replacement."""
        return rng.integers(self.size, size=batch_size)

    def sample_distinct(self, rng: np.random.Generator, batch_size: int) -> np.ndarray:
        """Indices of ``min(batch_size, size)`` distinct transitions, drawn uniformly (A-160)."""
        return rng.choice(self.size, size=min(batch_size, self.size), replace=False)


def q_target(
    q: np.ndarray,
    q_next: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
    ended: np.ndarray,
    beta: float,
    gamma: float,
    end_target: str = "blended",
) -> np.ndarray:
    """Training targets of [1] for a minibatch: Q(s, ·) with the taken action's entry replaced by
    (1 − β) Q(s, a) + β (r + γ max Q(s', ·)), the bootstrap term dropped at ``end`` (§II-B;
    docs/case-study-model.md); under ``end_target="reward"`` an ``end`` entry is r alone (A-240)."""
    if end_target not in END_TARGETS:
        fail("end_target", end_target, f"must be one of {', '.join(map(repr, END_TARGETS))}")
    targets = q.copy()
    rows = np.arange(len(actions))
    bootstrap = np.where(ended, 0.0, gamma * q_next.max(axis=1))
    taken = (1.0 - beta) * q[rows, actions] + beta * (rewards + bootstrap)
    targets[rows, actions] = np.where(ended, rewards, taken) if end_target == "reward" else taken
    return targets


@dataclass(frozen=True)
class TrainingResult:
    """The trained networks (one per agent) and the per-episode team reward (Fig. 2), with the CPU seconds
    the training took (summed across the runs a checkpointed one resumed; a measurement, not compared)."""

    config: TrainingConfig
    seed: int
    networks: tuple[QNetwork, ...]
    episode_rewards: np.ndarray = field(repr=False)
    transitions: int
    cpu_seconds: float = field(default=0.0, compare=False)

    @property
    def episodes(self) -> int:
        return int(self.episode_rewards.size)


class Episode:
    """One training episode of the PSE (or of a whole building, for dedicated policies)."""

    def __init__(self, model: FireSearch, n_agents: int, fire_room: int) -> None:
        self.model, self.n_agents = model, n_agents
        self.true_state = 1 + fire_room
        self.locations = [model.home] * n_agents
        self.beliefs = [model.initial_belief() for _ in range(n_agents)]
        self.active = [True] * n_agents
        self.steps = 0

    def inputs(self, agent: int) -> np.ndarray:
        return self.model.input_vector(self.locations[agent], self.beliefs[agent])


def _choose(
    network: QNetwork, x: np.ndarray, epsilon: float, n_actions: int, rng: np.random.Generator
) -> int:
    """ε-greedy: a uniformly random action with probability ε, else the argmax of Q (ties lowest)."""
    if rng.random() < epsilon:
        return int(rng.integers(n_actions))
    return int(np.argmax(network(x)))


def run_episode(
    episode: Episode,
    networks: tuple[QNetwork, ...],
    memories: list[ReplayMemory],
    epsilon: float,
    config: TrainingConfig,
    rng: np.random.Generator,
) -> tuple[float, int]:
    """Play one episode, storing every agent transition; returns the team reward and the transitions.
    The stored next input is taken after the step's consensus or, under ``next_state="own"``, before it
    (A-161); the consensus takes the config's ``alignment`` and ``all_on_one`` (A-188, A-189, A-280)."""
    model, total, count, max_steps = episode.model, 0.0, 0, config.max_steps
    while any(episode.active) and episode.steps < max_steps:
        acting = [j for j in range(episode.n_agents) if episode.active[j]]
        inputs = {j: episode.inputs(j) for j in acting}
        actions = {j: _choose(networks[j], inputs[j], epsilon, model.n_actions, rng) for j in acting}
        rewards = {
            j: float(model.reward(episode.beliefs[j], episode.locations[j], j, episode.n_agents)[actions[j]])
            for j in acting
        }
        scouts = [j for j in acting if actions[j] != END]
        for j in scouts:
            observation = model.sample_observation(episode.true_state, actions[j], float(rng.random()))
            episode.locations[j] = actions[j] - 1
            episode.beliefs[j] = model.belief_update(episode.beliefs[j], actions[j], observation)
        own = {j: episode.inputs(j) for j in acting} if config.next_state == "own" else {}
        if len(scouts) > 1:
            shift = 0 if config.alignment == "shifted" else 1  # room k biases entry k − 1 or k
            common = novelty_biased_consensus(
                np.stack([episode.beliefs[j] for j in scouts]),
                np.array([shift + episode.locations[j] for j in scouts]),
                all_on_one=config.all_on_one,
            )
            for j in scouts:
                episode.beliefs[j] = common.copy()
        episode.steps += 1
        for j in acting:
            ended = actions[j] == END
            episode.active[j] = not ended
            memories[j].add(inputs[j], actions[j], rewards[j], own[j] if own else episode.inputs(j), ended)
            total += rewards[j]
            count += 1
    return total, count


def _targets(
    network: QNetwork, memory: ReplayMemory, batch: np.ndarray, config: TrainingConfig
) -> np.ndarray:
    return q_target(
        network(memory.inputs[batch]),
        network(memory.next_inputs[batch]),
        memory.actions[batch],
        memory.rewards[batch],
        memory.ended[batch],
        config.beta,
        config.gamma,
        config.end_target,
    )


def _replay(
    network: QNetwork, optimizer: Adam, memory: ReplayMemory, config: TrainingConfig, rng: np.random.Generator
) -> None:
    """One replay of one agent in the config's regime (A-160)."""
    if config.replay == "history":  # one sample, targets fixed, full-batch steps on every output
        batch = memory.sample_distinct(rng, config.batch_size)
        x, targets = memory.inputs[batch], _targets(network, memory, batch, config)
        for _ in range(config.updates_per_replay):
            train_step(network, optimizer, x, targets)
        return
    for _ in range(config.updates_per_replay):
        batch = memory.sample(rng, config.batch_size)
        targets = _targets(network, memory, batch, config)
        mask = np.zeros_like(targets)
        mask[np.arange(len(batch)), memory.actions[batch]] = 1.0
        train_step(network, optimizer, memory.inputs[batch], targets, mask)


@dataclass
class Learners:
    """The independent learners being trained: one network, optimiser and replay memory per agent, and
    the generators of a training run (A-083). Shared by :func:`train` and its vectorised twin."""

    config: TrainingConfig
    seed: int
    model: FireSearch
    networks: tuple[QNetwork, ...]
    optimizers: list[Adam]
    memories: list[ReplayMemory]
    episode_seeds: np.random.SeedSequence
    replay_rng: np.random.Generator
    epsilon: float
    rewards: list[float] = field(default_factory=list)
    transitions: int = 0

    @classmethod
    def start(cls, config: TrainingConfig, seed: int) -> Learners:
        if not isinstance(config, TrainingConfig):
            fail("config", config, "must be a TrainingConfig", TypeError)
        seed = check_int("seed", seed, minimum=0)
        init_seed, episode_seeds, replay_seed = np.random.SeedSequence(seed).spawn(3)
        init_rng = np.random.default_rng(init_seed)
        model = config.model
        n_inputs = 2 * (config.n_rooms + 1)
        networks = tuple(
            QNetwork.init(n_inputs, model.n_actions, config.hidden, rng=init_rng)
            for _ in range(config.n_agents)
        )
        return cls(
            config,
            seed,
            model,
            networks,
            [Adam(lr=config.learning_rate) for _ in networks],
            [ReplayMemory(memory_capacity(config), n_inputs) for _ in networks],
            episode_seeds,
            np.random.default_rng(replay_seed),
            config.epsilon_start,
        )

    def episode_generators(self, count: int) -> list[np.random.Generator]:
        """The generators of the next ``count`` episodes (episode k uses the k-th child seed)."""
        return [np.random.default_rng(child) for child in self.episode_seeds.spawn(count)]

    def book(self, total: float, count: int) -> bool:
        """Book an episode's team reward and transitions; True when a replay is due (every
        ``replay_every`` episodes)."""
        self.rewards.append(total)
        self.transitions += count
        return len(self.rewards) % self.config.replay_every == 0

    def replay(self) -> None:
        """Every agent's replay, in agent order, then the ε decay."""
        for network, optimizer, memory in zip(self.networks, self.optimizers, self.memories, strict=True):
            _replay(network, optimizer, memory, self.config, self.replay_rng)
        self.decay()

    def decay(self) -> None:
        self.epsilon = max(self.config.epsilon_min, self.epsilon * self.config.epsilon_decay)

    @property
    def within_budget(self) -> bool:
        if self.config.episodes is not None:
            return len(self.rewards) < self.config.episodes
        return self.transitions < cast(int, self.config.transitions)  # one budget is set (__post_init__)

    def result(self, cpu_seconds: float) -> TrainingResult:
        rewards = np.array(self.rewards)
        return TrainingResult(self.config, self.seed, self.networks, rewards, self.transitions, cpu_seconds)


def memory_capacity(config: TrainingConfig) -> int | None:
    """The replay memory's capacity for ``config``: unbounded (None) for the companion's full history."""
    return None if config.replay == "history" else config.memory_size


def train(
    config: TrainingConfig, seed: int, *, progress: Callable[[int], None] | None = None
) -> TrainingResult:
    """Train one Q-network per agent within the config's budget of transitions or episodes (§II-B,
    Eq. (2)).

    ``progress`` is called with the number of transitions done after each episode (for a progress bar).
    The same config and seed give byte-identical networks and rewards.
    """
    clock = time.process_time()
    learners = Learners.start(config, seed)
    while learners.within_budget:
        (episode_rng,) = learners.episode_generators(1)
        episode = Episode(learners.model, config.n_agents, int(episode_rng.integers(config.n_rooms)))
        total, count = run_episode(
            episode, learners.networks, learners.memories, learners.epsilon, config, episode_rng
        )
        if learners.book(total, count):
            learners.replay()
        if progress is not None:
            progress(learners.transitions)
    return learners.result(time.process_time() - clock)
