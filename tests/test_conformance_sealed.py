"""The harness cannot be made green while wrong (issue 20 §1): each probe fails its run with a non-zero
exit status and one line saying why, in the CLI and in the pytest plugin."""

import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest

from refimpl.cli import main
from refimpl.conformance.vectors import VECTORS_DIR, load_vectors

CASES = load_vectors()
ETA = [case for case in CASES if case.function == "num_subenvironments"]
REFERENCE = "refimpl.conformance.adapter:ReferenceAdapter"


def conformance(capsys, *argv):
    """Exit status, stdout and the lines of stderr of ``refimpl conformance ARGV``."""
    code = main(["conformance", *argv])
    out, err = capsys.readouterr()
    return code, out, err.splitlines()


def eta_document():
    document = json.loads((VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8"))
    document["cases"] = [case for case in document["cases"] if case["function"] == "num_subenvironments"]
    document["functions"] = {"num_subenvironments": document["functions"]["num_subenvironments"]}
    return document


@pytest.fixture
def eta(tmp_path):
    folder = tmp_path / "vectors"
    folder.mkdir()
    (folder / "eta.json").write_text(json.dumps(eta_document()), encoding="utf-8")
    return str(folder)


def _one_error(err, *fragments):
    assert len(err) == 1, err
    assert err[0].startswith("refimpl: "), err
    for fragment in fragments:
        assert fragment in err[0], (fragment, err[0])


# --- xfail verifies nothing ----------------------------------------------------------------------------


@pytest.mark.parametrize("require", [(), ("--require", "all")])
def test_xfail_everything_with_a_wrong_adapter_is_not_green(capsys, tmp_path, require):
    (tmp_path / "xfail.txt").write_text("*\n", encoding="utf-8")
    report = tmp_path / "r.json"
    args = ["--adapter", "broken_adapters:WrongEverywhere", "--xfail", str(tmp_path / "xfail.txt")]
    code, out, err = conformance(capsys, *args, *require, "--report", str(report))
    assert code == 2
    assert f"0 pass, 0 fail, 0 skip, {len(CASES)} xfail" in out
    _one_error(err, "nothing was verified", "an xfail verifies nothing")
    assert json.loads(report.read_text(encoding="utf-8"))["outcome"] == "not-checked"


def test_xfail_leaves_a_required_function_uncovered(capsys, eta, tmp_path):
    (tmp_path / "xfail.txt").write_text("num_subenvironments/25-rooms\n", encoding="utf-8")
    args = [
        "--adapter",
        "broken_adapters:WrongAt25",
        "--vectors",
        eta,
        "--xfail",
        str(tmp_path / "xfail.txt"),
    ]
    assert conformance(capsys, *args)[0] == 0  # the other cases were verified
    code, _out, err = conformance(capsys, *args, "--require", "num_subenvironments")
    assert code == 2
    _one_error(err, "num_subenvironments is not fully covered", "num_subenvironments/25-rooms: xfail")


# --- answers are data, not pickles ---------------------------------------------------------------------


def test_an_answer_that_would_run_code_when_unpickled_fails_its_cases(capsys, eta, tmp_path):
    report = tmp_path / "r.json"
    args = ["--adapter", "broken_adapters:PickleBombAdapter", "--vectors", eta, "--report", str(report)]
    code, out, err = conformance(capsys, *args)
    assert code == 1  # the run went on to its end, its summary and its report
    assert "not plain data" in out and "conformance: 0 pass," in out
    _one_error(err, "conformance failed")
    assert json.loads(report.read_text(encoding="utf-8"))["outcome"] == "failed"


def test_ints_whose_equality_lies_are_compared_by_value(capsys, eta):
    code, out, err = conformance(capsys, "--adapter", "broken_adapters:LyingIntAdapter", "--vectors", eta)
    assert code == 1
    assert (
        "expected the integer 3, got -1" in out
        and f"{len(ETA)} of {len(ETA)} cases that ran failed" in err[0]
    )


def test_the_harness_never_imports_the_adapters_module():
    import subprocess

    script = (
        "import sys; from refimpl.cli import main; code = main(['conformance', '--adapter', "
        "'broken_adapters:OnlyEtaAdapter', '--only', 'valid']); "
        "print('imported' if 'broken_adapters' in sys.modules else 'clean'); sys.exit(code)"
    )
    env = os.environ | {"PYTHONPATH": str(Path(__file__).parent)}
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=False
    )
    assert done.stdout.splitlines()[-1] == "clean", done.stdout[-500:] + done.stderr[-500:]


# --- a real per-case time-out -------------------------------------------------------------------------


def test_a_backtracking_pattern_under_strict_messages_times_out(capsys, tmp_path):
    document = eta_document()
    for case in document["cases"]:
        if "error" in case:
            case["error"]["match"] = "(a+)+$"
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "eta.json").write_text(json.dumps(document), encoding="utf-8")
    args = ["--adapter", "broken_adapters:EtaBacktrackingMessage", "--vectors", str(tmp_path / "v")]
    start = time.monotonic()
    code, out, err = conformance(capsys, *args, "--strict-messages", "--timeout", "1")
    assert code == 1 and time.monotonic() - start < 60
    assert "timed out matching the message against the case's pattern" in out
    _one_error(err, "conformance failed")


