"""Beliefs never become NaN: 10^6 Bayes updates, and observations of tiny probability."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl import pomdp
from refimpl.fast.kernels import belief_update_rows, sample_observation_rows
from refimpl.firesearch import END, FireSearch
from refimpl.firesearch_values import NONE, THERMAL, UNKNOWN, VIDEO
from refimpl.mission import run_mission

# --- 2. beliefs never become NaN ------------------------------------------------------------------------


def test_the_batched_filter_is_the_reference_filter():
    """The 10^6-update tests run the twin's filter kernel; it is bitwise the reference update (A-090)."""
    rng = np.random.default_rng(0)
    for n_rooms in (1, 2):
        model = FireSearch(n_rooms)
        beliefs = rng.dirichlet(np.ones(n_rooms + 1), size=300)
        actions = rng.integers(0, n_rooms + 1, size=300)
        observations = np.where(actions == END, UNKNOWN, rng.integers(0, 4, size=300))
        twin, _ = belief_update_rows(model, beliefs, actions, observations)
        reference = [model.belief_update(*row) for row in zip(beliefs, actions, observations, strict=True)]
        assert np.array_equal(twin, np.array(reference))


def million_updates(n_rooms, choose):
    """10^6 Bayes updates: 1000 independent agents × 1000 steps; ``choose(t, rng)`` picks the actions and
    observations. After every step every belief is checked: finite, >= 0, sum 1 within 1e-9."""
    model, rng = FireSearch(n_rooms), np.random.default_rng(n_rooms)
    beliefs = np.tile(model.initial_belief(), (1000, 1))
    fire = rng.integers(0, n_rooms + 1, size=1000)
    for t in range(1000):
        actions, observations = choose(t, rng, model, fire)
        beliefs, totals = belief_update_rows(model, beliefs, actions, observations)
        assert np.all(totals > 0.0) and np.all(np.isfinite(beliefs)) and np.all(beliefs >= 0.0)
        assert np.all(np.abs(beliefs.sum(axis=1) - 1.0) <= pomdp.PROBABILITY_ATOL)
    return beliefs


def sampled(t, rng, model, fire):
    """Random actions (``end`` included) and observations drawn from the sensor model."""
    actions = rng.integers(0, model.n_actions, size=fire.size)
    return actions, sample_observation_rows(fire, actions, rng.random(fire.size))


def adversarial(t, rng, model, fire):
    """Room 0 is scouted for ever: 500 steps of `video` (the other values underflow to exactly 0), then
    500 steps of the contradicting `none`, and a random quarter of the agents see `unknown` throughout."""
    observations = np.where(rng.random(fire.size) < 0.25, UNKNOWN, VIDEO if t < 500 else NONE)
    return np.ones(fire.size, dtype=np.int64), observations


@pytest.mark.parametrize("choose", [sampled, adversarial])
@pytest.mark.parametrize("n_rooms", [1, 2])
def test_a_million_updates_never_give_nan(n_rooms, choose):
    beliefs = million_updates(n_rooms, choose)
    assert np.all(np.isfinite(beliefs)) and np.all(beliefs >= 0)
    assert np.max(np.abs(beliefs.sum(axis=1) - 1.0)) <= 1e-12


def test_the_reference_filter_over_ten_thousand_adversarial_steps():
    model, belief = FireSearch(2), FireSearch(2).initial_belief()
    for t in range(10_000):
        belief = model.belief_update(belief, 1 + t % 2, (VIDEO, NONE, THERMAL, UNKNOWN)[(t // 7) % 4])
    assert np.all(np.isfinite(belief)) and abs(belief.sum() - 1.0) <= 1e-12


TINY = st.sampled_from([0.0, 5e-324, 1e-320, 1e-310, 1e-300, 1e-200, 1e-20, 0.5, 1.0])


@settings(max_examples=150, deadline=None)
@given(
    likelihood=st.lists(TINY, min_size=3, max_size=3),
    weights=st.lists(TINY, min_size=3, max_size=3).filter(lambda w: sum(w) > 0),
    drift=st.booleans(),
)
def test_observations_of_tiny_probability_give_a_belief_or_a_clear_error(likelihood, weights, drift):
    """A POMDP observation o whose probability is tiny (down to subnormal) in every state: the filter
    returns a valid belief or raises ValueError for an observation of probability 0 (A-023); never NaN."""
    O = np.array([[[p, 1.0 - p] for p in likelihood]])
    T = np.full((1, 3, 3), 1 / 3) if drift else np.eye(3)[None]
    model = pomdp.POMDP(("a", "b", "c"), ("x",), ("o", "p"), T, O, None, 0.9)
    belief = np.array(weights) / sum(weights)
    try:
        posterior = pomdp.belief_update(belief, 0, 0, model)
    except ValueError as exc:
        assert "observation=0: has probability 0" in str(exc)
        assert not np.any(O[0, :, 0] * (belief @ T[0]))  # it underflowed to exactly 0 in float64
    else:
        assert np.all(np.isfinite(posterior)) and np.all(posterior >= 0)
        assert abs(posterior.sum() - 1.0) <= 1e-12
        pomdp.predict(posterior, 0, model)  # and it is a belief the filter accepts again


def test_subnormal_evidence_keeps_the_posterior_exact():
    p, q = 1e-320, 1.7e-320
    model = pomdp.POMDP(
        ("a", "b"), ("x",), ("o", "p"), np.eye(2)[None], [[[p, 1 - p], [q, 1 - q]]], None, 0.9
    )
    np.testing.assert_allclose(
        pomdp.belief_update([0.5, 0.5], 0, 0, model), [p / (p + q), q / (p + q)], rtol=1e-9
    )


class DropsOut:
    """BM, except that agent j of each sub-environment drops out (plays `end`) at its step ``leave[j]``."""

    def __init__(self, leave):
        self.leave, self.steps = leave, {}

    def act(self, model, location, belief, agent, n_agents):
        key = (id(model), agent)
        self.steps[key] = self.steps.get(key, 0) + 1
        if self.steps[key] == self.leave[agent]:
            return END
        return model.greedy_action(belief, location, agent, n_agents)


@settings(max_examples=30, deadline=None)
@given(
    layout=st.sampled_from([(10, 3), (18, 5), (25, 8)]),
    leave=st.lists(st.integers(1, 8), min_size=3, max_size=3),
    consensus=st.sampled_from(["nb", "average", "none"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_missions_survive_agents_that_drop_out(layout, leave, consensus, seed):
    rooms, agents = layout
    record = run_mission(
        rooms, agents, [DropsOut(leave)], rng=np.random.default_rng(seed), consensus=consensus
    )
    # eq. (12), equation reading, l = 2: in every layout here some sub-environment is below 2 agents once
    # two of j = 0, 1, 2 have dropped out, and everyone ends at the next step.
    assert 1 <= record.iterations <= sorted(leave)[1] + 1
    for step in record.trace:
        for belief in step.beliefs:
            assert np.all(np.isfinite(belief)) and abs(sum(belief) - 1.0) <= 1e-9
