"""The cost of one extended mission step as the building grows: time per agent and peak memory.

    OPENBLAS_NUM_THREADS=1 python benchmarks/profile_scaling.py [1000 10000 100000 ...]

For every size n (rooms; ``agents_for(n)`` agents, three per PSE) a fresh child process runs the twin's
one-step mission of the 10Lx3A team extended by §III (``max_steps=1``, set-up included, as
``test_step_extended_twin``) a few times, and prints the median time per agent, its ratio to the first
size's, and the child's peak resident memory. Each size runs in its own process so that its peak is its
own.
"""

from __future__ import annotations

import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scaling import agents_for

ROUNDS = 5


def child(n_rooms: int) -> dict[str, float]:
    """Time ROUNDS one-step missions of ``n_rooms`` rooms (after one warm-up) in this process."""
    from refimpl.fast import run_mission_batched
    from refimpl.policies import QPolicy
    from refimpl.policy_store import load_policies

    team = [QPolicy(network, 10) for network in load_policies()["10Lx3A"].networks]
    agents = agents_for(n_rooms)
    times = []
    for k in range(ROUNDS + 1):
        started = time.perf_counter()
        (record,) = run_mission_batched(
            n_rooms, agents, team, [np.random.default_rng(k)], max_steps=1, keep_beliefs=False
        )
        times.append(time.perf_counter() - started)
        assert record.iterations == 1
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    return {"rooms": n_rooms, "agents": agents, "per_agent_s": statistics.median(times[1:]) / agents,
            "peak_mib": peak_mib}  # fmt: skip


def main(argv: list[str]) -> int:
    if argv[:1] == ["--child"]:
        print(json.dumps(child(int(argv[1]))))
        return 0
    sizes = [int(a) for a in argv] or [1_000, 10_000, 100_000]
    first = None
    print(f"{'rooms':>9} {'agents':>7} {'µs/agent':>9} {'ratio':>6} {'peak MiB':>9}")
    for n_rooms in sizes:
        done = subprocess.run(
            [sys.executable, __file__, "--child", str(n_rooms)], capture_output=True, text=True, check=True
        )
        row = json.loads(done.stdout)
        first = first or row["per_agent_s"]
        print(
            f"{row['rooms']:>9,} {row['agents']:>7,} {1e6 * row['per_agent_s']:>9.2f} "
            f"{row['per_agent_s'] / first:>6.2f} {row['peak_mib']:>9.0f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