def _script(tmp_path, body):
    path = tmp_path / "adapter.py"
    path.write_text(body, encoding="utf-8")
    return f"{sys.executable} {path}"


HELLO = (
    "import sys, json, time\n"
    'hello = {"protocol": "refimpl-conformance-stdio/1", "functions": ["num_subenvironments"]}\n'
    "print(json.dumps(hello), flush=True)\n"
)


def test_a_half_written_answer_times_out(capsys, eta, tmp_path):
    command = _script(
        tmp_path,
        HELLO
        + "for line in sys.stdin:\n"
        + "    sys.stdout.write('{\"output\": '); sys.stdout.flush(); time.sleep(60)\n",
    )
    start = time.monotonic()
    code, out, err = conformance(capsys, "--command", command, "--vectors", eta, "--timeout", "0.5")
    assert code == 1 and time.monotonic() - start < 45
    assert "timed out after 0.5 s" in out
    _one_error(err, f"{len(ETA)} of {len(ETA)} cases that ran failed")


def test_an_adapter_that_never_says_hello_is_an_error(capsys, eta, tmp_path):
    command = _script(tmp_path, "import sys\nsys.stdout.write('{\"protocol\"'); sys.stdout.flush()\n")
    code, _out, err = conformance(capsys, "--command", command, "--vectors", eta)
    assert code == 2
    _one_error(err, "ended before its hello")


# --- --require shipped ---------------------------------------------------------------------------------


def test_require_shipped_refuses_a_trimmed_vector_folder(capsys, tmp_path):
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "subenvironments.json").write_text(json.dumps(eta_document()), encoding="utf-8")
    args = ["--adapter", REFERENCE, "--vectors", str(tmp_path / "v"), "--require", "all"]
    assert conformance(capsys, *args)[0] == 0  # "all" means every function of DIR
    code, _out, err = conformance(capsys, *args[:-1], "shipped")
    assert code == 2
    _one_error(
        err, f"--require shipped: {len(CASES) - len(ETA)} of the {len(CASES)} shipped cases were not verified"
    )


def test_require_shipped_refuses_a_changed_case(capsys, tmp_path):
    folder = tmp_path / "v"
    folder.mkdir()
    for path in VECTORS_DIR.glob("*.json"):
        (folder / path.name).write_bytes(path.read_bytes())
    document = json.loads((folder / "subenvironments.json").read_text(encoding="utf-8"))
    document["cases"][0]["comment"] += " (edited)"
    (folder / "subenvironments.json").write_text(json.dumps(document), encoding="utf-8")
    args = ["--adapter", REFERENCE, "--vectors", str(folder), "--require", "shipped"]
    code, _out, err = conformance(capsys, *args)
    assert code == 2
    _one_error(err, "--require shipped", "differs from the shipped case")


# --- bounded reads of regular files only ---------------------------------------------------------------


@pytest.mark.parametrize("kind", ["dev-zero", "fifo", "oversized"])
@pytest.mark.parametrize("which", ["vectors", "skip", "xfail"])
def test_files_the_harness_reads_are_regular_and_bounded(capsys, eta, tmp_path, kind, which):
    target = tmp_path / "odd.json"
    if kind == "dev-zero":
        target.symlink_to("/dev/zero")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.write_bytes(b"#" * (17 * 2**20))
    if which == "vectors":
        folder = tmp_path / "odd"
        folder.mkdir()
        (folder / "odd.json").symlink_to(target)
        args = ["--vectors", str(folder)]
    else:
        args = ["--vectors", eta, f"--{which}", str(target)]
    start = time.monotonic()
    code, _out, err = conformance(capsys, "--adapter", REFERENCE, *args)
    assert code == 2 and time.monotonic() - start < 30
    why = "not a regular file" if kind != "oversized" else "larger than the limit"
    _one_error(err, why)


