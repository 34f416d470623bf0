"""§II-B: the configuration of a training run — the learners' hyper-parameters and the readings they train
under, checked once (A-080 – A-082, A-160, A-161, A-170, A-240, A-241, A-280).

The readings' values are the rows of the catalogue (:data:`refimpl.readings.CATALOGUE`): the training
readings and the model and NB consensus readings a learner sees.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ._validation import check_int, fail
from .firesearch import DRIFTS, END_TOURS, HOME_TOURS, MODELS_20, RANK_TIES, FireSearch
from .readings import CATALOGUE

__all__ = [
    "COMPANION_REPLAY",
    "CONSENSUS_READINGS",
    "DEFAULT_TRANSITIONS",
    "END_TARGETS",
    "MODEL_READINGS",
    "NEXT_STATES",
    "REPLAYS",
    "TrainingConfig",
]

_ROWS = {row.name: row for row in CATALOGUE}

REPLAYS = _ROWS["replay"].values
"""The replay regimes (A-160): the readings of :attr:`TrainingConfig.replay`."""
NEXT_STATES = _ROWS["next_state"].values
"""Where s' of the Q target is taken (A-161): the readings of :attr:`TrainingConfig.next_state`."""
END_TARGETS = _ROWS["end_target"].values
"""The Q target of a transition whose action is ``end`` (A-240): the readings of
:attr:`TrainingConfig.end_target`."""
MODEL_READINGS: dict[str, tuple[str, ...]] = {
    "drift": DRIFTS,
    "rank_ties": RANK_TIES,
    "home_tours": HOME_TOURS,
    "end_tour": END_TOURS,
    "model_20": MODELS_20,
}
"""The readings of :class:`refimpl.firesearch.FireSearch` a learner sees (its belief updates and its
reward), fields of :class:`TrainingConfig` too (A-241); ``bm_ties`` acts on BM only."""
CONSENSUS_READINGS: dict[str, tuple[str, ...]] = {
    name: _ROWS[name].values for name in ("alignment", "all_on_one")
}
"""The NB consensus readings of the mission (A-188, A-189) that the learners' consensus takes too, fields
of :class:`TrainingConfig` (A-280)."""
_READINGS = {
    "replay": REPLAYS,
    "next_state": NEXT_STATES,
    "end_target": END_TARGETS,
    **MODEL_READINGS,
    **CONSENSUS_READINGS,
}


DEFAULT_TRANSITIONS = 300_000  # the budget when neither transitions nor episodes is given


