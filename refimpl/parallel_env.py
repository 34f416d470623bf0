"""A PettingZoo ``ParallelEnv`` of the extended fire-search mission (§III over §IV).

The environment drives the reference loop :class:`refimpl.mission.Mission`; the caller's actions take the
place of the team's decision rules. Everything else is the mission's: the partition (Eq. (5)), the
distribution of agents (Eqs. (8)–(9)), the coordinated end (Eq. (12)), consensus and the step cap.

- Agents ``"agent_0"`` … ``"agent_{r-1}"``; agent i works in sub-environment i mod η (A-010).
- Observation: the policy input of the PSE (:meth:`FireSearch.input_vector` with ``size = pse_rooms``),
  a ``Box(0, 1)`` of 2·(Δ_S + 1) values, the same for every agent so one PSE network fits all (A-110).
- Action: ``Discrete(e)`` with e the number of actions of the agent's own sub-environment (0 = ``end``,
  1 + k = scout room k): ASRP's truncation, Eq. (7), is the space itself (A-111).
- Reward: the reward of [1] (:meth:`FireSearch.reward`) of the executed action on the belief the agent
  acted on (A-112), under the mission's own model readings (its layout's models, A-180). Termination:
  the agent executed ``end`` (its own or Eq. (12)'s); truncation: the step cap retired it (A-113).
  ``infos`` carry the belief over the agent's sub-environment and its location.

Needs the optional ``pettingzoo`` extra; ``import refimpl`` does not import this module.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, cast

import numpy as np

from ._validation import check_int, fail
from .firesearch import END, FireSearch
from .layout import Layout
from .mission import Mission
from .options import MissionOptions
from .records import MissionRecord

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as exc:  # the optional extra is absent
    raise ImportError(
        "refimpl.parallel_env needs the optional 'pettingzoo' extra (pettingzoo, gymnasium): "
        f"pip install 'refimpl[pettingzoo]' ({exc})"
    ) from exc

__all__ = ["FireSearchParallelEnv"]


class FireSearchParallelEnv(ParallelEnv):
    """The extended fire-search mission as a PettingZoo parallel environment (§III, §IV; A-110 … A-114).

    Arguments as for :class:`refimpl.mission.Mission`: a building of ``n_rooms`` rooms, ``n_agents``
    agents, and the mission options of :class:`refimpl.options.MissionOptions` as keywords or one
    ``options`` object (a PSE of ``pse_rooms`` rooms, Eq. (12) with ``l`` and ``reading`` (A-005), the
    per-agent step cap ``max_steps`` (A-064), the ``consensus`` rule (A-063), …). ``reset(seed=s)``
    starts the mission that ``run_mission(..., rng=numpy.random.default_rng(s))`` would run (A-114).
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "refimpl_firesearch_v0", "render_modes": []}

    def __init__(
        self,
        n_rooms: int = 10,
        n_agents: int = 3,
        *,
        options: MissionOptions | None = None,
        **keywords: Any,
    ) -> None:
        n_rooms, n_agents = Layout.check_sizes(n_rooms, n_agents)
        self._options = MissionOptions.of(options, **keywords)
        self._layout = Layout.of_mission(n_rooms, n_agents, self._options)  # the mission's own
        self.possible_agents = [f"agent_{i}" for i in range(self._layout.n_agents)]
        self.agents: list[str] = []
        size = 2 * (self._options.pse_rooms + 1)
        self.observation_spaces = {
            name: spaces.Box(0.0, 1.0, shape=(size,), dtype=np.float64) for name in self.possible_agents
        }
        self.action_spaces = {
            name: spaces.Discrete(self._layout.model_of(i).n_actions)
            for i, name in enumerate(self.possible_agents)
        }
        self._mission: Mission | None = None
        self._rng: np.random.Generator | None = None

    # -- spaces -------------------------------------------------------------------------------------
    def _check_agent(self, agent: Any) -> str:
        if not isinstance(agent, str):
            fail("agent", agent, "must be an agent name (a str)", TypeError)
        if agent not in self.observation_spaces:
            fail("agent", agent, f"must be one of {self.possible_agents}")
        return agent

    def observation_space(self, agent: str) -> spaces.Box:
        """The policy input of the PSE, 2·(Δ_S + 1) values in [0, 1] (A-110)."""
        return self.observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(e)``, e the number of actions of the agent's sub-environment (Eq. (6), A-111)."""
        return self.action_spaces[self._check_agent(agent)]

    # -- episode ------------------------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start a mission; ``seed`` (an int >= 0) re-seeds the environment's generator (A-114).

        Without ``seed`` the next mission continues the generator (a fresh unseeded one the first
        time). ``options`` must be None or a mapping; no option is defined, so it is unused.
        """
        if seed is not None:
            self._rng = np.random.default_rng(check_int("seed", seed, minimum=0))
        elif self._rng is None:
            self._rng = np.random.default_rng()
        if options is not None and not isinstance(options, Mapping):
            fail("options", options, "must be None or a mapping", TypeError)
        layout = self._layout  # the caller chooses every action (no team)
        self._mission = Mission(layout.n_rooms, layout.n_agents, None, options=self._options, rng=self._rng)
        self.agents = list(self.possible_agents)
        observations = {name: self._observe(i) for i, name in enumerate(self.agents)}
        return observations, {name: self._info(i) for i, name in enumerate(self.agents)}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One global step of the mission with the live agents' ``actions`` (Eqs. (11)–(12), A-112, A-113).

        ``actions`` maps every live agent, and only those, to an action of its ``action_space``. Returns
        (observations, rewards, terminations, truncations, infos) for the agents that were live.
        """
        mission = self._mission
        if mission is None or not self.agents:
            raise RuntimeError("no mission is running: call reset() first")
        live = [self.possible_agents.index(name) for name in self.agents]
        chosen = self._check_actions(actions, live)
        values = {i: self._reward_vector(i) for i in live}  # R(b, ·) on the belief acted on
        record = mission.step(chosen)
        names = {i: self.possible_agents[i] for i in live}
        executed = {i: record.actions[i] for i in live}
        observations = {names[i]: self._observe(i) for i in live}
        rewards = {names[i]: float(values[i][executed[i]]) for i in live}
        terminations = {names[i]: executed[i] == END for i in live}
        truncations = {names[i]: executed[i] != END and not mission.active[i] for i in live}
        infos = {
            names[i]: self._info(i) | {"executed_action": executed[i], "observation": record.observations[i]}
            for i in live
        }
        self.agents = [names[i] for i in live if mission.active[i]]
        return observations, rewards, terminations, truncations, infos

    def record(self) -> MissionRecord:
        """The finished mission's record, as :func:`refimpl.mission.run_mission` returns it."""
        if self._mission is None:
            raise RuntimeError("no mission has been started: call reset() first")
        return self._mission.record()

    def _check_actions(self, actions: Any, live: list[int]) -> dict[int, int]:
        if not isinstance(actions, Mapping):
            fail("actions", actions, "must be a mapping from agent name to action", TypeError)
        expected = {self.possible_agents[i] for i in live}
        if unknown := sorted(set(actions) - expected, key=str):
            fail("actions", actions, f"names agents that are not live: {unknown}")
        if missing := sorted(expected - set(actions)):
            fail("actions", actions, f"lacks an action for live agents {missing}")
        chosen = {}
        for i in live:
            name = self.possible_agents[i]
            action = check_int(f"actions[{name!r}]", actions[name], minimum=0)
            e = self.action_spaces[name].n
            if action >= e:
                fail(f"actions[{name!r}]", action, f"must be < e = {e}, the actions of its sub-environment")
            chosen[i] = action
        return chosen

    def _live(self) -> Mission:
        """The running mission: the helpers below are called only once reset() has started one."""
        return cast(Mission, self._mission)

    def _reward_vector(self, i: int) -> np.ndarray:
        mission = self._live()
        layout = mission.layout  # the running mission's model readings
        model: FireSearch = layout.model_of(i)
        return model.reward(mission.beliefs[i], mission.locations[i], int(layout.local[i]), layout.n_local(i))

    def _observe(self, i: int) -> np.ndarray:
        mission = self._live()
        return mission.layout.model_of(i).input_vector(
            mission.locations[i], mission.beliefs[i], size=self._options.pse_rooms
        )

    def _info(self, i: int) -> dict[str, Any]:
        mission = self._live()
        return {
            "belief": np.array(mission.beliefs[i]),
            "location": int(mission.locations[i]),
            "subenvironment": int(self._layout.subenv[i]),
        }