def test_a_duplicated_top_level_key_is_refused(capsys, tmp_path):
    text = (VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8")
    doubled = text.rstrip().rstrip("}") + ', "cases": ' + json.dumps(eta_document()["cases"][:1]) + "}\n"
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "subenvironments.json").write_text(doubled, encoding="utf-8")
    code, _out, err = conformance(capsys, "--adapter", REFERENCE, "--vectors", str(tmp_path / "v"))
    assert code == 2
    _one_error(err, "the key 'cases' occurs twice at the top level")


# --- process group, captured output, escaped reasons, bounded --timeout --------------------------------


def test_the_adapters_grandchildren_are_killed_with_it(capsys, eta, tmp_path, monkeypatch):
    pidfile = tmp_path / "pid"
    monkeypatch.setenv("REFIMPL_TEST_PIDFILE", str(pidfile))
    start = time.monotonic()
    code, out, _err = conformance(
        capsys, "--adapter", "broken_adapters:GrandchildAdapter", "--vectors", eta, "--timeout", "3"
    )
    assert code == 1 and "timed out after 3 s" in out and time.monotonic() - start < 60
    pid = int(pidfile.read_text(encoding="utf-8"))
    for _ in range(50):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(pid, signal.SIGKILL)
        pytest.fail("the adapter's grandchild outlived the run")


def test_the_adapters_output_is_captured_not_passed_through(capsys, eta):
    code, out, err = conformance(capsys, "--adapter", "broken_adapters:LoudAdapter", "--vectors", eta)
    assert code == 0
    assert len(out) + sum(map(len, err)) < 10_000


def test_a_skip_reason_cannot_forge_a_line(capsys, eta):
    code, out, err = conformance(capsys, "--adapter", "broken_adapters:ForgedSkipAdapter", "--vectors", eta)
    assert code == 2
    assert not any(line.startswith("conformance: 999") for line in out.splitlines())
    assert "Skip\\nconformance: 999 pass: not offered" in out
    _one_error(err, "nothing ran")


@pytest.mark.parametrize("value", ["1e300", "inf", "nan", "-1", "86401"])
def test_timeout_is_bounded(capsys, value):
    with pytest.raises(SystemExit) as stop:
        main(["conformance", "--adapter", REFERENCE, "--timeout", value])
    assert stop.value.code == 2
    _out, err = capsys.readouterr()
    _one_error(err.splitlines(), "--timeout")


# --- the same probes through the pytest plugin ---------------------------------------------------------

MODULE = "refimpl.conformance.pytest_plugin"


def _pytest(pytester, *args):
    import importlib.metadata

    installed = any(ep.value == MODULE for ep in importlib.metadata.entry_points(group="pytest11"))
    plugin = () if installed else ("-p", MODULE)
    return pytester.runpytest_inprocess(*plugin, "-p", "no:cacheprovider", *args)


def _plugin_vectors(pytester):
    folder = pytester.mkdir("vectors")
    (folder / "eta.json").write_text(json.dumps(eta_document()), encoding="utf-8")
    return f"--refimpl-vectors={folder}"


def _summary_line(result, fragment):
    lines = [line for line in result.stdout.lines if line.startswith("refimpl conformance: error:")]
    assert len(lines) == 1 and fragment in lines[0], result.stdout.lines[-15:]


def test_plugin_xfail_everything_is_not_green(pytester):
    (pytester.path / "xfail.txt").write_text("*\n", encoding="utf-8")
    result = _pytest(
        pytester,
        "--refimpl-adapter=broken_adapters:WrongEverywhere",
        "--refimpl-xfail=xfail.txt",
        _plugin_vectors(pytester),
    )
    result.assert_outcomes(xfailed=len(ETA))
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    _summary_line(result, "nothing was verified")


@pytest.mark.parametrize(
    "selection",
    [("-k", "25-rooms"), ("--deselect", f"refimpl-conformance::{ETA[0].id}")],
)
def test_plugin_require_counts_results_not_deselected_cases(pytester, selection):
    result = _pytest(
        pytester,
        f"--refimpl-adapter={REFERENCE}",
        "--refimpl-require=all",
        _plugin_vectors(pytester),
        *selection,
    )
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    _summary_line(result, "required function num_subenvironments is not fully covered")


