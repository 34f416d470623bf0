"""MkDocs hook: the tutorial's replay page (``replay-25x8.html``), made from the mission its §8 walks
through when the site is built, so it always shows what the code does today (tests/test_tutorial.py
checks that the record is the tutorial's)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from refimpl.baselines import Greedy
from refimpl.mission import run_mission
from refimpl.records import MissionRecord
from refimpl.show import write_replay

PAGE = "replay-25x8.html"


def tutorial_record() -> MissionRecord:
    """The tutorial's §8 mission: BM in 25 rooms with 8 agents, generator seed 3."""
    return run_mission(25, 8, [Greedy()], rng=np.random.default_rng(3))


def on_post_build(config: Any, **kwargs: Any) -> None:
    title = "The tutorial's mission: BM in 25 rooms with 8 agents (numpy.random.default_rng(3))"
    write_replay(tutorial_record(), Path(config["site_dir"]) / PAGE, title)
