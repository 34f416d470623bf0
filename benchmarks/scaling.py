"""Sizes shared by the benchmarks."""

SIZES = (10, 100, 1_000, 10_000, 100_000)
"""Building sizes n of the decision-time curve."""

SMOKE_LIMIT = 1_000
"""Largest n a smoke run uses."""


def agents_for(n_rooms: int) -> int:
    """Agents growing with the building: three per PSE-sized sub-environment, as in 10L×3A."""
    return 3 * -(-n_rooms // 10)
