"""The language-neutral route (issue 20 §3): ``refimpl conformance --command ...`` drives an adapter in any
language over the stdio protocol; the shipped JavaScript example passes the §III cases, a copy with one
rule broken fails, and its reproduction line pipes the case's request into the command."""

import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from refimpl.cli import main
from refimpl.conformance.harness import Runner
from refimpl.conformance.stdio import Command
from refimpl.conformance.vectors import load_vectors

EXAMPLE = Path(__file__).resolve().parents[1] / "refimpl" / "conformance" / "examples" / "section3.js"
SECTION_III = (
    "num_subenvironments",
    "partition_states",
    "asrp_action",
    "agent_counts",
    "distribution_matrix",
    "counts_from_matrix",
    "record_end",
    "mission_complete",
)
CASES = load_vectors()
OURS = [case for case in CASES if case.function in SECTION_III]
NODE = shutil.which("node")
needs_node = pytest.mark.skipif(
    NODE is None, reason="node is not installed: the JavaScript example cannot run"
)
MODULE = "refimpl.conformance.pytest_plugin"


def conformance(capsys, *argv):
    code = main(["conformance", *argv])
    out, err = capsys.readouterr()
    return code, out, err.splitlines()


def test_the_example_ships_with_the_package():
    text = (EXAMPLE.parents[3] / "pyproject.toml").read_text(encoding="utf-8")
    assert '"conformance/examples/*.js"' in text and EXAMPLE.is_file()


@needs_node
def test_the_javascript_example_passes_every_section_iii_case(capsys, tmp_path):
    report = tmp_path / "r.json"
    command = f"{shlex.quote(NODE)} {shlex.quote(str(EXAMPLE))}"
    code, out, err = conformance(
        capsys, "--command", command, "--require", ",".join(SECTION_III), "--report", str(report)
    )
    assert (code, err) == (0, [])
    assert f"conformance: {len(OURS)} pass, 0 fail, {len(CASES) - len(OURS)} skip" in out
    document = json.loads(report.read_text(encoding="utf-8"))
    assert document["outcome"] == "passed" and document["adapter"] == command


@needs_node
def test_a_wrong_copy_of_the_example_fails_with_a_reproduction_that_pipes_the_request(capsys, tmp_path):
    wrong = tmp_path / "wrong.js"
    text = EXAMPLE.read_text(encoding="utf-8")
    assert "return Math.ceil(dim_s_env / delta_s);" in text
    wrong.write_text(text.replace("Math.ceil(dim_s_env / delta_s)", "Math.floor(dim_s_env / delta_s)"))
    report = tmp_path / "r.json"
    command = f"{shlex.quote(NODE)} {shlex.quote(str(wrong))}"
    code, out, err = conformance(capsys, "--command", command, "--report", str(report))
    assert code == 1 and err[0].startswith("refimpl: conformance failed: ")
    assert "FAIL num_subenvironments/25-rooms [Eq. (5), §III-A]" in out
    assert "output: expected the integer 3, got 2" in out
    line = next(line for line in out.splitlines() if line.startswith("  reproduce: "))
    reproduce = line[len("  reproduce: ") :]
    assert reproduce.startswith("printf '%s\\n' ") and reproduce.endswith(f"| {command}")
    done = subprocess.run(reproduce, shell=True, capture_output=True, text=True, check=True, timeout=60)
    hello, answer = done.stdout.splitlines()
    assert json.loads(hello)["protocol"] == "refimpl-conformance-stdio/1"
    assert json.loads(answer) == {"output": 2}
    failed = [c for c in json.loads(report.read_text(encoding="utf-8"))["cases"] if c["status"] == "fail"]
    assert failed and all(c["reproduce"].endswith(f"| {command}") for c in failed)


