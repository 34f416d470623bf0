"""cProfile of one Table I evaluation (11 rows × 100 missions), twin or reference loop.

python benchmarks/profile_table_one.py twin [top]
python benchmarks/profile_table_one.py reference [top]
"""

from __future__ import annotations

import cProfile
import pstats
import sys

from refimpl.experiments import table_one
from refimpl.policy_store import load_policies


def main(loop: str, top: int) -> None:
    policies = load_policies()
    engine = {"twin": "fast", "reference": "reference"}[loop]
    profile = cProfile.Profile()
    profile.runcall(table_one, policies, missions=100, engine=engine)
    pstats.Stats(profile).strip_dirs().sort_stats("tottime").print_stats(top)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 15)
