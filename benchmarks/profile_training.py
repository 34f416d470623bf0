"""cProfile of one training run of the PSE (10 rooms, 3 agents), twin or reference trainer, in CPU time.

python benchmarks/profile_training.py twin [transitions] [top]
python benchmarks/profile_training.py reference [transitions] [top]
"""

from __future__ import annotations

import cProfile
import pstats
import sys
import time

from refimpl.fast import train_batched
from refimpl.learning import TrainingConfig, train


def main(trainer: str, transitions: int, top: int) -> None:
    run = train_batched if trainer == "twin" else train
    config = TrainingConfig(transitions=transitions)
    started = time.process_time()
    run(config, 0)
    seconds = time.process_time() - started
    print(f"{trainer}: {transitions:,} transitions in {seconds:.3f} s of CPU time without the profiler")
    profile = cProfile.Profile(time.process_time)  # on a shared machine, wall time counts the others' jobs
    profile.runcall(run, config, 0)
    pstats.Stats(profile).strip_dirs().sort_stats("tottime").print_stats(top)
    pstats.Stats(profile).strip_dirs().sort_stats("cumulative").print_stats(top)


if __name__ == "__main__":
    arguments = sys.argv[1:] + [None] * 3
    main(arguments[0], int(arguments[1] or 20_000), int(arguments[2] or 25))
