"""The sensitivity study of Table I (refimpl.sensitivity, A-220–A-226)."""

import json
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from refimpl.cli import main
from refimpl.evaluation import Z_95, evaluate
from refimpl.experiments import table_rows_for
from refimpl.policy_store import load_policies
from refimpl.readings import PROFILES, READINGS
from refimpl.sensitivity import (
    Effect,
    format_study,
    iteration_gap,
    sensitivity,
    study_json,
    variants,
    write_heatmap,
)
from refimpl.sensitivity.report import signed, variant_meaning
from refimpl.sensitivity.results import paired_interval

BUILDING = ((18, 5),)  # three rows: dedicated, extended, BM
SMALL = {"seeds": (0, 1), "missions": 6, "scenarios": BUILDING}


@pytest.fixture(scope="module")
def policies():
    return load_policies()


@pytest.fixture(scope="module")
def study(policies):
    serial = ThreadPoolExecutor(1)
    return sensitivity(
        policies, readings=("reading", "alignment", "end_tour", "spread"), executor=serial, **SMALL
    )


def _pooled(policies, name, **options):
    """success and iterations of every mission of SMALL, by the reference loop, one seed after another."""
    (team, pse_rooms) = next((t, p) for n, t, p in table_rows_for(18, 5, policies) if n == name)
    results = [
        evaluate(18, 5, team, missions=SMALL["missions"], seed=seed, pse_rooms=pse_rooms, **options)
        for seed in SMALL["seeds"]
    ]
    return sum(r.successes for r in results), sum(r.iterations_mean * r.missions for r in results)


def test_variants_cover_every_non_default_value_then_the_companion():
    labels = [v.label for v in variants()]
    expected = ["paper"] + [f"{r.name}={value}" for r in READINGS for value in r.values[1:]]
    assert labels == [*expected, "companion-eval", "companion"]
    companion_eval = variants(())[1]
    assert not companion_eval.retrain and companion_eval.readings["alignment"] == "shifted"
    assert variants((), companion=True)[2].readings == PROFILES["companion"]


@pytest.mark.parametrize("variant", ["paper", "reading=half", "alignment=shifted"])
@pytest.mark.parametrize("row", ["18Lx5A", "10Lx3A extended", "BM"])
def test_each_effect_is_the_reference_evaluation_of_the_same_missions(policies, study, variant, row):
    effect = study.effect(variant, f"18L x 5A, {row}")
    readings = dict(
        variants(("reading", "alignment"))[
            [v.label for v in variants(("reading", "alignment"))].index(variant)
        ].readings
    )
    options = {k: v for k, v in readings.items() if v != PROFILES["paper"][k]}
    successes, iterations = _pooled(policies, row, **options)
    base_successes, base_iterations = _pooled(policies, row)
    n = len(SMALL["seeds"]) * SMALL["missions"]
    assert effect.status == "run" and effect.missions == n
    assert effect.success_rate == successes / n
    assert math.isclose(effect.iterations_mean, iterations / n)
    assert math.isclose(effect.d_success[0], (successes - base_successes) / n, abs_tol=1e-12)
    assert math.isclose(effect.d_iterations[0], (iterations - base_iterations) / n, abs_tol=1e-12)


def test_engines_are_named(study):
    assert study.effect("paper", "18L x 5A, BM").engine == "fast"
    assert study.effect("reading=half", "18L x 5A, BM").engine == "fast"
    run = [effect for effect in study.effects if effect.status == "run"]
    assert {effect.engine for effect in run} == {"fast", "summary"}  # the twin runs every reading
    assert study.effect("alignment=shifted", "18L x 5A, BM").engine == "fast"
    assert study.effect("spread=population", "18L x 5A, BM").engine == "summary"


def test_a_reward_reading_leaves_learned_rows_to_retrained_weights(policies, study):
    assert study.effect("end_tour=added", "18L x 5A, BM").status == "run"
    for row in ("18Lx5A", "10Lx3A extended"):
        effect = study.effect("end_tour=added", f"18L x 5A, {row}")
        assert effect.status == "needs retrained weights" and "end_tour" in effect.note
        assert math.isnan(effect.success_rate)
    given = sensitivity(
        policies, readings=("end_tour",), companion=False, trained={"end_tour=added": policies}, **SMALL
    )
    effect = given.effect("end_tour=added", "18L x 5A, 18Lx5A")
    assert effect.status == "run" and effect.d_success[0] == 0.0  # the reward does not act on fixed weights
    assert "end_tour=added" in given.trained
    # the set given was trained under end_tour=none (its manifest): the study says so
    assert "trained under end_tour=none" in effect.note and "A-241" in effect.note
    assert not given.effect("end_tour=added", "18L x 5A, BM").note
    assert not given.effect("paper", "18L x 5A, 18Lx5A").note
    report = format_study(given)
    assert "Evaluated with weights trained under other reward readings:\n- end_tour=added (" in report


def test_a_summary_reading_changes_only_the_spread(study):
    paper = study.effect("paper", "18L x 5A, BM")
    spread = study.effect("spread=population", "18L x 5A, BM")
    n = paper.missions
    assert spread.d_success == (0.0, 0.0, 0.0) and spread.d_iterations == (0.0, 0.0, 0.0)
    assert math.isclose(spread.iterations_std, paper.iterations_std * math.sqrt((n - 1) / n))


def test_a_fixed_outcome_is_reported_not_run(policies):
    fixed = sensitivity(policies, readings=("reading",), companion=False, l=3, **SMALL)
    for effect in fixed.effects:
        if effect.policy.endswith("extended"):  # N(0) = [3, 2] < 3 under the paper profile
            assert effect.status == "fixed outcome" and "A-192" in effect.note
        else:  # one environment of five agents
            assert effect.status == "run"


