"""Conformance vectors and harness: the schema, identical regeneration, refimpl through the harness,
broken adapters caught by named cases, skip / xfail / acceptable, reports and the CLI subcommands."""

import argparse
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import broken_adapters
import jsonschema
import numpy as np
import pytest

from refimpl.conformance.adapter import (
    Adapter,
    ReferenceAdapter,
    load_adapter,
    network_from_json,
    team_member,
)
from refimpl.conformance.cases import FILES, FLAGS, Cases, Invalid, Raises, Valid
from refimpl.conformance.commands import register
from refimpl.conformance.generate import build_files, write_vectors
from refimpl.conformance.harness import read_patterns, run_case, run_cases, selected
from refimpl.conformance.judging import compare
from refimpl.conformance.reproduction import failure_text, reproduction
from refimpl.conformance.vectors import (
    SCHEMA_FILE,
    VECTORS_DIR,
    dumps,
    load_case,
    load_file,
    load_vectors,
    vector_paths,
)

CASES = load_vectors()
BY_ID = {case.id: case for case in CASES}
TESTS = Path(__file__).resolve().parent
SCHEMA = json.loads((VECTORS_DIR / SCHEMA_FILE).read_text(encoding="utf-8"))
DOCUMENTS = {path.name: json.loads(path.read_text(encoding="utf-8")) for path in vector_paths()}


# --- the files ------------------------------------------------------------------------------------------


def test_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_every_vector_file_validates_against_the_schema(name):
    jsonschema.Draft202012Validator(SCHEMA).validate(DOCUMENTS[name])


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda case: case.pop("output"), "output"),
        (lambda case: case.update(verdict="maybe"), "maybe"),
        (lambda case: case.update(error={"type": "ValueError", "argument": "r", "match": ""}), "should not"),
        (lambda case: case.update(id="No Spaces"), "No Spaces"),
    ],
)
def test_the_schema_rejects_broken_cases(change, match):
    document = json.loads(json.dumps(DOCUMENTS["distribution.json"]))
    change(document["cases"][0])  # a valid case
    with pytest.raises(jsonschema.ValidationError, match=match):
        jsonschema.Draft202012Validator(SCHEMA).validate(document)


def test_regenerating_gives_identical_bytes(tmp_path):
    shipped = {path.name: path.read_bytes() for path in VECTORS_DIR.glob("*.json")}
    written = write_vectors(tmp_path / "out")
    assert {path.name: path.read_bytes() for path in written} == shipped
    assert build_files() == {name: data.decode("utf-8") for name, data in shipped.items()}


@pytest.mark.parametrize("path", vector_paths(), ids=lambda path: path.name)
def test_floats_round_trip_exactly(path):
    text = path.read_text(encoding="utf-8")
    assert dumps(json.loads(text)) == text


def test_case_ids_are_unique_across_files():
    assert len(BY_ID) == len(CASES)


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_header_defines_exactly_the_flags_and_functions_its_cases_use(name):
    document = DOCUMENTS[name]
    cases = document["cases"]
    assert set(document["flags"]) == {flag for case in cases for flag in case["flags"]}
    assert set(document["functions"]) == {case["function"] for case in cases}
    for flag, definition in document["flags"].items():
        assert definition == {"description": FLAGS[flag][0], "ambiguities": list(FLAGS[flag][1])}
    assert document["spec"]["paper"].startswith("Extending Decision-Making Policies")
    assert document["tolerances"]["rtol"] > 0 and document["generator"]["version"] >= 1


def test_the_adapter_protocol_mirrors_the_vector_functions():
    functions = {name for document in DOCUMENTS.values() for name in document["functions"]}
    protocol = {name for name in vars(Adapter) if not name.startswith("_")}
    reference = {name for name in vars(ReferenceAdapter) if not name.startswith("_")}
    assert functions == protocol == reference
    assert {spec.name + ".json" for spec in FILES} == set(DOCUMENTS)


@pytest.mark.parametrize("reading", ["equation", "example", "half"])
def test_each_reading_of_eq12_is_flagged_in_completion_and_missions(reading):
    flagged = [case for case in CASES if f"eq12-{reading}" in case.flags]
    assert {case.function for case in flagged} >= {"mission_complete", "replay_mission"}
    assert all(case.inputs["reading"] == reading for case in flagged)


def test_the_readings_give_different_missions():
    traces = [
        BY_ID[f"replay_mission/bm-7x7-l3-{r}"].expected["output"] for r in ("equation", "example", "half")
    ]
    assert len({json.dumps(trace) for trace in traces}) == 3


