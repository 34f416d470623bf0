"""The optional extras fail with an ImportError that names the extra."""

import importlib
import subprocess
import sys

import pytest

# --- 5. optional extras ---------------------------------------------------------------------------------


def test_import_refimpl_needs_no_optional_extra():
    code = (
        "import sys, refimpl, refimpl.plotting, refimpl.mission, refimpl.qnet\n"
        "extras = ('matplotlib', 'pettingzoo', 'gymnasium', 'tqdm', 'dask')\n"
        "print(sorted(m for m in extras if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.stdout.strip() == "[]", result.stderr


@pytest.mark.parametrize("missing", ["pettingzoo", "gymnasium"])
def test_the_parallel_env_without_its_extra_names_the_extra(monkeypatch, missing):
    monkeypatch.setitem(sys.modules, missing, None)
    monkeypatch.delitem(sys.modules, "refimpl.parallel_env", raising=False)
    with pytest.raises(
        ImportError, match=r"needs the optional 'pettingzoo' extra .*pip install 'refimpl\[pettingzoo\]'"
    ):
        importlib.import_module("refimpl.parallel_env")
