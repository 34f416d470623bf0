"""Watch a mission: a self-contained HTML page replaying one record step by step (``refimpl show``).

:func:`replay_frames` derives what the page draws from a :class:`refimpl.records.MissionRecord`,
:func:`replay_page` and :func:`write_replay` make the page, and ``refimpl show`` writes it for mission K of
an evaluation seed, the record ``refimpl evaluate`` evaluates as its K-th mission.
"""

from .frames import ENDINGS, replay_frames
from .page import replay_page, write_replay

__all__ = ["ENDINGS", "replay_frames", "replay_page", "write_replay"]