def test_missions_hold_their_realised_observations_as_inputs():
    for case in (c for c in CASES if c.function == "replay_mission" and c.verdict == "valid"):
        trace, table = case.expected["output"]["trace"], case.inputs["observations"]
        assert len(trace) == case.expected["output"]["iterations"] <= len(table)
        read = [step["observations"] for step in trace]
        # every observation the trace reports is the table's; an entry no agent reads may hold anything
        given = [
            [o if seen != -1 else -1 for o, seen in zip(row, step, strict=True)]
            for row, step in zip(table, read, strict=False)
        ]
        assert read == given


# --- values worked out by hand -----------------------------------------------------------------------

HAND = [
    ("distribution_matrix/round-robin-7-over-3", [[1, 0, 0], [0, 1, 0], [0, 0, 1]] * 2 + [[1, 0, 0]]),
    ("partition_states/25-rooms", [list(range(10)), list(range(10, 20)), list(range(20, 25))]),
    ("num_subenvironments/18-rooms", 2),
    ("agent_counts/25x8", [3, 3, 2]),
    ("counts_from_matrix/ended-rows", [2, 1]),
    ("asrp_action/first-e-outputs-only", 1),
    ("belief_update/listen-normalised", [0.85, 0.15]),
    ("firesearch_reward/u-leads-agent-0", [-500.0, 80.0, 50.0, 40.0, 30.0]),
    ("firesearch_reward/sure", [200.0, 120.0, -400.0, -100.0]),
    ("firesearch_input_vector/padded-home", [0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.25, 0.25, 0.0, 0.0]),
    ("mission_complete/18x5-one-end-in-w1-equation", True),
    ("mission_complete/18x5-one-end-in-w1-example", False),
    ("mission_complete/7x2-l3-two-ends-in-w1-half", True),
    ("mission_complete/starts-below-l-equation", True),
    ("novelty_biased_consensus/all-on-one", [0.35, 0.45, 0.2]),
]


@pytest.mark.parametrize(("case_id", "value"), HAND, ids=[case_id for case_id, _ in HAND])
def test_vector_values_agree_with_hand_calculations(case_id, value):
    case = BY_ID[case_id]
    assert compare(value, case.expected["output"], 1e-12, 1e-12) is None


def test_forward_vector_agrees_with_a_loop_by_hand():
    case = BY_ID["qnetwork_forward/one-hidden-relu"]
    (first, second), x = case.inputs["layers"], case.inputs["x"]
    hidden = [max(0.0, sum(x[i] * first["W"][i][j] for i in range(3)) + first["b"][j]) for j in range(4)]
    q = [sum(hidden[i] * second["W"][i][j] for i in range(4)) + second["b"][j] for j in range(2)]
    assert case.expected["output"] == q  # weights k/8: exact


def test_average_consensus_vector_keeps_the_means():
    case = BY_ID["average_consensus/complete-graph"]
    out = case.expected["output"]
    assert out["converged"] and out["iterations"] > 1
    assert np.allclose(np.mean(out["beliefs"], axis=0), np.mean(case.inputs["beliefs"], axis=0), atol=1e-15)


# --- refimpl through the harness ---------------------------------------------------------------------


def test_the_reference_passes_every_case_with_strict_messages():
    report = run_cases(ReferenceAdapter(), CASES, strict_messages=True)
    assert report.summary == {"pass": len(CASES), "fail": 0, "skip": 0, "xfail": 0, "xpass": 0}
    assert all(result.message == "" for result in report.results)


BROKEN = [
    (broken_adapters.RoundRobinOffByOne, "distribution_matrix/round-robin-7-over-3", "Eq. (9), §III-B"),
    (broken_adapters.AsrpOverEPlusOne, "asrp_action/first-e-outputs-only", "Eqs. (6)–(7), §III-A"),
    (broken_adapters.UnnormalisedBeliefUpdate, "belief_update/listen-normalised", "§II-A (Bayes filter)"),
]


@pytest.mark.parametrize(("adapter", "case_id", "equation"), BROKEN, ids=[b[0].__name__ for b in BROKEN])
def test_each_broken_adapter_is_caught_by_its_named_case(adapter, case_id, equation):
    report = run_cases(adapter(), CASES)
    failed = {result.case.id: result for result in report.results if result.status == "fail"}
    assert case_id in failed and not report.ok
    assert {result.case.function for result in failed.values()} == {BY_ID[case_id].function}
    text = failure_text(failed[case_id], f"broken_adapters:{adapter.__name__}")
    assert text.startswith(f"FAIL {case_id} [{equation}]")
    assert "output" in text and "reproduce: python -c '" in text