@needs_node
def test_the_plugin_runs_the_example_too(pytester):
    import importlib.metadata

    installed = any(ep.value == MODULE for ep in importlib.metadata.entry_points(group="pytest11"))
    plugin = () if installed else ("-p", MODULE)
    result = pytester.runpytest_inprocess(
        *plugin,
        "-p",
        "no:cacheprovider",
        f"--refimpl-command={NODE} {EXAMPLE}",
        "--refimpl-require=" + ",".join(SECTION_III),
        "-m",
        "refimpl_asrp_action or refimpl_num_subenvironments or refimpl_partition_states or "
        "refimpl_agent_counts or refimpl_distribution_matrix or refimpl_counts_from_matrix or "
        "refimpl_record_end or refimpl_mission_complete",
    )
    result.assert_outcomes(passed=len(OURS))
    assert result.ret == 0


def _python_command(tmp_path, body):
    path = tmp_path / "adapter.py"
    hello = '{"protocol": "refimpl-conformance-stdio/1", "functions": ["num_subenvironments"]}'
    path.write_text(f"import json, sys\nprint({hello!r}, flush=True)\n{body}", encoding="utf-8")
    return Command((sys.executable, str(path)), f"python {path}")


@pytest.mark.parametrize(
    ("answer", "message"),
    [
        ('{"output": 3, "output": 3}', "the key 'output' occurs twice"),
        ('{"output": 3, "extra": 1}', "exactly one of output, error, skip"),
        ('{"error": {"type": "ValueError"}}', "error must be an object with type and message"),
        ("not json", "is not one JSON value"),
        ('{"skip": 3}', "skip must be a string"),
    ],
)
def test_answers_outside_the_protocol_fail_the_case(tmp_path, answer, message):
    command = _python_command(tmp_path, f"for line in sys.stdin:\n    print({answer!r}, flush=True)\n")
    case = next(case for case in CASES if case.id == "num_subenvironments/25-rooms")
    with Runner(command, timeout=20) as runner:
        result = runner.run(case)
    assert result.status == "fail" and message in result.message


def test_an_error_answer_is_judged_like_a_raised_exception(tmp_path):
    body = (
        "for line in sys.stdin:\n"
        "    inputs = json.loads(line)['inputs']\n"
        "    if inputs['delta_s'] == 0:\n"
        "        error = {'type': 'ValueError', 'message': 'delta_s=0: no'}\n"
        "        print(json.dumps({'error': error}), flush=True)\n"
        "    else:\n"
        "        print(json.dumps({'skip': 'not this one'}), flush=True)\n"
    )
    command = _python_command(tmp_path, body)
    by_id = {case.id: case for case in CASES}
    with Runner(command, timeout=20) as runner:
        assert runner.run(by_id["num_subenvironments/delta-zero"]).status == "pass"
        skipped = runner.run(by_id["num_subenvironments/25-rooms"])
        missing = runner.run(by_id["agent_counts/10x3"])
    assert (skipped.status, skipped.message) == ("skip", "not this one")
    assert missing.status == "skip" and "has no method 'agent_counts'" in missing.message


def test_a_replay_that_raises_mid_way_reports_its_last_agreeing_step(capsys, tmp_path):
    case = next(c for c in CASES if c.function == "replay_mission" and c.verdict == "valid")
    (tmp_path / "skip.txt").write_text("\n".join(c.id for c in CASES if c.id != case.id) + "\n")
    report = tmp_path / "r.json"
    args = ["--adapter", "broken_adapters:RaisesMidReplay", "--skip", str(tmp_path / "skip.txt")]
    code, out, _err = conformance(capsys, *args, "--report", str(report))
    assert code == 1
    wanted = "the first 2 steps agree (last agreeing step 2); expected an output, the adapter raised "
    assert wanted + "_ReplayFailedError: lost the table at step 3" in out
    (entry,) = [c for c in json.loads(report.read_text(encoding="utf-8"))["cases"] if c["status"] == "fail"]
    assert entry["message"].startswith(wanted) and entry["reproduce"].startswith("python -c ")
