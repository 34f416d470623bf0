"""The replay memories of a team's agents, stacked (the training twin's, :mod:`refimpl.fast.learning`):
each agent's :class:`refimpl.learning.ReplayMemory` as rows of (agents, capacity, …) arrays (A-160)."""

from __future__ import annotations

import numpy as np

__all__ = ["StackedMemories"]

_COLUMNS = ("inputs", "next_inputs", "actions", "rewards", "ended")


class StackedMemories:
    """The agents' replay memories as stacked arrays, (m, capacity, …): rings of ``capacity`` entries, or
    the whole history when ``capacity`` is None (growing); the content of each agent's
    :class:`refimpl.learning.ReplayMemory`."""

    def __init__(self, n_agents: int, capacity: int | None, n_inputs: int) -> None:
        self.capacity, rows = capacity, capacity or 1024
        self.inputs = np.zeros((n_agents, rows, n_inputs))
        self.next_inputs = np.zeros((n_agents, rows, n_inputs))
        self.actions = np.zeros((n_agents, rows), dtype=np.int64)
        self.rewards = np.zeros((n_agents, rows))
        self.ended = np.zeros((n_agents, rows), dtype=bool)
        self.size = [0] * n_agents
        self.cursor = [0] * n_agents

    def _grow(self, rows: int) -> None:
        for name in _COLUMNS:
            old = getattr(self, name)
            new = np.zeros((old.shape[0], rows, *old.shape[2:]), dtype=old.dtype)
            new[:, : old.shape[1]] = old
            setattr(self, name, new)

    def add(
        self, j: int, x: np.ndarray, a: np.ndarray, r: np.ndarray, x_next: np.ndarray, e: np.ndarray
    ) -> None:
        """Add agent j's transitions in order, as that many ``ReplayMemory.add`` calls would."""
        k, at = len(a), self.cursor[j]
        if self.capacity is None:
            if at + k > self.actions.shape[1]:
                self._grow(max(2 * self.actions.shape[1], at + k))
            positions: slice | np.ndarray = slice(at, at + k)
            self.cursor[j] = self.size[j] = at + k
        else:
            keep = min(k, self.capacity)  # of more than a ring's worth, only the last ones remain
            x, a, r, x_next, e = x[-keep:], a[-keep:], r[-keep:], x_next[-keep:], e[-keep:]
            positions = (at + k - keep + np.arange(keep)) % self.capacity
            self.cursor[j] = (at + k) % self.capacity
            self.size[j] = min(self.size[j] + k, self.capacity)
        self.inputs[j, positions], self.next_inputs[j, positions] = x, x_next
        self.actions[j, positions], self.rewards[j, positions], self.ended[j, positions] = a, r, e

    def gather(self, agents: np.ndarray, batch: np.ndarray) -> tuple[np.ndarray, ...]:
        """Inputs, next inputs, actions, rewards and ended flags of ``batch`` (…, k, B) of ``agents`` (k,)."""
        j = agents[:, None]
        return tuple(
            array[j, batch]
            for array in (self.inputs, self.next_inputs, self.actions, self.rewards, self.ended)
        )

    def in_use(self) -> tuple[np.ndarray, ...]:
        """Inputs, next inputs, actions, rewards and ended flags of the rows in use (a ring's every row, the
        history's first ``max(size)``), for a checkpoint."""
        rows = self.capacity if self.capacity is not None else max(self.size)
        return tuple(getattr(self, name)[:, :rows] for name in _COLUMNS)

    def restore(self, columns: tuple[np.ndarray, ...], size: list[int], cursor: list[int]) -> None:
        """Take a checkpoint's memories: :meth:`in_use`'s arrays, each agent's size and cursor."""
        rows = columns[0].shape[1]
        if rows > self.actions.shape[1]:
            self._grow(rows)
        for name, column in zip(_COLUMNS, columns, strict=True):
            getattr(self, name)[:, :rows] = column
        self.size, self.cursor = list(size), list(cursor)