def _run_shell_python(command, adapter_dir):
    argv = shlex.split(command)
    assert argv[:2] == ["python", "-c"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(adapter_dir), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, "-c", argv[2]], capture_output=True, text=True, env=env, check=True
    )


def test_a_reproduction_is_a_runnable_command():
    case = BY_ID["distribution_matrix/round-robin-7-over-3"]
    command = reproduction(case, "broken_adapters:RoundRobinOffByOne")
    assert "distribution_matrix(r=7, eta=3)" in command
    printed = _run_shell_python(command, TESTS).stdout
    assert printed.startswith("[[1 0 0]\n [0 1 0]\n [0 0 1]\n [0 1 0]")  # the off-by-one matrix


def test_a_long_reproduction_loads_the_case_from_its_file():
    case = BY_ID["replay_mission/qnet-5x4-nb"]
    command = reproduction(case, "refimpl.conformance.adapter:ReferenceAdapter")
    assert 'load_case("missions.json", "replay_mission/qnet-5x4-nb")' in command
    printed = _run_shell_python(command, TESTS).stdout
    assert printed.startswith("{'claimed_room': ")


def test_a_reproduction_names_a_non_default_vector_directory():
    case = BY_ID["replay_mission/qnet-5x4-nb"]
    assert 'directory="/elsewhere"' in reproduction(case, "m:f", "/elsewhere")


# --- skip, xfail, acceptable ---------------------------------------------------------------------------


def test_missing_methods_skip_their_cases():
    report = run_cases(broken_adapters.OnlyEtaAdapter(), CASES)
    own = sum(case.function == "num_subenvironments" for case in CASES)
    assert report.summary["pass"] == own and report.summary["skip"] == len(CASES) - own
    skipped = next(result for result in report.results if result.status == "skip")
    assert skipped.message.startswith("the adapter has no method")


def test_not_implemented_error_skips_one_case():
    report = run_cases(
        broken_adapters.EquationReadingOnly(), [c for c in CASES if c.function == "mission_complete"]
    )
    for result in report.results:
        expected = "pass" if result.case.inputs["reading"] == "equation" else "skip"
        assert result.status == expected, result.case.id
    assert any(result.message.startswith("NotImplementedError") for result in report.results)


def test_acceptable_alternatives_pass_and_say_so():
    cases = [c for c in CASES if c.function == "asrp_action"]
    report = run_cases(broken_adapters.OtherTieBreak(), cases)
    assert report.ok and report.summary["pass"] == len(cases)
    notes = {result.case.id: result.message for result in report.results if result.message}
    assert notes == {
        "asrp_action/tie": "matched acceptable alternative 0",
        "asrp_action/e-equals-delta-a": "matched acceptable alternative 0",
    }


def test_xfail_patterns_turn_failures_into_xfail_and_passes_into_xpass():
    cases = [c for c in CASES if c.function == "distribution_matrix"]
    report = run_cases(broken_adapters.RoundRobinOffByOne(), cases, xfail=["distribution_matrix/*"])
    assert report.ok
    statuses = {result.case.id: result.status for result in report.results}
    assert statuses["distribution_matrix/round-robin-7-over-3"] == "xfail"
    assert statuses["distribution_matrix/fewer-agents"] == "xpass"


def test_skip_patterns_select_by_id_and_by_flag():
    report = run_cases(ReferenceAdapter(), CASES, skip=["flag:eq12-half", "qnetwork_forward/*"])
    skipped = {result.case.id for result in report.results if result.status == "skip"}
    expected = {c.id for c in CASES if "eq12-half" in c.flags or c.function == "qnetwork_forward"}
    assert skipped == expected and report.summary["pass"] == len(CASES) - len(expected)


def test_read_patterns_ignores_comments_and_blank_lines(tmp_path):
    path = tmp_path / "skip.txt"
    path.write_text(
        "# readings we do not claim\nflag:eq12-half\n\n  replay_mission/*  # later\n", encoding="utf-8"
    )
    patterns = read_patterns(path)
    assert patterns == ("flag:eq12-half", "replay_mission/*")
    assert selected(BY_ID["replay_mission/bm-4x2-nb"], patterns)
    assert not selected(BY_ID["asrp_action/tie"], patterns)
    assert read_patterns(None) == ()


# --- the CLI subcommands -------------------------------------------------------------------------------


