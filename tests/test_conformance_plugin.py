"""The pytest plugin (issue 10 §3): ``pytest --refimpl-adapter=module:factory`` collects one item per case,
named by the case id, with the CLI's failure text; refimpl's own adapter and the broken ones through it."""

import importlib.metadata
import json

import broken_adapters
import pytest

from refimpl.conformance.harness import run_case
from refimpl.conformance.reproduction import failure_text
from refimpl.conformance.vectors import VECTORS_DIR, load_vectors

CASES = load_vectors()
ETA_CASES = sum(case.function == "num_subenvironments" for case in CASES)
BY_ID = {case.id: case for case in CASES}
REFERENCE = "refimpl.conformance.adapter:ReferenceAdapter"
MODULE = "refimpl.conformance.pytest_plugin"
_INSTALLED = any(ep.value == MODULE for ep in importlib.metadata.entry_points(group="pytest11"))
PLUGIN = () if _INSTALLED else ("-p", MODULE)  # the entry point loads it once refimpl is installed


def _run(pytester, *args):
    return pytester.runpytest_inprocess(*PLUGIN, "-p", "no:cacheprovider", "-p", "no:randomly", *args)


def _eta(pytester):
    document = json.loads((VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8"))
    document["cases"] = [case for case in document["cases"] if case["function"] == "num_subenvironments"]
    document["functions"] = {"num_subenvironments": document["functions"]["num_subenvironments"]}
    folder = pytester.mkdir("vectors")
    (folder / "eta.json").write_text(json.dumps(document), encoding="utf-8")
    return f"--refimpl-vectors={folder}"


def test_the_entry_point_names_the_plugin_module():
    text = (VECTORS_DIR.parents[2] / "pyproject.toml").read_text(encoding="utf-8")
    assert f'[project.entry-points.pytest11]\n# named like the module, so that "-p {MODULE}"' in text
    assert f'"{MODULE}" = "{MODULE}"' in text


def test_the_reference_passes_every_case_one_item_each(pytester):
    result = _run(
        pytester, f"--refimpl-adapter={REFERENCE}", "--refimpl-strict-messages", "--refimpl-require=all"
    )
    result.assert_outcomes(passed=len(CASES))
    assert result.ret == 0
    result.stdout.fnmatch_lines([f"refimpl conformance: adapter {REFERENCE}, {len(CASES)} cases"])


def test_items_are_named_by_case_id(pytester):
    result = _run(pytester, f"--refimpl-adapter={REFERENCE}", "--collect-only", "-q")
    listed = [line for line in result.stdout.lines if line.startswith("refimpl-conformance::")]
    assert listed == [f"refimpl-conformance::{case.id}" for case in CASES]


def test_without_the_option_the_plugin_adds_nothing(pytester):
    pytester.makepyfile("def test_one():\n    pass\n")
    _run(pytester).assert_outcomes(passed=1)


BROKEN = [
    ("RoundRobinOffByOne", "distribution_matrix/round-robin-7-over-3"),
    ("AsrpOverEPlusOne", "asrp_action/first-e-outputs-only"),
    ("UnnormalisedBeliefUpdate", "belief_update/listen-normalised"),
]


@pytest.mark.parametrize(("adapter", "case_id"), BROKEN, ids=[b[0] for b in BROKEN])
def test_each_broken_adapter_fails_its_case_with_the_cli_text(pytester, adapter, case_id):
    name = f"broken_adapters:{adapter}"
    result = _run(pytester, f"--refimpl-adapter={name}", "-k", case_id.split("/")[0])
    assert result.ret == 1
    expected = failure_text(run_case(getattr(broken_adapters, adapter)(), BY_ID[case_id]), name)
    text = "\n".join(result.stdout.lines)
    assert expected in text
    result.stdout.fnmatch_lines([f"FAILED refimpl-conformance::{case_id} - *"])


def test_skip_and_xfail_files_and_the_verdict_filter(pytester):
    skip = pytester.makefile(".txt", skip="replay_mission/*\n")
    xfail = pytester.makefile(".txt", xfail="distribution_matrix/*\n")
    args = [f"--refimpl-skip={skip}", f"--refimpl-xfail={xfail}", "--refimpl-only=valid,acceptable"]
    result = _run(pytester, "--refimpl-adapter=broken_adapters:RoundRobinOffByOne", *args, "-rs")
    outcomes = result.parseoutcomes()
    assert result.ret == 0 and "failed" not in outcomes
    assert outcomes["xfailed"] >= 1 and outcomes["xpassed"] >= 1
    skipped = sum(case.verdict == "invalid" or case.function == "replay_mission" for case in CASES)
    assert outcomes["skipped"] == skipped
    result.stdout.fnmatch_lines(["*verdict invalid not selected (only valid, acceptable)*"])


def test_an_adapter_that_implements_nothing_fails_the_session(pytester):
    result = _run(pytester, "--refimpl-adapter=broken_adapters:MisspelledAdapter")
    assert result.ret == 1
    result.stdout.fnmatch_lines(
        [
            "note: the adapter's public methods agent_count (did you mean agent_counts?) match no vector *",
            f"refimpl conformance: error: nothing ran: all {len(CASES)} cases were skipped *",
        ]
    )


def test_require_fails_the_session_when_not_covered(pytester):
    result = _run(pytester, "--refimpl-adapter=broken_adapters:OnlyEtaAdapter", "--refimpl-require=all")
    assert result.ret == 1
    result.stdout.fnmatch_lines(
        ["refimpl conformance: error: required function agent_counts was not checked*"]
    )


def test_a_hanging_case_times_out(pytester):
    eta = _eta(pytester)
    result = _run(pytester, "--refimpl-adapter=broken_adapters:HangingAdapter", eta, "--refimpl-timeout=2")
    result.assert_outcomes(passed=ETA_CASES - 1, failed=1)
    result.stdout.fnmatch_lines(["*timed out after 2 s (the worker was stopped)*"])


def test_sys_exit_in_a_method_fails_only_its_case(pytester):
    result = _run(pytester, "--refimpl-adapter=broken_adapters:ExitingAdapter", _eta(pytester))
    result.assert_outcomes(passed=ETA_CASES - 1, failed=1)
    result.stdout.fnmatch_lines(["*the adapter raised SystemExit: 3, which is not an Exception*"])


def test_a_failing_factory_is_a_usage_error_in_one_line(pytester):
    result = _run(pytester, "--refimpl-adapter=broken_adapters:failing_factory")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert [line for line in result.stderr.lines if line] == [  # pytest adds a blank line
        "ERROR: refimpl conformance: the adapter factory 'broken_adapters:failing_factory' raised "
        "RuntimeError: no licence for the solver\\nsecond line"
    ]


def test_a_hostile_vector_file_is_a_usage_error_in_one_line(pytester):
    folder = pytester.mkdir("hostile")
    (folder / "x.json").write_text(
        '{"schema": "refimpl-conformance-vectors/1", "cases": NaN}', encoding="utf-8"
    )
    result = _run(pytester, f"--refimpl-adapter={REFERENCE}", f"--refimpl-vectors={folder}")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    lines = [line for line in result.stderr.lines if line]
    assert len(lines) == 1
    assert lines[0].startswith(f"ERROR: refimpl conformance: path={str(folder / 'x.json')!r}: ")


def test_an_adapter_module_in_the_current_folder_is_found(pytester):
    pytester.makepyfile(
        my_local_adapter=(
            "from refimpl.conformance.adapter import ReferenceAdapter\n\n\n"
            "class Adapter:\n"
            "    def num_subenvironments(self, dim_s_env, delta_s):\n"
            "        return ReferenceAdapter().num_subenvironments(dim_s_env, delta_s)\n"
        )
    )
    result = _run(pytester, "--refimpl-adapter=my_local_adapter:Adapter", _eta(pytester))
    result.assert_outcomes(passed=ETA_CASES)
    assert result.ret == 0


def test_the_plugin_registers_markers_by_function_verdict_and_flag(pytester):
    args = (f"--refimpl-adapter={REFERENCE}", "--strict-markers", "-p", "no:randomly")
    result = _run(pytester, *args, "-m", "refimpl_flag_eq12-half and refimpl_valid")
    half = [c for c in CASES if "eq12-half" in c.flags and c.verdict == "valid"]
    result.assert_outcomes(passed=len(half))
    result = _run(pytester, *args, "-m", "refimpl_num_subenvironments and refimpl_invalid")
    result.assert_outcomes(
        passed=sum(c.function == "num_subenvironments" and c.verdict == "invalid" for c in CASES)
    )
    listed = _run(pytester, f"--refimpl-adapter={REFERENCE}", "--markers")
    listed.stdout.fnmatch_lines(["@pytest.mark.refimpl_asrp_action: a conformance case of asrp_action*"])
