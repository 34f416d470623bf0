"""The layout of a mission, §III-A/B (refimpl.layout): eqs. (5), (8), (9) computed in one place."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from refimpl.distribution import agent_counts, counts_from_matrix, distribution_matrix
from refimpl.layout import Layout
from refimpl.subenvironments import num_subenvironments, partition_states


@given(st.integers(1, 60), st.integers(1, 12), st.integers(0, 6))
def test_layout_is_eqs_5_8_9(n_rooms, pse_rooms, extra):
    eta = num_subenvironments(n_rooms, pse_rooms)
    n_agents = eta + extra
    layout = Layout.of(n_rooms, n_agents, pse_rooms)
    assert layout.eta == eta
    assert list(layout.blocks) == partition_states(n_rooms, pse_rooms)  # eq. (5)
    D = layout.distribution_matrix()
    assert np.array_equal(D, distribution_matrix(n_agents, eta))  # eq. (9)
    assert np.array_equal(layout.initial_counts, agent_counts(n_agents, eta))  # eq. (8)
    assert np.array_equal(layout.initial_counts, counts_from_matrix(D))  # eq. (10) of D
    assert np.array_equal(layout.subenv, np.argmax(D, axis=1))  # agent i's column of D
    agents = np.arange(n_agents)
    assert np.array_equal(layout.subenv, agents % eta) and np.array_equal(layout.local, agents // eta)
    assert [m.n_rooms for m in layout.models] == [len(b) for b in layout.blocks] == layout.sizes.tolist()
    assert layout.starts.tolist() == [b.start for b in layout.blocks]
    for i in agents:
        assert layout.model_of(i) is layout.models[i % eta]
        assert layout.n_local(i) == layout.initial_counts[i % eta]


def test_true_states_put_the_fire_in_one_subenvironment():
    layout = Layout.of(25, 8, 10)
    assert layout.true_states(13) == [0, 4, 0]
    assert layout.true_states(24) == [0, 0, 5]


def test_arrays_are_read_only():
    layout = Layout.of(10, 3, 10)
    for array in (layout.initial_counts, layout.subenv, layout.local):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0


def test_a_layout_grows_with_the_agents_and_rooms_only():
    """No r × η matrix and one model per sub-environment size: 10^6 rooms, 3 · 10^5 agents, η = 10^5."""
    layout = Layout.of(1_000_001, 300_003, 10)
    arrays = (layout.initial_counts, layout.subenv, layout.local)
    assert layout.eta == 100_001 and all(a.ndim == 1 for a in arrays)
    assert sum(a.nbytes for a in arrays) == 8 * (2 * 300_003 + 100_001)
    assert len({id(model) for model in layout.models}) == 2  # Δ_S = 10 and the one-room remainder


@pytest.mark.parametrize(
    ("args", "kind", "pattern"),
    [
        ((0, 3, 10), ValueError, r"n_rooms=0: must be >= 1"),
        ((10, 2.0, 10), TypeError, r"n_agents=2.0: must be an integer"),
        ((10, 3, 0), ValueError, r"pse_rooms=0: must be >= 1"),
        ((25, 2, 10), ValueError, r"r=2: must be >= eta = 3"),
    ],
)
def test_bad_sizes_are_refused(args, kind, pattern):
    with pytest.raises(kind, match=pattern):
        Layout.of(*args)
