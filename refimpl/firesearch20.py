"""§IV: the companion code's own model for a 20-room building with 6 agents (reading ``model_20``, A-186).

The authors' companion code of [1] trains and tests its 20L×6A policies and its 20-room BM on a model of
its own (``FireModel_ver2_POMDP20x6.py`` in GitHub ``selimovict/MultiAgentRL``), which differs from the
10-room reward that refimpl generalises to every size (:mod:`refimpl.firesearch`). With
``FireSearch(20, model_20="companion")`` the reward uses these values instead; docs/case-study-model.md,
"The 20-room model", lists them with their source. Nothing here is used unless that reading is chosen.
"""

from __future__ import annotations

import numpy as np

from ._validation import check_int, fail
from .firesearch_values import TOUR_SCORES, RewardCase

__all__ = ["CASES_20", "HOME_TOURS_20", "tour_row_20"]

N_ROOMS_20 = 20

# The four cases while `u` leads, searching, nearly sure and sure: only the tour and own-room terms
# while `u` leads (`end` −10), ranks 4 and 5 in the search case, `end` 300 when sure.
CASES_20 = (
    RewardCase((), 0.0, -10.0),
    RewardCase((200.0, 160.0, 120.0, 100.0, 70.0), -100.0, -100.0),
    RewardCase((200.0, 160.0, 120.0), -100.0, 100.0),
    RewardCase((200.0, 120.0, 100.0), -100.0, 300.0),
)

# Agent j's home tour (1-based rooms scoring 6, 3, 2, 1) and direction (+1 forward, −1 backward), j < 6.
HOME_TOURS_20 = (
    ((1, 2, 3, 4), 1),
    ((10, 9, 8, 7), -1),
    ((4, 5, 6, 7), 1),
    ((11, 12, 13, 14), 1),
    ((20, 19, 18, 17), -1),
    ((14, 15, 16, 17), 1),
)


def tour_row_20(location: int, agent: int) -> np.ndarray:
    """Tour scores (20,) of the 20-room model for agent ``agent`` (its table ``agent % 6``) at ``location``
    (0 … 19 rooms, 20 home).

    From room k (1-based) the rooms k+d, …, k+4d (cyclic) score 6, 3, 2, 1. From home the rooms of the
    agent's home tour do, and so do the rooms the same offsets reach from the index the code gives home
    (−1): rooms 1, 2, 3 score 3, 2, 1 for a forward agent, rooms 18, 17, 16, 15 score 6, 3, 2, 1 for a
    backward one — a slip of the source, kept as it plays (A-186). Where two rules meet, the higher score
    stays, as the source's if-chain gives it. ``location`` and ``agent`` are ints >= 0, ``location`` <= 20.
    """
    location = check_int("location", location, minimum=0)
    if location > N_ROOMS_20:
        fail("location", location, f"must be <= {N_ROOMS_20} (rooms 0 … {N_ROOMS_20 - 1}, home {N_ROOMS_20})")
    agent = check_int("agent", agent, minimum=0)
    starts, step = HOME_TOURS_20[agent % len(HOME_TOURS_20)]
    here = -1 if location == N_ROOMS_20 else location + 1  # the source's 1-based index, home −1
    row = np.zeros(N_ROOMS_20, dtype=np.int64)
    for level in reversed(range(len(TOUR_SCORES))):  # higher scores written last, so they stay
        reached = here + step * (level + 1)
        if step > 0 and reached > N_ROOMS_20:  # the source wraps forward offsets above 20 only …
            reached %= N_ROOMS_20
        elif step < 0 and reached < 1:  # … and backward ones below 1 only
            reached += N_ROOMS_20
        targets = [reached] + ([starts[level]] if location == N_ROOMS_20 else [])
        for room in targets:
            if 1 <= room <= N_ROOMS_20:
                row[room - 1] = TOUR_SCORES[level]
    return row
