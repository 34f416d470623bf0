"""A conformance run is never silently green (issue 10 §1): each situation that checked nothing, or was
cut short, exits non-zero with one line on stderr, and the report says what happened."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from refimpl.cli import main
from refimpl.conformance.vectors import VECTORS_DIR, load_vectors

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
CASES = load_vectors()
ETA = [case for case in CASES if case.function == "num_subenvironments"]
ETA_INVALID = sum(case.verdict == "invalid" for case in ETA)


def eta_vectors(folder: Path) -> Path:
    """A vector directory holding only the num_subenvironments cases (a quick run)."""
    document = json.loads((VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8"))
    document["cases"] = [case for case in document["cases"] if case["function"] == "num_subenvironments"]
    document["functions"] = {"num_subenvironments": document["functions"]["num_subenvironments"]}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "eta.json").write_text(json.dumps(document), encoding="utf-8")
    return folder


def conformance(capsys, *argv):
    """Exit status, stdout and the lines of stderr of ``refimpl conformance ARGV``."""
    code = main(["conformance", *argv])
    out, err = capsys.readouterr()
    return code, out, err.splitlines()


@pytest.fixture
def eta(tmp_path):
    return str(eta_vectors(tmp_path / "vectors"))


def _report(path):
    return json.loads(Path(path).read_text(encoding="utf-8"))


@pytest.mark.parametrize(
    ("adapter", "raised"),
    [
        ("ExitingAdapter", "the adapter raised SystemExit: 3, which is not an Exception"),
        ("InterruptingAdapter", "the adapter raised KeyboardInterrupt: pressed by the adapter, which is not"),
        ("BaseExceptionAdapter", "the adapter raised _Stop: not an Exception, which is not an Exception"),
        ("OsExitAdapter", "the adapter's process ended (exit code 7)"),
    ],
)
def test_a_method_that_raises_a_base_exception_fails_its_case_and_the_run_goes_on(
    capsys, eta, tmp_path, adapter, raised
):
    report = tmp_path / "r.json"
    code, out, err = conformance(
        capsys, "--adapter", f"broken_adapters:{adapter}", "--vectors", eta, "--report", str(report)
    )
    assert code == 1
    assert err == [
        f"refimpl: conformance failed: 1 of {len(ETA)} cases that ran failed (num_subenvironments/25-rooms)"
    ]
    assert "FAIL num_subenvironments/25-rooms" in out and raised in out
    assert f"conformance: {len(ETA) - 1} pass, 1 fail" in out  # the cases after it ran
    document = _report(report)
    assert document["outcome"] == "failed" and document["partial"] is False
    assert [c["status"] for c in document["cases"]].count("pass") == len(ETA) - 1


def test_a_directory_without_vector_files_is_an_error(capsys, tmp_path):
    (tmp_path / "empty").mkdir()
    report = tmp_path / "r.json"
    args = ["--adapter", "refimpl.conformance.adapter:ReferenceAdapter", "--vectors", str(tmp_path / "empty")]
    code, out, err = conformance(capsys, *args, "--report", str(report))
    assert code == 2 and out == ""
    assert err == [
        f"refimpl: error: directory={str(tmp_path / 'empty')!r}: holds no vector files "
        "(*.json besides schema.json)"
    ]
    document = _report(report)
    assert document["outcome"] == "error" and "holds no vector files" in document["reason"]
    assert document["cases"] == []


def test_a_skip_pattern_that_skips_everything_is_an_error(capsys, eta, tmp_path):
    (tmp_path / "skip.txt").write_text("*\n", encoding="utf-8")
    args = ["--adapter", "refimpl.conformance.adapter:ReferenceAdapter", "--vectors", eta]
    code, out, err = conformance(capsys, *args, "--skip", str(tmp_path / "skip.txt"))
    assert code == 2
    assert err == [
        f"refimpl: error: nothing ran: all {len(ETA)} cases were skipped (listed in the skip patterns)"
    ]
    assert f"skip {len(ETA)}: listed in the skip patterns" in out


def test_an_adapter_with_no_methods_is_an_error(capsys):
    code, _out, err = conformance(capsys, "--adapter", "broken_adapters:NoMethodsAdapter")
    assert code == 2 and len(err) == 1
    assert err[0].startswith(
        f"refimpl: error: nothing ran: all {len(CASES)} cases were skipped (the adapter has no"
    )


def test_a_misspelled_method_is_named(capsys, tmp_path):
    report = tmp_path / "r.json"
    code, out, err = conformance(
        capsys, "--adapter", "broken_adapters:MisspelledAdapter", "--report", str(report)
    )
    assert code == 2 and len(err) == 1
    assert err[0].startswith("refimpl: error: nothing ran:")
    assert err[0].endswith(
        "the adapter's methods agent_count (did you mean agent_counts?) match no vector function"
    )
    assert (
        "note: the adapter's public methods agent_count (did you mean agent_counts?) match no vector" in out
    )
    document = _report(report)
    assert document["outcome"] == "not-checked" and document["unmatched_methods"] == [
        "agent_count (did you mean agent_counts?)"
    ]


def test_require_all_fails_when_a_function_is_not_implemented(capsys):
    code, _out, err = conformance(capsys, "--adapter", "broken_adapters:OnlyEtaAdapter", "--require", "all")
    assert code == 2 and len(err) == 1
    assert "required function agent_counts was not checked: none of its" in err[0]


def test_require_a_function_that_is_implemented_passes(capsys):
    code, _out, err = conformance(
        capsys, "--adapter", "broken_adapters:OnlyEtaAdapter", "--require", "num_subenvironments"
    )
    assert code == 0 and err == []


def test_require_counts_not_implemented_cases_as_missing(capsys):
    adapter = "broken_adapters:EquationReadingOnly"
    code, _out, err = conformance(capsys, "--adapter", adapter, "--require", "record_end,mission_complete")
    assert code == 2 and len(err) == 1
    assert "required function mission_complete is not fully covered:" in err[0]
    assert "NotImplementedError: reading" in err[0]


def test_require_an_unknown_function_is_an_error_with_a_suggestion(capsys):
    code, _out, err = conformance(
        capsys, "--adapter", "broken_adapters:OnlyEtaAdapter", "--require", "agent_count"
    )
    assert code == 2
    assert err == [
        "refimpl: error: --require='agent_count': is not a function of the vectors, 'all' or 'shipped' "
        "(did you mean 'agent_counts'?)"
    ]


def test_a_hanging_case_times_out_and_the_run_goes_on(capsys, eta, tmp_path):
    report = tmp_path / "r.json"
    args = ["--adapter", "broken_adapters:HangingAdapter", "--vectors", eta, "--timeout", "2"]
    code, out, err = conformance(capsys, *args, "--report", str(report))
    assert code == 1 and len(err) == 1
    assert "FAIL num_subenvironments/25-rooms" in out
    assert "timed out after 2 s (the worker was stopped)" in out
    assert f"conformance: {len(ETA) - 1} pass, 1 fail" in out
    assert _report(report)["timeout"] == 2.0


@pytest.mark.parametrize(
    ("factory", "said"),
    [
        (
            "failing_factory",
            "the adapter factory 'broken_adapters:failing_factory' raised RuntimeError: "
            "no licence for the solver\\nsecond line",
        ),
        (
            "exiting_factory",
            "the adapter factory 'broken_adapters:exiting_factory' raised SystemExit: factory gave up",
        ),
        ("no_such_factory", "module 'broken_adapters' has no attribute 'no_such_factory'"),
    ],
)
def test_a_factory_that_fails_is_named_in_one_line(capsys, tmp_path, factory, said):
    report = tmp_path / "r.json"
    code, out, err = conformance(capsys, "--adapter", f"broken_adapters:{factory}", "--report", str(report))
    assert code == 2 and out == "" and len(err) == 1
    assert err[0].startswith("refimpl: error: ") and said in err[0]
    assert _report(report)["outcome"] == "error"


def test_a_module_that_cannot_be_imported_is_named(capsys):
    code, _out, err = conformance(capsys, "--adapter", "no_such_module_h10:Adapter")
    assert code == 2 and len(err) == 1
    assert "cannot import module 'no_such_module_h10'" in err[0]


def test_an_unwritable_report_is_an_error_before_the_run(capsys, tmp_path):
    code, _out, err = conformance(
        capsys, "--adapter", "broken_adapters:OnlyEtaAdapter", "--report", str(tmp_path / "no" / "r.json")
    )
    assert code == 2 and len(err) == 1 and "cannot be written" in err[0]


def _start(tmp_path, adapter, report):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)]))
    vectors = eta_vectors(tmp_path / "vectors")
    argv = ["conformance", "--adapter", adapter, "--vectors", str(vectors), "--report", str(report)]
    code = "import sys; from refimpl.cli import main; sys.exit(main(sys.argv[1:]))"
    process = subprocess.Popen(
        [sys.executable, "-c", code, *argv],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for _ in range(600):  # until the report shows a finished case
        if report.exists() and _report(report)["cases"]:
            return process
        time.sleep(0.05)
    process.kill()
    pytest.fail("the run never reported a case")


def test_an_interrupted_run_leaves_a_partial_report(tmp_path):
    report = tmp_path / "r.json"
    process = _start(tmp_path, "broken_adapters:SlowAdapter", report)
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert len(err.splitlines()) == 1 and err.startswith("refimpl: error: interrupted after ")
    document = _report(report)
    assert document["partial"] is True and document["outcome"] == "interrupted"
    assert 1 <= len(document["cases"]) < len(ETA) and document["total"] == len(ETA)


def test_a_killed_run_leaves_a_valid_report_marked_partial(tmp_path):
    report = tmp_path / "r.json"
    process = _start(tmp_path, "broken_adapters:SlowAdapter", report)
    process.kill()
    process.communicate(timeout=60)
    document = _report(report)
    assert document["partial"] is True and document["outcome"] == "running"
    assert document["summary"]["pass"] == len(document["cases"]) >= 1


def test_only_valid_runs_the_mathematics_alone(capsys, eta):
    code, out, err = conformance(capsys, "--adapter", "broken_adapters:LaxEtaAdapter", "--vectors", eta)
    assert code == 1 and "FAIL num_subenvironments/delta-zero" in out
    code, out, err = conformance(
        capsys, "--adapter", "broken_adapters:LaxEtaAdapter", "--vectors", eta, "--only", "valid"
    )
    assert code == 0 and err == []
    assert f"skip {ETA_INVALID}: verdict invalid not selected (only valid)" in out


def test_only_rejects_an_unknown_verdict(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["conformance", "--adapter", "m:f", "--only", "vaild"])
    assert exit_info.value.code == 2
    assert "'vaild': must be one of valid, invalid, acceptable" in capsys.readouterr().err


def test_failures_show_the_case_flags(capsys):
    code, out, _err = conformance(capsys, "--adapter", "broken_adapters:RoundRobinOffByOne")
    assert code == 1
    assert (
        "FAIL distribution_matrix/round-robin-7-over-3 [Eq. (9), §III-B] (distribution.json) "
        "[flags: round-robin]" in out.splitlines()
    )


def test_the_adapter_may_be_a_file_path_with_sibling_imports(capsys, tmp_path, eta):
    folder = tmp_path / "my project"
    folder.mkdir()
    (folder / "helper.py").write_text("def blocks(n, d):\n    return int(-(-n // d))\n", encoding="utf-8")
    (folder / "my_adapter.py").write_text(
        "import helper\n"
        "from refimpl.conformance.adapter import ReferenceAdapter\n\n\n"
        "class Adapter:\n"
        "    def num_subenvironments(self, dim_s_env, delta_s):\n"
        "        ReferenceAdapter().num_subenvironments(dim_s_env, delta_s)\n"
        "        return helper.blocks(dim_s_env, delta_s)\n",
        encoding="utf-8",
    )
    code, out, err = conformance(capsys, "--adapter", f"{folder / 'my_adapter.py'}:Adapter", "--vectors", eta)
    assert code == 0 and err == [] and f"conformance: {len(ETA)} pass" in out
    code, out, err = conformance(capsys, "--adapter", f"{folder / 'missing.py'}:Adapter", "--vectors", eta)
    assert code == 2 and len(err) == 1 and "no such file" in err[0]
