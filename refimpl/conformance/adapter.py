"""The adapter protocol: how an implementation under test meets the vectors, and refimpl's own adapter.

Every method takes the inputs of a case exactly as JSON decodes them (ints, floats, bools, strings,
None, lists, dicts), as keyword arguments named like the case's ``inputs``, and returns plain values:
ints, floats, bools, sequences (numpy arrays are fine) and, where noted, a mapping. A method the adapter
does not have skips its cases; raising ``NotImplementedError`` skips one case. Invalid input must raise
``ValueError`` (a broken rule) or ``TypeError`` (a wrong kind of value) whose message names the argument.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, cast

import numpy as np

from .. import completion, consensus, distribution, pomdp, subenvironments
from .._validation import fail
from ..baselines import Greedy
from ..completion import Eq12Reading
from ..firesearch import FireSearch
from ..layout import Layout
from ..mission import Mission
from ..options import MissionOptions
from ..policies import QPolicy
from ..qnet import QNetwork
from ..records import MissionRecord
from ..success import claim
from .loading import adapter_factory, load_adapter

__all__ = [
    "MISSION_CONFIG",
    "Adapter",
    "ReferenceAdapter",
    "adapter_factory",
    "load_adapter",
    "mission_outcome",
    "network_from_json",
    "team_member",
]

Vector = Sequence[float]
Matrix = Sequence[Sequence[float]]
Layers = Sequence[Mapping[str, Any]]
"""A Q-network as JSON: ``[{"W": n_in × n_out, "b": n_out}, ...]``, input layer first (A-050, A-056)."""

MISSION_CONFIG = ("n_rooms", "n_agents", *MissionOptions.vector_fields())
"""The inputs of a mission case that configure :class:`refimpl.mission.Mission`: the building, the team
size and the options the vectors state (:meth:`refimpl.options.MissionOptions.vector_fields`)."""


class Adapter(Protocol):
    """The functions the vectors exercise; an adapter implements the ones it claims (see module doc)."""

    def num_subenvironments(self, dim_s_env: int, delta_s: int) -> int:
        """η of Eq. (5), §III-A."""
        ...

    def partition_states(self, dim_s_env: int, delta_s: int) -> Sequence[Sequence[int]]:
        """The sub-environments of §III-A as lists of 0-based state indices."""
        ...

    def asrp_action(self, q: Vector, e: int) -> int:
        """0-based argmax over the first e action values, Eqs. (6)–(7), §III-A."""
        ...

    def agent_counts(self, r: int, eta: int) -> Sequence[int]:
        """N_w of Eq. (8), §III-B, for w = 1 … η."""
        ...

    def distribution_matrix(self, r: int, eta: int) -> Sequence[Sequence[int]]:
        """D of Eq. (9), §III-B: r rows of η entries 0/1."""
        ...

    def counts_from_matrix(self, D: Sequence[Sequence[int]]) -> Sequence[int]:
        """N_w of Eq. (10), §III-B: the column sums of D."""
        ...

    def record_end(self, D: Sequence[Sequence[int]], ended: int | Sequence[bool]) -> Sequence[Sequence[int]]:
        """D after Eq. (11), §III-C; ``ended`` is an agent index or a boolean mask over agents."""
        ...

    def mission_complete(
        self, counts: Sequence[int], l: int, reading: str, initial_counts: Sequence[int] | None
    ) -> bool:
        """The condition of Eq. (12), §III-C, under one reading of A-005."""
        ...

    def belief_update(self, belief: Vector, action: int, observation: int, T: Any, O: Any) -> Vector:
        """Bayes filter of §II-A with ``T[a][s][s']`` and ``O[a][s'][o]`` (A-020)."""
        ...

    def consensus_step(self, beliefs: Matrix, alpha: Matrix, adjacency: Sequence[Sequence[bool]]) -> Matrix:
        """One step of Eq. (3), §II-C, with the agent's own term (A-025)."""
        ...

    def average_consensus(
        self, beliefs: Matrix, adjacency: Sequence[Sequence[bool]], gain: float, tol: float, max_iter: int
    ) -> Mapping[str, Any]:
        """Eq. (3) iterated until it settles (A-027, A-028): ``{"beliefs", "iterations", "converged"}``."""
        ...

    def novelty_biased_consensus(
        self, beliefs: Matrix, components: Sequence[int], focus_weight: float
    ) -> Vector:
        """The common belief by the NB rule (A-029)."""
        ...

    def firesearch_belief_update(self, n_rooms: int, belief: Vector, action: int, observation: int) -> Vector:
        """The fire-search Bayes filter of §IV (A-030, A-032, A-033)."""
        ...

    def firesearch_reward(
        self,
        n_rooms: int,
        belief: Vector,
        location: int,
        agent: int,
        n_agents: int,
        rank_ties: str = "anchored",
        home_tours: str = "spread",
        end_tour: str = "none",
        model_20: str = "general",
    ) -> Vector:
        """R(b, a) of [1] for every action, ``end`` first (A-034 … A-040), under the reward's readings
        (A-184, A-181, A-182, A-186; optional inputs, the paper profile's values by default)."""
        ...

    def firesearch_greedy_action(
        self, n_rooms: int, belief: Vector, location: int, agent: int, n_agents: int
    ) -> int:
        """The BM baseline's action, §IV-A (A-041)."""
        ...

    def firesearch_input_vector(self, n_rooms: int, location: int, belief: Vector, size: int) -> Vector:
        """The policy input: one-hot location then belief, padded to a PSE of ``size`` rooms (A-008)."""
        ...

    def qnetwork_forward(self, layers: Layers, x: Vector | Matrix) -> Vector | Matrix:
        """Action values of a ReLU MLP with a linear output layer (A-050, A-056)."""
        ...

    def qpolicy_action(
        self, layers: Layers, pse_rooms: int, n_rooms: int, location: int, belief: Vector
    ) -> int:
        """A PSE network with ASRP in a sub-environment of ``n_rooms`` rooms, Eqs. (6)–(7) (A-007, A-008)."""
        ...

    def replay_mission(
        self,
        n_rooms: int,
        n_agents: int,
        team: Sequence[Mapping[str, Any]],
        pse_rooms: int,
        l: int,
        reading: str,
        max_steps: int,
        consensus: str,
        message_loss: float,
        timing: str,
        single: str,
        alignment: str,
        all_on_one: str,
        success_rule: str,
        step_cap: str,
        drift: str,
        rank_ties: str,
        home_tours: str,
        end_tour: str,
        bm_ties: str,
        model_20: str,
        fire_room: int,
        observations: Sequence[Sequence[int]],
        received: Sequence[Sequence[Sequence[bool]]] | None,
    ) -> Mapping[str, Any]:
        """A whole mission (§III over §IV) with the realised observations (and, with message loss, the
        realised deliveries) given, under the readings named (A-180: ``timing`` … ``model_20``, the
        fields of :class:`refimpl.options.MissionOptions`); its outcome and trace."""
        ...

    def mission_claim(
        self,
        n_rooms: int,
        n_agents: int,
        pse_rooms: int,
        success_rule: str,
        beliefs: Sequence[Vector],
        fire_room: int,
    ) -> Mapping[str, Any]:
        """The room a finished mission names from its agents' last beliefs under a success rule, §IV-A
        (A-062, A-187, A-300): ``{"claimant", "claimed_room", "success"}``."""
        ...