@dataclass(frozen=True)
class TrainingConfig:
    """Hyper-parameters of the independent learners' training, §II-B, as [1] runs it
    (docs/case-study-model.md, "Q-network and training"; A-080 – A-082), three training readings and the
    model readings the learners see. The budget is ``transitions`` or ``episodes``, at most one of them;
    with neither, 300,000 agent transitions (A-170).

    - ``replay`` (A-160): ``"ring"`` (default): every ``replay_every`` episodes each network takes
      ``updates_per_replay`` gradient steps, each on a fresh minibatch of ``batch_size`` transitions drawn
      with replacement from its ``memory_size`` ring memory, targets from the current network, only the
      taken action trained (A-052). ``"history"`` (the companion code's regime): every ``replay_every``
      episodes one sample of ``batch_size`` distinct transitions (all, if fewer) from the agent's whole
      history (``memory_size`` is not used), its targets computed once, then ``updates_per_replay``
      full-batch gradient steps on the mean squared error over every output. The companion code runs it
      with ``batch_size=256, updates_per_replay=512`` (:data:`COMPANION_REPLAY`).
    - ``next_state`` (A-161): the s' of the Q target: ``"consensus"`` (default): the agent's input after
      the step's NB consensus; ``"own"`` (the companion code): after its own Bayes update, before consensus.
    - ``end_target`` (A-240): the target of a transition whose action is ``end``: ``"blended"`` (default)
      (1 − β) Q(s, end) + β r, the bootstrap dropped; ``"reward"`` (the companion code): r alone.
    - ``drift``, ``rank_ties``, ``home_tours``, ``end_tour``, ``model_20`` (A-183, A-184, A-181, A-182,
      A-186; :data:`MODEL_READINGS`): the learners' model is ``FireSearch(n_rooms, **model_readings)``
      (:attr:`model`), so its belief updates and its reward R(b, a) follow them (A-241).
    - ``alignment``, ``all_on_one`` (A-188, A-189; :data:`CONSENSUS_READINGS`): the learners' NB consensus,
      as the mission's: room k biases entry k (``"room"``) or entry k − 1 (``"shifted"``, the companion
      code's ``ConsensusFunction``, which its training calls too); a component every observer stands on
      is their plain mean (``"mean"``) or 0.8 × it (``"scaled"``) (A-280).

    The defaults are the readings the shipped weights were trained with (the ``paper`` profile);
    :meth:`to_dict` lists a reading only when it differs from its default, so the shipped manifest is
    unchanged and a manifest says what its weights were trained under.
    """

    n_rooms: int = 10
    n_agents: int = 3
    transitions: int | None = None  # budget in agent transitions, 300,000 unless episodes ...
    episodes: int | None = None  # ... is given instead: at most one of the two is set
    hidden: tuple[int, ...] = (64, 64)
    learning_rate: float = 1e-3
    beta: float = 0.98
    gamma: float = 0.001
    epsilon_start: float = 1.0
    epsilon_decay: float = 0.995
    epsilon_min: float = 0.01
    replay_every: int = 10  # episodes
    updates_per_replay: int = 8
    batch_size: int = 64
    memory_size: int = 20_000
    max_steps: int = 150  # per agent per episode
    replay: str = "ring"
    next_state: str = "consensus"
    end_target: str = "blended"
    drift: str = "fraction"  # A-183 …
    rank_ties: str = "anchored"
    home_tours: str = "spread"
    end_tour: str = "none"
    model_20: str = "general"  # … A-186: the model readings of the learners
    alignment: str = "room"  # A-188 …
    all_on_one: str = "mean"  # … A-189: the learners' NB consensus (A-280)

    def __post_init__(self) -> None:
        for name in ("n_rooms", "n_agents", "replay_every", "updates_per_replay"):
            check_int(name, getattr(self, name), minimum=1)
        if self.transitions is not None and self.episodes is not None:
            fail("episodes", self.episodes, f"give one budget, not also transitions={self.transitions}")
        if self.transitions is None and self.episodes is None:
            object.__setattr__(self, "transitions", DEFAULT_TRANSITIONS)
        for name in ("transitions", "episodes"):
            if getattr(self, name) is not None:
                check_int(name, getattr(self, name), minimum=1)
        for name in ("batch_size", "memory_size", "max_steps"):
            check_int(name, getattr(self, name), minimum=1)
        if not isinstance(self.hidden, tuple) or not self.hidden:
            fail("hidden", self.hidden, "must be a non-empty tuple of layer widths")
        for width in self.hidden:
            check_int("hidden", width, minimum=1)
        for name in ("learning_rate", "beta", "gamma", "epsilon_start", "epsilon_decay", "epsilon_min"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                fail(name, value, "must be a real number", TypeError)
            if not 0.0 <= value <= 1.0:
                fail(name, value, "must lie in [0.0, 1.0]")
        if self.learning_rate == 0:
            fail("learning_rate", self.learning_rate, "must be > 0")
        for name, readings in _READINGS.items():
            if getattr(self, name) not in readings:
                fail(name, getattr(self, name), f"must be one of {', '.join(map(repr, readings))}")

    def to_dict(self) -> dict[str, Any]:
        """The config as JSON-ready data (for the manifest); a reading appears only when not the default."""
        data = asdict(self) | {"hidden": list(self.hidden)}
        for name, readings in _READINGS.items():
            if data[name] == readings[0]:
                del data[name]
        return data

    @property
    def model_readings(self) -> dict[str, str]:
        """The learners' model readings, by name (A-241)."""
        return {name: getattr(self, name) for name in MODEL_READINGS}

    @property
    def model(self) -> FireSearch:
        """The learners' model: ``FireSearch(n_rooms)`` with :attr:`model_readings` (A-241)."""
        return FireSearch(self.n_rooms, **self.model_readings)


COMPANION_REPLAY: dict[str, Any] = {"replay": "history", "batch_size": 256, "updates_per_replay": 512}
"""The companion code's replay (A-160): ``TrainingConfig(**COMPANION_REPLAY)``; its next state is
``next_state="own"`` (A-161)."""
