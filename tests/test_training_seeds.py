"""Table I's learned rows over training seeds (A-282): the t-interval, the sets, the rows, the command."""

import json
import math

import pytest

from refimpl.cli import main
from refimpl.policy_store import SHIPPED, load_policies
from refimpl.training_seeds import (
    format_seed_study,
    policy_sets,
    seed_rows,
    t_quantile_975,
    training_interval,
)


@pytest.mark.parametrize(
    ("df", "quantile"), [(1, 12.7062), (2, 4.3027), (4, 2.7764), (9, 2.2622), (30, 2.0423)]
)
def test_t_quantile_matches_the_tables(df, quantile):
    assert t_quantile_975(df) == pytest.approx(quantile, abs=1e-4)


def test_training_interval_is_mean_plus_minus_t_s_over_root_n():
    mean, low, high = training_interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and high - mean == pytest.approx(t_quantile_975(2) / math.sqrt(3))
    assert mean - low == pytest.approx(high - mean)
    assert training_interval([0.5]) == (0.5, 0.5, 0.5)
    with pytest.raises(ValueError, match="values"):
        training_interval([])
    with pytest.raises(ValueError, match="df=0"):
        t_quantile_975(0)


def test_seed_zero_is_the_shipped_set_and_a_foreign_set_is_refused(tmp_path):
    """At the default budget seed 0 is the shipped set (same configs and seed); a set in OUT/seed-S
    trained otherwise is refused, never evaluated as seed S."""
    sets = policy_sets([0], tmp_path)
    assert list(sets) == [0] and not (tmp_path / "seed-0").exists()
    assert {p.seed for p in sets[0].values()} == {0}
    (tmp_path / "seed-1").mkdir()
    for path in SHIPPED.iterdir():  # the shipped set, seed 0, placed where seed 1 belongs
        (tmp_path / "seed-1" / path.name).write_bytes(path.read_bytes())
    with pytest.raises(ValueError, match=r"seed-1.*not trained as seed 1"):
        policy_sets([1], tmp_path)
    with pytest.raises(ValueError, match="seeds"):
        policy_sets([2, 2], tmp_path)


def test_a_missing_set_is_trained_and_every_learned_row_is_evaluated(tmp_path):
    sets = policy_sets([5], tmp_path, budget=120)
    assert load_policies(tmp_path / "seed-5")["10Lx3A"].seed == 5
    rows = seed_rows({0: load_policies(SHIPPED), 5: sets[5]}, missions=2, seeds=(0,))
    assert [r.policy for r in rows][:2] == ["10Lx3A", "18Lx5A"] and len(rows) == 7  # BM is not learned
    assert all(r.seeds == (0, 5) and r.missions == 2 and len(r.success) == 2 for r in rows)
    text = format_seed_study(rows)
    assert "2 training seeds" in text and text.count("| 18L x 5A") == 3  # two rows and the contrast


def test_cli_training_seeds_prints_the_rows(tmp_path, capsys):
    argv = ["training-seeds", "--out", str(tmp_path), "--seeds", "0", "--missions", "3", "--eval-seeds", "0"]
    assert main([*argv, "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert len(rows) == 7 and rows[0]["policy"] == "10Lx3A" and rows[0]["missions"] == 3
    with pytest.raises(SystemExit) as exit_:
        main(["training-seeds", "--out", str(tmp_path), "--seeds", "x"])
    assert exit_.value.code == 2 and "comma-separated" in capsys.readouterr().err