def _parse(argv):
    parser = argparse.ArgumentParser(prog="refimpl")
    register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_cli_conformance_passes_the_reference_and_writes_a_report(tmp_path, capsys):
    out = tmp_path / "report.json"
    adapter = "refimpl.conformance.adapter:ReferenceAdapter"
    args = _parse(["conformance", "--adapter", adapter, "--strict-messages", "--report", str(out)])
    assert args.handler(args) == 0
    assert capsys.readouterr().out == f"conformance: {len(CASES)} pass, 0 fail, 0 skip, 0 xfail, 0 xpass\n"
    report = json.loads(out.read_text(encoding="utf-8"))
    assert report["schema"] == "refimpl-conformance-report/2" and report["adapter"] == adapter
    assert report["partial"] is False and report["outcome"] == "passed" and report["reason"] == ""
    assert report["total"] == len(CASES) and report["unmatched_methods"] == []
    assert [entry["id"] for entry in report["cases"]] == [case.id for case in CASES]
    assert set(report["cases"][0]) == {
        "file",
        "id",
        "function",
        "equation",
        "flags",
        "verdict",
        "status",
        "message",
    }


def test_cli_conformance_prints_failures_and_exits_1(capsys):
    args = _parse(["conformance", "--adapter", "broken_adapters:make_round_robin_off_by_one"])
    assert args.handler(args) == 1
    out = capsys.readouterr().out
    assert "FAIL distribution_matrix/round-robin-7-over-3 [Eq. (9), §III-B] (distribution.json)" in out
    assert "reproduce: python -c 'from refimpl.conformance.adapter import load_adapter" in out
    assert out.splitlines()[-1].startswith("conformance: ") and " 0 skip" in out


def test_cli_conformance_reads_skip_and_xfail_files(tmp_path, capsys):
    (tmp_path / "skip.txt").write_text("replay_mission/*\n", encoding="utf-8")
    (tmp_path / "xfail.txt").write_text("distribution_matrix/*\n", encoding="utf-8")
    argv = ["conformance", "--adapter", "broken_adapters:RoundRobinOffByOne"]
    args = _parse([*argv, "--skip", str(tmp_path / "skip.txt"), "--xfail", str(tmp_path / "xfail.txt")])
    assert args.handler(args) == 0
    out = capsys.readouterr().out
    missions = sum(case.function == "replay_mission" for case in CASES)
    assert f"skip {missions}: listed in the skip patterns" in out and " 0 fail" in out


def test_cli_conformance_uses_another_vector_directory(tmp_path, capsys):
    (tmp_path / "qnet.json").write_bytes((VECTORS_DIR / "qnet.json").read_bytes())
    args = _parse(["conformance", "--adapter", "broken_adapters:OnlyEtaAdapter", "--vectors", str(tmp_path)])
    assert args.handler(args) == 2  # nothing of these vectors ran
    out = capsys.readouterr().out
    qnet = sum(case.function == "qnetwork_forward" for case in CASES)
    assert f"skip {qnet}: the adapter has no method 'qnetwork_forward'" in out
    args = _parse(
        [
            "conformance",
            "--adapter",
            "refimpl.conformance.adapter:ReferenceAdapter",
            "--vectors",
            str(tmp_path),
        ]
    )
    assert args.handler(args) == 0
    assert f"conformance: {qnet} pass" in capsys.readouterr().out


def test_cli_vectors_generate_writes_the_shipped_bytes(tmp_path, capsys):
    args = _parse(["vectors", "generate", str(tmp_path / "v")])
    assert args.handler(args) == 0
    assert capsys.readouterr().out == f"wrote {len(FILES) + 1} files to {tmp_path / 'v'}\n"
    for path in (tmp_path / "v").iterdir():
        assert path.read_bytes() == (VECTORS_DIR / path.name).read_bytes()


# --- invalid input -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "exc", "match"),
    [
        (3, TypeError, r'adapter=3: must be a string "module:factory"'),
        ("no-colon", ValueError, r"adapter='no-colon': must have the form"),
        ("module:", ValueError, "must have the form"),
        ("no_such_module_h5:make", ValueError, "cannot import module 'no_such_module_h5'"),
        ("broken_adapters:Missing", ValueError, "has no attribute 'Missing'"),
        ("refimpl.conformance.results:REPORT_SCHEMA", TypeError, "must be callable"),
    ],
)
def test_load_adapter_rejects_bad_specs(spec, exc, match):
    with pytest.raises(exc, match=match):
        load_adapter(spec)


