"""cProfile of one Table I evaluation (11 rows × 100 missions), twin or reference loop.

python benchmarks/profile_table_one.py twin [top]
python benchmarks/profile_table_one.py reference [top]
"""

from __future__ import annotations

import cProfile
import pstats
import sys

from test_bench_mission import _table

from refimpl.batch import evaluate_many
from refimpl.evaluation import evaluate
from refimpl.policy_store import load_policies


def main(loop: str, top: int) -> None:
    policies = {label: stored.networks for label, stored in load_policies().items()}
    evaluate_row = evaluate_many if loop == "twin" else evaluate
    profile = cProfile.Profile()
    profile.runcall(_table, evaluate_row, policies, 100)
    pstats.Stats(profile).strip_dirs().sort_stats("tottime").print_stats(top)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 15)
