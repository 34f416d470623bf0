"""The layout of a mission, §III-A/B: the sub-environments and where every agent works.

One value, computed here once and used by the reference loop, its twin, the PettingZoo environment and
the plots: the blocks of Eq. (5), the sub-environment models, D of Eq. (9), N_w(0) of Eq. (8) and each
agent's sub-environment and index within it (A-010: 0-based).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ._validation import check_int
from .distribution import agent_counts, distribution_matrix
from .firesearch import FireSearch
from .subenvironments import partition_states

if TYPE_CHECKING:
    from .options import MissionOptions

__all__ = ["Layout"]


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Layout:
    """The sub-environments of a building of ``n_rooms`` rooms cut into PSEs of ``pse_rooms`` rooms, and
    the ``n_agents`` agents distributed over them.

    - ``blocks[w]``: the building's rooms of sub-environment w (Eq. (5), §III-A), ``models[w]`` its model
      (one model object per sub-environment size: at most two);
    - ``initial_counts``: N_w(0) (Eq. (8), equal to Eq. (10) of D);
    - ``subenv[i]`` = i mod η, agent i's sub-environment (its row of D, Eq. (9), §III-B), and
      ``local[i]`` = i // η, its index within it;
    - :meth:`distribution_matrix`: D itself, r × η, built only for the loop that records on it.

    The arrays are read-only and O(r + η): a layout never holds D. Build it with :meth:`of`, which checks
    the sizes (r >= η, A-004).
    """

    n_rooms: int
    n_agents: int
    pse_rooms: int
    blocks: tuple[range, ...]
    models: tuple[FireSearch, ...]
    initial_counts: np.ndarray
    subenv: np.ndarray
    local: np.ndarray

    @staticmethod
    def check_sizes(n_rooms: Any, n_agents: Any) -> tuple[int, int]:
        """The building's rooms and the team's agents, each an int >= 1 (checked before the options)."""
        return check_int("n_rooms", n_rooms, minimum=1), check_int("n_agents", n_agents, minimum=1)

    @classmethod
    def of(
        cls, n_rooms: int, n_agents: int, pse_rooms: int, model_readings: Mapping[str, str] | None = None
    ) -> Layout:
        """The layout of Eqs. (5), (8) and (9) for these sizes (each an int >= 1, and r >= η); the
        sub-environment models take ``model_readings`` (A-180), the paper's by default."""
        n_rooms, n_agents = cls.check_sizes(n_rooms, n_agents)
        pse_rooms = check_int("pse_rooms", pse_rooms, minimum=1)
        blocks = tuple(partition_states(n_rooms, pse_rooms))  # Eq. (5)
        eta = len(blocks)
        initial_counts = agent_counts(n_agents, eta)  # Eq. (8); checks r >= η
        by_size = {size: FireSearch(size, **(model_readings or {})) for size in {len(b) for b in blocks}}
        agents = np.arange(n_agents)
        return cls(
            n_rooms=n_rooms,
            n_agents=n_agents,
            pse_rooms=pse_rooms,
            blocks=blocks,
            models=tuple(by_size[len(block)] for block in blocks),
            initial_counts=_frozen(initial_counts),
            subenv=_frozen(agents % eta),  # the column of agent i's 1 in D (Eq. (9))
            local=_frozen(agents // eta),
        )

    def distribution_matrix(self) -> np.ndarray:
        """D of Eq. (9), §III-B: the r × η 0/1 matrix with agent i's 1 in column i mod η (a new, writable
        array; Eq. (10) of it is :attr:`initial_counts`)."""
        return distribution_matrix(self.n_agents, self.eta)

    @classmethod
    def of_mission(cls, n_rooms: int, n_agents: int, options: MissionOptions) -> Layout:
        """The layout of a mission with these ``options``: Δ_S and the model readings (A-180) are the
        options'. Every engine of a mission (the loop, the twin, the environment, the plots) builds its
        layout here, so none can run another model than the mission's."""
        return cls.of(n_rooms, n_agents, options.pse_rooms, options.model_readings)

    @property
    def eta(self) -> int:
        """η, the number of sub-environments (Eq. (5))."""
        return len(self.blocks)

    @cached_property
    def starts(self) -> np.ndarray:
        """The first building room of every sub-environment (read-only)."""
        return _frozen(np.array([block.start for block in self.blocks]))

    @cached_property
    def sizes(self) -> np.ndarray:
        """The number of rooms of every sub-environment (read-only)."""
        return _frozen(np.array([len(block) for block in self.blocks]))

    def model_of(self, agent: int) -> FireSearch:
        """The model of agent ``agent``'s sub-environment."""
        return self.models[self.subenv[agent]]

    def n_local(self, agent: int) -> int:
        """N_w(0) of agent ``agent``'s sub-environment: the agents it shares it with, itself included."""
        return int(self.initial_counts[self.subenv[agent]])

    def true_states(self, fire_room: int) -> list[int]:
        """The state of every sub-environment for a fire in building room ``fire_room``: 1 + its room
        there, or 0 (``u``, no fire in it)."""
        return [1 + fire_room - block.start if fire_room in block else 0 for block in self.blocks]
