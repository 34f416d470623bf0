"""A tiny trained policy set shared by the tests of the policy store, the CLI and the experiments."""

from concurrent.futures import ThreadPoolExecutor

from refimpl.experiments import train_scenarios
from refimpl.policy_saving import save_policies

TINY = {"hidden": (8,), "batch_size": 8, "memory_size": 100}


def tiny_set(folder):
    """Train every scenario of Table I on a 300-transition budget and save the set into ``folder``."""
    with ThreadPoolExecutor(2) as pool:
        results = train_scenarios(300, 0, executor=pool, **TINY)
    save_policies(results, folder)
    return folder, results
