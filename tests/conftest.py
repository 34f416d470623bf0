"""Shared test configuration: Hypothesis profiles (``ci`` is derandomised and chosen when CI is set)."""

import os

from hypothesis import settings

pytest_plugins = ("pytester",)  # the conformance plugin is tested in a pytest run of its own

settings.register_profile("dev", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
