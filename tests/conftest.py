"""Shared test configuration: Hypothesis profiles (``HYPOTHESIS_PROFILE=ci`` is derandomised)."""

import os

from hypothesis import settings

settings.register_profile("dev", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