def test_interval_of_paired_differences():
    mean, low, high = paired_interval(np.array([1.0, 0.0, 1.0, 0.0]))
    half = Z_95 * np.std([1, 0, 1, 0], ddof=1) / 2
    assert (mean, low, high) == pytest.approx((0.5, 0.5 - half, 0.5 + half))
    assert paired_interval(np.zeros(5)) == (0.0, 0.0, 0.0)


def test_marks_only_intervals_that_exclude_zero():
    base = {"rooms": 10, "agents": 3, "policy": "BM", "variant": "x", "status": "run"}
    assert Effect(**base, d_success=(0.1, 0.01, 0.2)).success_significant
    assert not Effect(**base, d_success=(0.1, -0.01, 0.2)).success_significant
    assert Effect(**base, d_iterations=(-1.0, -2.0, -0.5)).iterations_significant
    assert not Effect(
        **base | {"status": "needs retrained weights"}, d_iterations=(1, 1, 1)
    ).iterations_significant


def test_report_tables_and_gap(study):
    text = format_study(study)
    assert "### Table I under the profiles" in text and "| 18L x 5A, BM |" in text
    assert "Not evaluated:" in text and "end_tour=added" in text
    gaps = {gap.variant: gap for gap in iteration_gap(study)}
    assert gaps["end_tour=added"].rows == 1 and gaps["alignment=shifted"].rows == 3
    bm = study.effect("alignment=shifted", "18L x 5A, BM")
    assert gaps["end_tour=added"].change == study.effect("end_tour=added", "18L x 5A, BM").d_iterations[0]
    assert gaps["alignment=shifted"].gap > 0 and bm.status == "run"
    data = json.loads(json.dumps(study_json(study)))
    assert data["missions_per_row"] == 12 and len(data["effects"]) == len(study.effects)
    assert [c["variant"] for c in data["contrasts"]] == ["paper", "companion-eval"]


def test_local_processes_give_the_same_study(policies, study):
    again = sensitivity(policies, readings=("reading", "alignment", "end_tour", "spread"), **SMALL)
    assert again == study


@pytest.mark.optional("dask")
def test_a_local_dask_cluster_gives_the_same_study(policies):
    import distributed

    kwargs = {"readings": ("reading",), "companion": False} | SMALL
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},  # no port clash beside another test's
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = sensitivity(policies, executor=client.get_executor(), **kwargs)
    assert on_dask == sensitivity(policies, executor=ThreadPoolExecutor(1), **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"seeds": (0, 0)}, r"seeds=\(0, 0\): must be one or more distinct"),
        ({"seeds": ()}, r"seeds=\(\): must be one or more distinct"),
        ({"missions": 0}, r"missions=0"),
        ({"readings": ("nope",)}, r"readings='nope': must be reading names"),
        ({"trained": {"x=y": {}}}, r"trained='x=y': must name variants"),
    ],
)
def test_bad_arguments(policies, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        sensitivity(policies, **kwargs)


def test_heatmap(study, tmp_path):
    pytest.importorskip("matplotlib")
    path = write_heatmap(study, tmp_path / "figs" / "sensitivity.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_heatmap_numbers_never_read_minus_zero_and_rows_say_what_they_are():
    assert [signed(v, 0) for v in (-0.3, 0.0, -0.0, 0.04, 2.6)] == ["-0.3", "0", "0", "0", "+3"]
    assert signed(-0.04, 1) == "-0.04" and signed(0.25, 1) == "+0.2"
    assert variant_meaning("alignment=shifted") == (
        "alignment=shifted: NB consensus: the entry an agent in room k biases (A-188)"
    )
    assert "reward" in variant_meaning("companion-eval") and "A-222" in variant_meaning("companion-eval")
    with pytest.raises(ValueError, match="label='nope=1'"):
        variant_meaning("nope=1")


def test_command_line_json(tmp_path, capsys):
    argv = ["sensitivity", "--readings", "reading", "--missions", "4", "--seeds", "0,1", "--no-companion"]
    assert main([*argv, "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["seeds"] == [0, 1] and data["variants"] == ["paper", "reading=example", "reading=half"]
    assert len(data["effects"]) == 3 * 11


def test_command_line_errors_are_one_line(capsys):
    assert main(["sensitivity", "--readings", "nope", "--missions", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "readings='nope'" in err
    with pytest.raises(SystemExit):
        main(["sensitivity", "--seeds", "a,b"])


def test_a_row_against_the_papers_counts_both_samples():
    """A-285: the difference from the paper's 100-mission row, its interval counting both samples."""
    from refimpl.sensitivity.report import paper_difference
    from refimpl.sensitivity.study import Effect

    row = Effect(10, 3, "BM", "companion", "run", missions=1000, success_rate=0.967,
                 iterations_mean=5.61, iterations_std=1.84)  # fmt: skip
    (ds, ds_low, ds_high), (di, di_low, di_high) = paper_difference(row)
    assert ds == pytest.approx(0.067) and di == pytest.approx(-1.47)
    assert (round(di_low, 2), round(di_high, 2)) == (-2.02, -0.92)  # √(2.74²/100 + 1.84²/1000) · 1.96
    half = Z_95 * math.sqrt(0.967 * 0.033 / 1000 + 0.9 * 0.1 / 100)
    assert (ds_low, ds_high) == pytest.approx((0.067 - half, 0.067 + half))
    with pytest.raises(TypeError, match="effect"):
        paper_difference(Effect(10, 3, "BM", "companion", "needs retrained weights"))
