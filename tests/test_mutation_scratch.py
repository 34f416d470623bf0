"""mutation/mutate.py's scratch folder is configurable (issue 20 §2): ``--scratch``, then
``$REFIMPL_MUTATION_SCRATCH``, then the system's temporary folder."""

import importlib.util
import tempfile
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "mutation" / "mutate.py"


@pytest.fixture
def mutate():
    spec = importlib.util.spec_from_file_location("refimpl_mutate_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_scratch_root_is_given_then_from_the_environment_then_temporary(mutate, monkeypatch, tmp_path):
    monkeypatch.delenv("REFIMPL_MUTATION_SCRATCH", raising=False)
    assert mutate.scratch_root() == Path(tempfile.gettempdir())
    monkeypatch.setenv("REFIMPL_MUTATION_SCRATCH", str(tmp_path / "env"))
    assert mutate.scratch_root() == tmp_path / "env"
    assert mutate.scratch_root(tmp_path / "given") == tmp_path / "given"


def test_the_copy_goes_under_the_scratch_root(mutate, tmp_path):
    folder = mutate._scratch("refimpl/pomdp.py", tmp_path / "scratch")
    assert folder == tmp_path / "scratch" / "refimpl-mutation-pomdp"
    assert (folder / "refimpl" / "pomdp.py").is_file() and (folder / "mutation" / "run_vectors.py").is_file()