def network_from_json(layers: Layers) -> QNetwork:
    """A :class:`refimpl.qnet.QNetwork` from its JSON form (see ``Layers``)."""
    if isinstance(layers, (str, bytes)) or not isinstance(layers, Sequence):
        fail("layers", layers, 'must be a list of {"W": ..., "b": ...} layers', TypeError)
    for index, layer in enumerate(layers):
        if not isinstance(layer, Mapping) or set(layer) != {"W", "b"}:
            fail(f"layers[{index}]", layer, 'must be a mapping with exactly the keys "W" and "b"', TypeError)
    return QNetwork([(layer["W"], layer["b"]) for layer in layers])


def _names(prefix: str, count: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{index}" for index in range(count))


def _tabular(T: Any, O: Any) -> pomdp.POMDP:
    """A POMDP around T and O (sizes read from their shapes); R and γ do not enter the filter (A-022)."""
    t_shape, o_shape = np.shape(T), np.shape(O)
    n_actions = t_shape[0] if t_shape else 1
    n_states = t_shape[1] if len(t_shape) > 1 else 1
    n_observations = o_shape[-1] if o_shape else 1
    return pomdp.POMDP(
        _names("s", n_states), _names("a", n_actions), _names("o", n_observations), T, O, None, 1.0
    )


def team_member(member: Any, index: int) -> object:
    """A team member from its JSON form: ``{"rule": "greedy"}`` or ``{"rule": "qnetwork", "layers": ...}``."""
    rule = member.get("rule") if isinstance(member, Mapping) else None
    if rule == "qnetwork":
        return network_from_json(member.get("layers")).forward
    if rule != "greedy":
        fail(f"team[{index}]", member, 'must be {"rule": "greedy"} or {"rule": "qnetwork", "layers": [...]}')
    return Greedy()


_EXACT = 2**53


def integers_by_value(value: Any) -> Any:
    """``value`` with every integral float (``2.0``) an int, recursively: a number is an integer when its
    value is integral, however JSON spells it (A-140); refimpl's own functions take Python ints."""
    if isinstance(value, float) and value.is_integer() and abs(value) <= _EXACT:
        return int(value)
    if isinstance(value, list):
        return [integers_by_value(item) for item in value]
    if isinstance(value, dict):
        return {key: integers_by_value(item) for key, item in value.items()}
    return value


def _by_value(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def read(self: object, *args: Any, **inputs: Any) -> Any:
        converted = {key: integers_by_value(item) for key, item in inputs.items()}
        return method(self, *map(integers_by_value, args), **converted)

    return read


def _inputs_by_value(cls: type) -> type:
    """Every public method of ``cls`` reads its inputs with :func:`integers_by_value`."""
    for name, member in list(vars(cls).items()):
        if not name.startswith("_") and callable(member):
            setattr(cls, name, _by_value(member))
    return cls


@_inputs_by_value
class ReferenceAdapter:
    """refimpl behind the adapter protocol: each method reads the JSON values by value (``2.0`` is the
    integer 2, A-140), converts them and calls the reference."""

    def num_subenvironments(self, dim_s_env: int, delta_s: int) -> int:
        return subenvironments.num_subenvironments(dim_s_env, delta_s)

    def partition_states(self, dim_s_env: int, delta_s: int) -> list[list[int]]:
        return [list(block) for block in subenvironments.partition_states(dim_s_env, delta_s)]

    def asrp_action(self, q: Vector, e: int) -> int:
        return subenvironments.asrp_action(q, e)

    def agent_counts(self, r: int, eta: int) -> list[int]:
        return distribution.agent_counts(r, eta).tolist()

    def distribution_matrix(self, r: int, eta: int) -> list[list[int]]:
        return distribution.distribution_matrix(r, eta).tolist()

    def counts_from_matrix(self, D: Sequence[Sequence[int]]) -> list[int]:
        return distribution.counts_from_matrix(D).tolist()

    def record_end(self, D: Sequence[Sequence[int]], ended: int | Sequence[bool]) -> list[list[int]]:
        mask = ended if isinstance(ended, int) else np.asarray(ended)
        return completion.record_end(D, mask).tolist()

    def mission_complete(
        self, counts: Sequence[int], l: int, reading: str, initial_counts: Sequence[int] | None
    ) -> bool:
        return completion.mission_complete(  # the reading is passed on as given: refimpl checks it
            counts, l, reading=cast(Eq12Reading, reading), initial_counts=initial_counts
        )

    def belief_update(self, belief: Vector, action: int, observation: int, T: Any, O: Any) -> list[float]:
        return pomdp.belief_update(belief, action, observation, _tabular(T, O)).tolist()

    def consensus_step(
        self, beliefs: Matrix, alpha: Matrix, adjacency: Sequence[Sequence[bool]]
    ) -> list[list[float]]:
        return consensus.consensus_step(beliefs, alpha, adjacency).tolist()

    def average_consensus(
        self, beliefs: Matrix, adjacency: Sequence[Sequence[bool]], gain: float, tol: float, max_iter: int
    ) -> dict[str, Any]:
        result = consensus.average_consensus(beliefs, adjacency, gain=gain, tol=tol, max_iter=max_iter)
        return {
            "beliefs": result.beliefs.tolist(),
            "iterations": result.iterations,
            "converged": result.converged,
        }

    def novelty_biased_consensus(
        self, beliefs: Matrix, components: Sequence[int], focus_weight: float
    ) -> list[float]:
        return consensus.novelty_biased_consensus(beliefs, components, focus_weight=focus_weight).tolist()

    def firesearch_belief_update(
        self, n_rooms: int, belief: Vector, action: int, observation: int
    ) -> list[float]:
        return FireSearch(n_rooms).belief_update(np.asarray(belief), action, observation).tolist()

    def firesearch_reward(
        self,
        n_rooms: int,
        belief: Vector,
        location: int,
        agent: int,
        n_agents: int,
        rank_ties: str = "anchored",
        home_tours: str = "spread",
        end_tour: str = "none",
        model_20: str = "general",
    ) -> list[float]:
        readings = dict(rank_ties=rank_ties, home_tours=home_tours, end_tour=end_tour, model_20=model_20)
        model = FireSearch(n_rooms, **readings)
        return model.reward(np.asarray(belief), location, agent, n_agents).tolist()

    def firesearch_greedy_action(
        self, n_rooms: int, belief: Vector, location: int, agent: int, n_agents: int
    ) -> int:
        return FireSearch(n_rooms).greedy_action(np.asarray(belief), location, agent, n_agents)

    def firesearch_input_vector(self, n_rooms: int, location: int, belief: Vector, size: int) -> list[float]:
        return FireSearch(n_rooms).input_vector(location, np.asarray(belief), size).tolist()

    def qnetwork_forward(self, layers: Layers, x: Vector | Matrix) -> list[Any]:
        return network_from_json(layers).forward(x).tolist()

    def qpolicy_action(
        self, layers: Layers, pse_rooms: int, n_rooms: int, location: int, belief: Vector
    ) -> int:
        policy = QPolicy(network_from_json(layers).forward, pse_rooms)
        return policy.act(FireSearch(n_rooms), location, np.asarray(belief), 0, 1)

    def replay_mission(
        self,
        n_rooms: int,
        n_agents: int,
        team: Sequence[Mapping[str, Any]],
        fire_room: int,
        observations: Sequence[Sequence[int]],
        received: Sequence[Sequence[Sequence[bool]]] | None,
        **options: Any,
    ) -> dict[str, Any]:
        members = [team_member(member, index) for index, member in enumerate(team)]
        replay: tuple[Any, ...] = (fire_room, np.asarray(observations, dtype=np.int64).reshape(-1, n_agents))
        if received is not None:
            replay += (np.asarray(received, dtype=bool).reshape(-1, n_agents, n_agents),)
        mission = Mission(n_rooms, n_agents, members, replay=replay, **options)
        while not mission.done:
            mission.step()
        return mission_outcome(mission.record())

    def mission_claim(
        self,
        n_rooms: int,
        n_agents: int,
        pse_rooms: int,
        success_rule: str,
        beliefs: Sequence[Vector],
        fire_room: int,
    ) -> dict[str, Any]:
        options = MissionOptions(pse_rooms=pse_rooms, success_rule=success_rule)  # checks both
        layout = Layout.of(n_rooms, n_agents, options.pse_rooms)
        if isinstance(beliefs, (str, bytes)) or not isinstance(beliefs, Sequence):
            fail("beliefs", beliefs, "must be a list of beliefs, one per agent", TypeError)
        if len(beliefs) != layout.n_agents:
            fail("beliefs", beliefs, f"must hold one belief per agent, {layout.n_agents}")
        subenv, local = layout.subenv.tolist(), layout.local.tolist()
        claimant, room = claim(
            options.success_rule, layout.models, layout.starts.tolist(), subenv, local, beliefs, fire_room
        )
        return {"claimant": claimant, "claimed_room": room, "success": room == fire_room}


def mission_outcome(record: MissionRecord) -> dict[str, Any]:
    """A record's outcome and trace: its JSON form without the inputs of a mission case (the building,
    the options and readings, the fire's room and, in the trace, the realised deliveries)."""
    given = ("n_rooms", "n_agents", *MissionOptions.names(), "readings", "fire_room")
    outcome = {key: value for key, value in record.to_dict().items() if key not in given}
    outcome["trace"] = [{k: v for k, v in step.items() if k != "received"} for step in outcome["trace"]]
    return outcome
