"""The vectorised twin runs every evaluation reading (issue 11 §2, A-090, A-180): each value of every
reading that acts on a mission, a model or the summary is in its support, and runs bitwise equal to the
reference loop. The test names every missing reading value."""

from refimpl.baselines import Greedy
from refimpl.evaluation import mission_generators
from refimpl.fast import run_mission_batched, twin_can_run
from refimpl.mission import run_mission
from refimpl.options import MissionOptions
from refimpl.readings import READINGS

EVALUATION = ("mission", "model", "summary")


def test_every_evaluation_reading_is_in_the_twins_support():
    values = [(r.name, v) for r in READINGS if r.scope in EVALUATION or r.name == "reading" for v in r.values]
    assert {name for name, _ in values} >= {"reading", "timing", "drift", "spread"}
    missing = [
        f"{name}={value}" for name, value in values if not twin_can_run(MissionOptions(**{name: value}))
    ]
    assert missing == [], f"the twin does not run {', '.join(missing)}"


def test_every_evaluation_reading_runs_bitwise_in_the_twin():
    for reading in READINGS:
        if reading.scope not in EVALUATION or reading.name == "reading":  # "reading": tests/test_fast.py
            continue
        for value in reading.values[1:]:
            if not twin_can_run(MissionOptions(**{reading.name: value})):
                continue  # named by the test above
            for pse_rooms in (10, 20):  # η = 2, and one sub-environment of 20 rooms (model_20, A-186)
                options = {"pse_rooms": pse_rooms, reading.name: value}
                expected = [
                    run_mission(20, 6, [Greedy()], rng=g, **options) for g in mission_generators(4, 3)
                ]
                assert run_mission_batched(20, 6, [Greedy()], mission_generators(4, 3), **options) == expected
