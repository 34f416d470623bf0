"""Decision rules: how an agent turns its location and belief into an action.

A decision rule is what Eq. (2), §II-B, calls π_i. Two kinds exist: :class:`QPolicy` wraps any callable
from the policy input vector to action values (a trained PSE network, Eq. (7) applied on top), and the
greedy baseline :class:`refimpl.baselines.Greedy` (§IV-A). The mission loop only talks to the protocol.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_int, fail
from .firesearch import FireSearch
from .subenvironments import asrp_action

__all__ = [
    "DecisionRule",
    "PolicyError",
    "QPolicy",
    "as_decision_rule",
    "assign_team",
    "check_model",
    "decide",
]


def check_model(model: object) -> FireSearch:
    """The (sub-)environment a decision rule acts in; anything but a :class:`FireSearch` is a TypeError."""
    if not isinstance(model, FireSearch):
        fail("model", model, "must be a refimpl.firesearch.FireSearch", TypeError)
    return model


class PolicyError(RuntimeError):
    """A policy raised, or returned action values that are not usable (wrong shape, NaN, inf)."""


@runtime_checkable
class DecisionRule(Protocol):
    """π_i of Eq. (2): the action index (0 = ``end``, 1 + k = scout room k) for one agent.

    ``model`` is the agent's (sub-)environment, ``location`` and ``belief`` its own, ``agent`` its index
    among the ``n_agents`` agents of the sub-environment. A rule trained for a PSE may say so with an
    attribute ``pse_rooms`` (Δ_S, as :class:`QPolicy` does); a mission then refuses another Δ_S (A-120).
    """

    def act(self, model: FireSearch, location: int, belief: np.ndarray, agent: int, n_agents: int) -> int: ...


@dataclass(frozen=True)
class QPolicy:
    """A trained policy of the PSE, applied with the Action-Space Reduced Policy.

    Eqs. (2), (6)–(7), §III-A: builds the PSE-sized input (padded, A-008), asks ``q_function`` for the
    ``pse_rooms + 1`` action values and takes the argmax of the first e = model.n_actions of them (ASRP;
    ``end`` first, A-007). In a sub-environment as large as the PSE this is the plain greedy policy.
    """

    q_function: Callable[[np.ndarray], np.ndarray]
    pse_rooms: int

    def __post_init__(self) -> None:
        check_int("pse_rooms", self.pse_rooms, minimum=1)
        if not callable(self.q_function):
            raise TypeError(
                f"q_function={self.q_function!r}: must be callable (input vector -> action values)"
            )

    def act(self, model: FireSearch, location: int, belief: ArrayLike, agent: int, n_agents: int) -> int:
        if check_model(model).n_rooms > self.pse_rooms:
            raise ValueError(
                f"model.n_rooms={model.n_rooms}: a sub-environment may not exceed the PSE's "
                f"{self.pse_rooms} rooms (Eq. (5))"
            )
        q = np.asarray(self.q_function(model.input_vector(location, belief, size=self.pse_rooms)))
        if q.shape != (self.pse_rooms + 1,) or not np.all(np.isfinite(q)):
            raise PolicyError(
                f"q_function returned {q!r}: expected {self.pse_rooms + 1} finite action values"
            )
        return asrp_action(q, model.n_actions)


def as_decision_rule(policy: object, pse_rooms: int) -> DecisionRule:
    """A decision rule as it is, or a plain callable (input vector → action values) as a :class:`QPolicy`."""
    if isinstance(policy, DecisionRule):
        return policy
    if callable(policy):
        return QPolicy(policy, pse_rooms)
    raise TypeError(f"policy={policy!r}: must be a DecisionRule or a callable returning action values")


def assign_team(team: Any, pse_rooms: int, local: Sequence[int]) -> tuple[DecisionRule, ...]:
    """Each agent's decision rule: the j-th agent of every sub-environment (``local`` = j) uses
    ``team[j % len(team)]`` (A-060); plain callables become :class:`QPolicy` of ``pse_rooms`` rooms.

    Δ_S has one owner, the mission's ``pse_rooms``: a member that declares another ``pse_rooms`` is a
    ValueError naming both (A-120).
    """
    if isinstance(team, (str, bytes)) or not isinstance(team, Sequence) or len(team) == 0:
        fail("team", team, "must be a non-empty sequence of decision rules or callables", TypeError)
    rules = [as_decision_rule(member, pse_rooms) for member in team]
    for k, rule in enumerate(rules):
        declared = getattr(rule, "pse_rooms", pse_rooms)
        if declared != pse_rooms:
            fail(
                f"team[{k}].pse_rooms",
                declared,
                f"must equal the mission's pse_rooms = {pse_rooms}: the policy was made for a PSE of "
                f"{declared} rooms, the building is cut into sub-environments of {pse_rooms} (A-120)",
            )
    return tuple(rules[j % len(rules)] for j in local)


def decide(
    rule: DecisionRule,
    model: FireSearch,
    location: int,
    belief: np.ndarray,
    local: int,
    n_local: int,
    *,
    agent: int,
    step: int,
) -> int:
    """π_i of Eq. (2) (with ASRP inside QPolicy) for agent ``agent`` at global step ``step``; a policy
    that raises or returns an invalid action fails the mission with a PolicyError naming both."""
    try:
        action = rule.act(model, location, belief, local, n_local)
    except Exception as exc:
        raise PolicyError(f"agent {agent} at step {step}: its policy failed: {exc}") from exc
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
        raise PolicyError(f"agent {agent} at step {step}: action {action!r} is not an integer")
    if not 0 <= action < model.n_actions:
        raise PolicyError(f"agent {agent} at step {step}: action {action} outside 0..{model.n_actions - 1}")
    return int(action)
