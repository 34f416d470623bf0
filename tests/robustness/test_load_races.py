"""Loads racing replacing saves (A-264): a reader that meets a swap follows it, so every load returns the
whole old or the whole new set, and none fails. ``REFIMPL_RACE_SECONDS`` sets the race's length (3 s
here; the figure of issue 21 was measured over 15 s)."""

import multiprocessing
import os
import time

import numpy as np

from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.policy_saving import save_policies
from refimpl.policy_store import load_policies
from refimpl.qnet import QNetwork

SECONDS = float(os.environ.get("REFIMPL_RACE_SECONDS", "3"))


def results(seed):
    config = TrainingConfig(n_rooms=2, n_agents=2, transitions=1, hidden=(3,))
    networks = tuple(QNetwork.init(6, 3, (3,), rng=np.random.default_rng(seed + j)) for j in range(2))
    return [TrainingResult(config, seed, networks, np.full(2, float(seed)), 1)]


def save_until(folder, deadline, count):
    while time.time() < deadline:
        save_policies(results(count.value % 2), folder, force=True)
        with count.get_lock():
            count.value += 1


def seed_of(folder):
    return {label: policy.seed for label, policy in load_policies(folder).items()}


def test_loads_racing_replacing_saves_never_fail(tmp_path):
    folder = tmp_path / "weights"
    save_policies(results(0), folder)
    count = multiprocessing.Value("i", 0)
    deadline = time.time() + SECONDS
    saver = multiprocessing.get_context("fork").Process(target=save_until, args=(folder, deadline, count))
    saver.start()
    loads, failures, seen = 0, [], set()
    try:
        while time.time() < deadline:
            try:
                seeds = seed_of(folder)
            except (OSError, ValueError) as exc:
                failures.append(f"{type(exc).__name__}: {exc}")
                continue
            loads += 1
            assert seeds in ({"2Lx2A": 0}, {"2Lx2A": 1}), seeds  # the whole old or the whole new set
            seen.add(seeds["2Lx2A"])
    finally:
        saver.join(60)
    print(f"{loads} loads, {count.value} saves, {len(failures)} failed loads in {SECONDS:g} s")
    assert saver.exitcode == 0
    assert failures == [], failures[:3]
    assert count.value > 10 and seen == {0, 1}  # the race happened, both sets were read
