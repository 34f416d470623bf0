"""Table I from the plain reference loop equals Table I from its twin (A-090)."""

import pytest

from refimpl.cli import main
from refimpl.experiments import format_table, table_one
from refimpl.policy_store import SHIPPED, load_policies


def test_table_one_is_the_same_on_both_engines():
    policies = load_policies(SHIPPED)
    fast = table_one(policies, missions=20, seed=3, engine="fast")
    reference = table_one(policies, missions=20, seed=3, engine="reference")
    assert reference == fast
    assert format_table(reference) == format_table(fast)


def test_table_one_refuses_an_unknown_engine():
    with pytest.raises(ValueError, match=r"engine='gpu': must be one of \('fast', 'reference'\)"):
        table_one(load_policies(SHIPPED), missions=1, engine="gpu")


def test_reproduce_reference_prints_the_same_table(tmp_path, capsys):
    argv = ["reproduce", "--missions", "5", "--out", str(tmp_path)]
    assert main(argv) == 0
    fast = capsys.readouterr().out.splitlines()[:-1]  # the last line is the run time
    assert main([*argv, "--reference"]) == 0
    reference = capsys.readouterr().out.splitlines()[:-1]
    assert reference == fast and "Table I" in fast[0]