def test_plugin_nothing_selected_is_not_green(pytester):
    pytester.makepyfile("def test_other():\n    pass\n")
    result = _pytest(pytester, f"--refimpl-adapter={REFERENCE}", _plugin_vectors(pytester), "-k", "other")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    _summary_line(result, "nothing was verified")


def test_plugin_pickle_bomb_and_lying_ints_fail(pytester):
    vectors = _plugin_vectors(pytester)
    for adapter in ("PickleBombAdapter", "LyingIntAdapter"):
        result = _pytest(pytester, f"--refimpl-adapter=broken_adapters:{adapter}", vectors)
        assert result.ret == pytest.ExitCode.TESTS_FAILED
        result.assert_outcomes(failed=len(ETA))


def test_plugin_require_shipped_refuses_a_trimmed_folder(pytester):
    result = _pytest(
        pytester, f"--refimpl-adapter={REFERENCE}", "--refimpl-require=shipped", _plugin_vectors(pytester)
    )
    result.assert_outcomes(passed=len(ETA))
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    _summary_line(result, "--require shipped")


@pytest.mark.parametrize("kind", ["dev-zero", "duplicate", "timeout"])
def test_plugin_usage_errors_are_one_line(pytester, kind):
    args = [f"--refimpl-adapter={REFERENCE}"]
    if kind == "dev-zero":
        (pytester.path / "skip.txt").symlink_to("/dev/zero")
        args.append("--refimpl-skip=skip.txt")
    elif kind == "duplicate":
        folder = pytester.mkdir("v")
        (folder / "eta.json").write_text('{"schema": "x", "schema": "refimpl-conformance-vectors/1"}')
        args.append(f"--refimpl-vectors={folder}")
    else:
        args.append("--refimpl-timeout=1e300")
    result = _pytest(pytester, *args)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    lines = [line for line in result.stderr.lines if line]
    assert len(lines) == 1 and lines[0].startswith("ERROR: refimpl conformance:"), lines


def test_plugin_backtracking_pattern_times_out(pytester):
    document = eta_document()
    for case in document["cases"]:
        if "error" in case:
            case["error"]["match"] = "(a+)+$"
    folder = pytester.mkdir("v")
    (folder / "eta.json").write_text(json.dumps(document), encoding="utf-8")
    result = _pytest(
        pytester,
        "--refimpl-adapter=broken_adapters:EtaBacktrackingMessage",
        f"--refimpl-vectors={folder}",
        "--refimpl-strict-messages",
        "--refimpl-timeout=1",
    )
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*timed out matching the message against the case's pattern*"])


def test_plugin_half_written_answer_times_out(pytester, tmp_path):
    body = (
        "for line in sys.stdin:\n    sys.stdout.write('{\"output\": '); sys.stdout.flush(); time.sleep(60)\n"
    )
    command = _script(tmp_path, HELLO + body)
    start = time.monotonic()
    result = _pytest(
        pytester, f"--refimpl-command={command}", _plugin_vectors(pytester), "--refimpl-timeout=0.5"
    )
    assert result.ret == pytest.ExitCode.TESTS_FAILED and time.monotonic() - start < 45
    result.assert_outcomes(failed=len(ETA))
    result.stdout.fnmatch_lines(["*timed out after 0.5 s*"])
    _summary_line(result, "nothing was verified")


def test_plugin_skip_reasons_and_adapter_output_stay_on_their_lines(pytester):
    vectors = _plugin_vectors(pytester)
    forged = _pytest(pytester, "--refimpl-adapter=broken_adapters:ForgedSkipAdapter", vectors, "-rs")
    assert forged.ret == pytest.ExitCode.TESTS_FAILED
    assert not any("conformance: 999" in line and "Skip\\n" not in line for line in forged.stdout.lines)
    _summary_line(forged, "nothing ran")
    loud = _pytest(pytester, "--refimpl-adapter=broken_adapters:LoudAdapter", vectors)
    loud.assert_outcomes(passed=len(ETA))
    assert sum(map(len, loud.stdout.lines + loud.stderr.lines)) < 20_000


def test_plugin_refuses_a_fifo_among_the_vectors(pytester):
    folder = pytester.mkdir("fifo")
    os.mkfifo(folder / "eta.json")
    start = time.monotonic()
    result = _pytest(pytester, f"--refimpl-adapter={REFERENCE}", f"--refimpl-vectors={folder}")
    assert result.ret == pytest.ExitCode.USAGE_ERROR and time.monotonic() - start < 30
    lines = [line for line in result.stderr.lines if line]
    assert len(lines) == 1 and "not a regular file" in lines[0]
