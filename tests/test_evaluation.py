"""§IV-A: the success rate with its Wilson interval, iterations mean ± std, independent mission seeds."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from refimpl.baselines import Greedy
from refimpl.evaluation import evaluate, mission_generators, summarise, wilson_interval
from refimpl.mission import run_mission


def test_wilson_worked_example():
    low, high = wilson_interval(94, 100)
    assert (round(low, 4), round(high, 4)) == (0.8752, 0.9722)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0


@given(trials=st.integers(1, 10_000), data=st.data())
def test_wilson_contains_the_rate(trials, data):
    successes = data.draw(st.integers(0, trials))
    low, high = wilson_interval(successes, trials)
    assert 0.0 <= low <= successes / trials <= high <= 1.0


@pytest.mark.parametrize(
    ("args", "exc", "match"),
    [
        ((5, 0), ValueError, r"trials=0: must be >= 1"),
        ((6, 5), ValueError, r"successes=6: must be <= trials = 5"),
        ((1.0, 5), TypeError, r"successes=1.0"),
        ((1, 5, math.nan), ValueError, r"z=nan"),
    ],
)
def test_wilson_rejects_bad_input(args, exc, match):
    with pytest.raises(exc, match=match):
        wilson_interval(*args)


def test_summary_figures():
    records = [run_mission(10, 3, [Greedy()], rng=rng) for rng in mission_generators(1, 6)]
    summary = summarise(records)
    iterations = np.array([r.iterations for r in records])
    assert summary.missions == 6
    assert summary.successes == sum(r.success for r in records)
    assert summary.iterations_mean == iterations.mean()
    assert summary.iterations_std == pytest.approx(iterations.std(ddof=1))
    with pytest.raises(ValueError, match=r"records=\[\]: must hold at least one mission"):
        summarise([])


def test_missions_are_independent_and_reproducible():
    a = [g.random() for g in mission_generators(0, 5)]
    assert len(set(a)) == 5
    assert a == [g.random() for g in mission_generators(0, 5)]
    assert evaluate(10, 3, [Greedy()], missions=8, seed=3, pse_rooms=10) == evaluate(
        10, 3, [Greedy()], missions=8, seed=3, pse_rooms=10
    )


def test_every_team_faces_the_same_fires():
    """A-065: the fire's room is drawn first from the mission's generator, whatever the team."""
    fires_bm = [
        run_mission(25, 8, [Greedy()], rng=g, pse_rooms=25).fire_room for g in mission_generators(0, 10)
    ]
    fires_ext = [
        run_mission(25, 8, [Greedy()], rng=g, pse_rooms=10).fire_room for g in mission_generators(0, 10)
    ]
    assert fires_bm == fires_ext