def test_load_adapter_follows_a_dotted_attribute():
    assert isinstance(load_adapter("refimpl.conformance:adapter.ReferenceAdapter"), ReferenceAdapter)


def test_read_patterns_rejects_bad_paths(tmp_path):
    with pytest.raises(TypeError, match=r"path=3: must be a str, a pathlib.Path or None"):
        read_patterns(3)
    with pytest.raises(FileNotFoundError):
        read_patterns(tmp_path / "missing.txt")


def test_loading_rejects_what_is_not_a_vector_file(tmp_path):
    (tmp_path / "other.json").write_text('{"schema": "something else"}', encoding="utf-8")
    with pytest.raises(ValueError, match="is not a vector file: its 'schema' must be"):
        load_file(tmp_path / "other.json")
    with pytest.raises(ValueError, match=r"directory=.*must be an existing directory"):
        vector_paths(tmp_path / "missing")
    with pytest.raises(
        ValueError, match=r"case_id='asrp_action/nope': is not a case of subenvironments.json"
    ):
        load_case("subenvironments.json", "asrp_action/nope")
    assert load_case("subenvironments.json", "asrp_action/tie") == BY_ID["asrp_action/tie"]


def test_write_vectors_rejects_bad_directories(tmp_path):
    with pytest.raises(TypeError, match=r"directory=3: must be a str or pathlib.Path"):
        write_vectors(3)
    (tmp_path / "file").write_text("", encoding="utf-8")
    with pytest.raises(ValueError, match="is a file or a link, not a folder for the vectors"):
        write_vectors(tmp_path / "file")
    (tmp_path / "link").symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    with pytest.raises(ValueError, match="is a file or a link, not a folder for the vectors"):
        write_vectors(tmp_path / "link")
    with pytest.raises(TypeError, match="force=1: must be True or False"):
        write_vectors(tmp_path / "new", force=1)


def test_dumps_refuses_non_finite_numbers():
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        dumps([float("nan")])


@pytest.mark.parametrize(
    ("member", "exc", "match"),
    [
        ({"rule": "random"}, ValueError, r"team\[0\]=\{'rule': 'random'\}: must be"),
        ("greedy", ValueError, r"team\[0\]='greedy'"),
        ({"rule": "qnetwork", "layers": "none"}, TypeError, "layers='none': must be a list"),
        ({"rule": "qnetwork", "layers": [{"W": [[1.0]]}]}, TypeError, r"layers\[0\]=.*exactly the keys"),
    ],
)
def test_team_members_are_checked(member, exc, match):
    with pytest.raises(exc, match=match):
        team_member(member, 0)


def test_network_from_json_builds_the_network():
    network = network_from_json([{"W": [[1.0, -1.0]], "b": [0.5, 0.0]}])
    assert network.forward(np.array([2.0])).tolist() == [2.5, -2.0]


def test_declaring_a_case_checks_flags_and_declared_errors():
    cases = Cases("num_subenvironments")
    with pytest.raises(ValueError, match="flags='no-such-flag': of case num_subenvironments/x"):
        Valid("x", "", {"dim_s_env": 1, "delta_s": 1}, ("no-such-flag",)).declare(cases)
    with pytest.raises(RuntimeError, match="refimpl raised ValueError"):
        Valid("x", "", {"dim_s_env": 0, "delta_s": 1}).declare(cases)
    with pytest.raises(RuntimeError, match="refimpl returned 1"):
        Invalid(
            "x", "", Raises(ValueError, "dim_s_env", "must be >= 1"), {"dim_s_env": 1, "delta_s": 1}
        ).declare(cases)
    with pytest.raises(RuntimeError, match="does not name 'delta_s'"):
        Invalid(
            "x", "", Raises(ValueError, "delta_s", "must be >= 1"), {"dim_s_env": 0, "delta_s": 1}
        ).declare(cases)
    assert cases.built == []


class _OneActionOff(ReferenceAdapter):
    """Replays missions as refimpl does, but reports agent 1's action at step 2 one higher."""

    def replay_mission(self, **inputs):
        outcome = super().replay_mission(**inputs)
        outcome["trace"][1]["actions"][1] += 1
        return outcome


def test_a_failing_mission_names_the_first_step_and_agent_that_depart():
    case = BY_ID["replay_mission/bm-4x2-nb"]
    assert len(case.expected["output"]["trace"]) >= 2
    result = run_case(_OneActionOff(), case)
    assert result.status == "fail"
    assert result.message.startswith("step 2 (trace[1]), agent 1: expected action ")
