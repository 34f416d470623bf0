"""Shared test configuration: Hypothesis profiles (``ci`` is derandomised and chosen when CI is set),
and the ``optional`` marker of the tests that need an opt-in extra or the browser."""

import importlib.util
import os
import shutil

import pytest
from hypothesis import settings

pytest_plugins = ("pytester",)  # the conformance plugin is tested in a pytest run of its own

settings.register_profile("dev", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))

# What each name of ``@pytest.mark.optional(name, ...)`` needs: the modules of an opt-in extra of
# pyproject.toml, or Debian's headless Chromium for "browser" (README). ``python -m pytest -m optional``
# runs only these tests, e.g. after ``pip install -e ".[all]"`` (as .ci/run does).
OPTIONAL = {
    "pettingzoo": ("pettingzoo", "gymnasium"),
    "dask": ("distributed",),
    "docs": ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python", "griffe"),
    "browser": (),
}
HOW = {"browser": "apt-get install chromium"}


def missing(name):
    """Why the opt-in feature ``name`` cannot be tested here, or None."""
    if name not in OPTIONAL:
        raise ValueError(f"optional({name!r}): must be one of {', '.join(OPTIONAL)}")
    if name == "browser":
        return None if shutil.which("chromium") else "no chromium on PATH"
    for module in OPTIONAL[name]:
        try:
            found = importlib.util.find_spec(module) is not None
        except ModuleNotFoundError:  # a parent package is missing
            found = False
        if not found:
            return f"{module} is not installed"
    return None


def pytest_runtest_setup(item):
    for mark in item.iter_markers("optional"):
        for name in mark.args:
            reason = missing(name)
            if reason is not None:
                how = HOW.get(name, f"pip install -e '.[{name}]'")
                pytest.skip(f"the {name} feature is opt-in and {reason} ({how})")


@pytest.fixture(scope="session")
def tiny_set(tmp_path_factory):
    """(folder, training results) of a tiny trained policy set (tests/tiny_policies.py)."""
    from tiny_policies import tiny_set as make

    return make(tmp_path_factory.mktemp("policies") / "set")
