"""The harness trusts no vector file (issue 10 §2): each hostile file gives one line naming the file and
the case, no traceback; the hand-written checks agree with schema.json; reproductions are safe to paste."""

import ast
import copy
import json
import shlex
import subprocess

import jsonschema
import pytest

from refimpl.cli import main
from refimpl.conformance.reproduction import reproduction
from refimpl.conformance.vector_schema import VectorFileError, check_document
from refimpl.conformance.vectors import SCHEMA_FILE, VECTORS_DIR, Case, load_file, load_vectors

SCHEMA = jsonschema.Draft202012Validator(json.loads((VECTORS_DIR / SCHEMA_FILE).read_text(encoding="utf-8")))
BASE = json.loads((VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8"))


def _first(document, verdict):
    return next(case for case in document["cases"] if case["verdict"] == verdict)


def _valid(d):
    return _first(d, "valid")


def _set(path, value):
    def change(document):
        *parents, last = path
        target = document
        for key in parents:
            target = target[key]
        target[last] = value

    return change


HOSTILE = {
    "valid-without-output": (lambda d: _valid(d).pop("output"), "a valid case without 'output'"),
    "invalid-without-error": (lambda d: _first(d, "invalid").pop("error"), "an invalid case without 'error'"),
    "misspelled-verdict": (
        lambda d: _valid(d).update(verdict="vaild"),
        "verdict: must be one of valid, invalid, acceptable, got 'vaild'",
    ),
    "valid-with-error": (
        lambda d: _valid(d).update(error={"type": "ValueError", "argument": "r", "match": ""}),
        "a valid case must not have 'error'",
    ),
    "acceptable-without-alternatives": (
        lambda d: _first(d, "acceptable").pop("alternatives"),
        "without 'alternatives'",
    ),
    "alternative-with-two-outcomes": (
        lambda d: _first(d, "acceptable")["alternatives"].append({"output": 1, "error": None}),
        "must be an object with exactly one of 'output' and 'error'",
    ),
    "duplicate-id": (
        lambda d: d["cases"][1].update(id=d["cases"][0]["id"]),
        "the id occurs twice in this file",
    ),
    "unknown-case-field": (lambda d: _valid(d).update(expected=3), "unknown field 'expected'"),
    "unknown-header-field": (lambda d: d.update(extra=1), "header: unknown field 'extra'"),
    "missing-inputs": (lambda d: _valid(d).pop("inputs"), "missing field 'inputs'"),
    "inputs-not-an-object": (
        lambda d: _valid(d).update(inputs=[1, 2]),
        "inputs: must be an object, got an array",
    ),
    "function-not-in-header": (
        lambda d: _valid(d).update(function="nope"),
        "its function 'nope' is not defined",
    ),
    "flag-not-in-header": (
        lambda d: _valid(d).update(flags=["made-up"]),
        "the flag 'made-up' is not defined",
    ),
    "flag-twice": (lambda d: _valid(d).update(flags=["x", "x"]), "lists a flag twice"),
    "id-with-newline": (lambda d: _valid(d).update(id="num_subenvironments/x\n"), "does not match"),
    "id-with-quote": (lambda d: _valid(d).update(id="num_subenvironments/x'; rm -rf ~; '"), "does not match"),
    "error-type": (
        lambda d: _first(d, "invalid")["error"].update(type="KeyError"),
        "must be 'ValueError' or 'TypeError'",
    ),
    "error-pattern": (
        lambda d: _first(d, "invalid")["error"].update(match="(unclosed"),
        "is not a regular expression",
    ),
    "error-argument-empty": (
        lambda d: _first(d, "invalid")["error"].update(argument=""),
        "argument: must not be empty",
    ),
    "rtol-too-loose": (_set(("tolerances", "rtol"), 0.5), "tolerances.rtol: must lie in [0, 0.001], got 0.5"),
    "rtol-negative": (_set(("tolerances", "rtol"), -1e-9), "tolerances.rtol: must lie in [0, 0.001]"),
    "atol-too-loose": (
        _set(("tolerances", "atol"), 1e-3),
        "tolerances.atol: must lie in [0, 1e-06], got 0.001",
    ),
    "atol-text": (_set(("tolerances", "atol"), "1e-12"), "tolerances.atol: must be a number, got a string"),
    "wrong-schema": (
        _set(("schema",), "refimpl-conformance-vectors/9"),
        "is not a vector file: its 'schema' must be",
    ),
    "generator-version-zero": (
        _set(("generator", "version"), 0),
        "generator.version: must be an integer >= 1",
    ),
    "no-cases": (_set(("cases",), []), "cases: must be a non-empty array"),
    "case-not-an-object": (lambda d: d["cases"].append("a case"), "must be an object, got a string"),
    "ambiguity-id": (
        lambda d: d["flags"].update({"f": {"description": "", "ambiguities": ["A-1"]}}),
        "'A-1' does not match",
    ),
    "deep-inputs": (
        lambda d: _valid(d)["inputs"].update(deep=json.loads("[" * 100 + "]" * 100)),
        "nested deeper than 64 levels",
    ),
}

RAW = {  # files whose hostility lies in the JSON text itself
    "nan-tolerance": (
        lambda text: text.replace('"rtol": 1e-09', '"rtol": NaN'),
        "NaN is not a finite JSON number",
    ),
    "infinite-tolerance": (
        lambda text: text.replace('"rtol": 1e-09', '"rtol": 1e999'),
        "1e999 is not a finite",
    ),
    "nan-input": (
        lambda text: text.replace('"dim_s_env": 25', '"dim_s_env": -Infinity', 1),
        "case 'num_subenvironments/25-rooms': inputs.dim_s_env: -Infinity is not a finite JSON number",
    ),
    "huge-integer": (
        lambda text: text.replace('"dim_s_env": 25', '"dim_s_env": ' + "9" * 5000, 1),
        "case 'num_subenvironments/25-rooms': inputs.dim_s_env: a number of 5000 characters",
    ),
    "duplicate-key": (
        lambda text: text.replace('"dim_s_env": 25', '"dim_s_env": 25, "dim_s_env": 26', 1),
        "case 'num_subenvironments/25-rooms': inputs: the key 'dim_s_env' occurs twice",
    ),
    "recursion": (lambda text: "[" * 50_000 + "]" * 50_000, "is nested too deeply to read"),
    "not-json": (lambda text: text[:-10], "is not valid JSON"),
    "not-an-object": (lambda text: "[1, 2]", "is not a vector file: it must be a JSON object, got an array"),
}


def _write(tmp_path, text, name="hostile.json"):
    folder = tmp_path / "vectors"
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text, encoding="utf-8")
    return folder


def _cli_error(capsys, folder):
    code = main(
        ["conformance", "--adapter", "refimpl.conformance.adapter:ReferenceAdapter", "--vectors", str(folder)]
    )
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_hostile_vector_file_gives_one_line_naming_file_and_case(capsys, tmp_path, name):
    change, said = HOSTILE[name]
    document = copy.deepcopy(BASE)
    change(document)
    folder = _write(tmp_path, json.dumps(document))
    line = _cli_error(capsys, folder)
    assert line.startswith(f"refimpl: error: path={str(folder / 'hostile.json')!r}: ") and said in line
    if name not in ("unknown-header-field", "wrong-schema", "no-cases") and not name.startswith(
        ("rtol", "atol")
    ):
        assert ": case " in line or "cases[" in line or "flags." in line or "generator" in line
    with pytest.raises(VectorFileError):
        load_file(folder / "hostile.json")


@pytest.mark.parametrize("name", sorted(RAW))
def test_a_hostile_json_text_gives_one_line(capsys, tmp_path, name):
    change, said = RAW[name]
    text = change((VECTORS_DIR / "subenvironments.json").read_text(encoding="utf-8"))
    folder = _write(tmp_path, text)
    line = _cli_error(capsys, folder)
    assert line.startswith(f"refimpl: error: path={str(folder / 'hostile.json')!r}: ") and said in line


def test_a_file_that_is_not_utf8_gives_one_line(capsys, tmp_path):
    folder = tmp_path / "vectors"
    folder.mkdir()
    (folder / "latin.json").write_bytes(b'{"schema": "\xe9"}')
    assert "is not UTF-8 text" in _cli_error(capsys, folder)


def test_an_id_in_two_files_is_named(capsys, tmp_path):
    folder = _write(tmp_path, json.dumps(BASE), "a.json")
    _write(tmp_path, json.dumps(BASE), "b.json")
    line = _cli_error(capsys, folder)
    assert (
        f"path={str(folder / 'b.json')!r}: case 'num_subenvironments/25-rooms': the id is also in a.json"
        in line
    )


def test_several_problems_are_counted_on_the_line_and_listed_in_the_report(capsys, tmp_path):
    document = copy.deepcopy(BASE)
    _valid(document).pop("output")
    document["tolerances"]["rtol"] = 1.0
    folder = _write(tmp_path, json.dumps(document))
    report = tmp_path / "r.json"
    argv = ["--adapter", "m:f", "--vectors", str(folder), "--report", str(report)]
    assert main(["conformance", *argv]) == 2
    assert capsys.readouterr().err.rstrip().endswith("(and 1 more problems)")
    assert len(json.loads(report.read_text(encoding="utf-8"))["problems"]) == 2


def test_the_shipped_files_pass_the_checks():
    for path in sorted(VECTORS_DIR.glob("*.json")):
        if path.name != SCHEMA_FILE:
            assert check_document(json.loads(path.read_text(encoding="utf-8")), path.name) == []
    assert len(load_vectors()) > 100


# --- the hand-written checks and schema.json agree -------------------------------------------------------

EXTRAS = ("is not defined in the header", "must lie in", "occurs twice", "is not a regular expression")
REPLACEMENTS = [None, True, 0, 2, 1.5, "text", "", [], ["x"], {}, {"k": "v"}]


def _places(document):
    """Paths of the objects whose fields are mutated: the header, its parts and one case of each kind."""
    yield ()
    for key in ("spec", "generator", "verdicts", "tolerances", "functions", "flags"):
        yield (key,)
    yield ("functions", next(iter(document["functions"])))
    for verdict in ("valid", "invalid", "acceptable"):
        index = document["cases"].index(_first(document, verdict))
        yield ("cases", index)
    invalid = document["cases"].index(_first(document, "invalid"))
    yield ("cases", invalid, "error")
    acceptable = document["cases"].index(_first(document, "acceptable"))
    yield ("cases", acceptable, "alternatives", 0)


def _mutations(document):
    for place in _places(document):
        target = document
        for key in place:
            target = target[key]
        for key in list(target):
            yield place, key, "delete"
            for value in REPLACEMENTS:
                yield place, key, value
        yield place, "unknown_field", "x"


@pytest.mark.parametrize("name", ["subenvironments.json", "distribution.json", "firesearch.json"])
def test_the_hand_checks_agree_with_the_json_schema(name):
    original = json.loads((VECTORS_DIR / name).read_text(encoding="utf-8"))
    kinds = {verdict: _first(original, verdict) for verdict in ("valid", "invalid", "acceptable")}
    original["cases"] = list(kinds.values())  # one case of each verdict keeps the schema runs quick
    compared = 0
    for place, key, value in _mutations(original):
        document = copy.deepcopy(original)
        target = document
        for step in place:
            target = target[step]
        if value == "delete":
            del target[key]
        else:
            target[key] = copy.deepcopy(value)
        schema_ok = SCHEMA.is_valid(document)
        problems = check_document(document, name)
        if not schema_ok:
            assert problems, (place, key, value)
        else:
            assert all(any(extra in problem for extra in EXTRAS) for problem in problems), (
                place,
                key,
                value,
                problems,
            )
        compared += 1
    assert compared > 300


# --- reproductions are safe to paste ------------------------------------------------------------------

HOSTILE_IDS = [
    "x/'; touch PWNED; '",
    'x/"; touch PWNED; "',
    "x/$(touch PWNED)",
    "x/`touch PWNED`",
    "x/a\nb; touch PWNED",
    "x/\\'; touch PWNED #",
]


def _case(case_id, inputs, function="num_subenvironments"):
    return Case(
        file="f'$(touch PWNED).json",
        id=case_id,
        function=function,
        equation="",
        comment="",
        flags=(),
        inputs=inputs,
        verdict="valid",
        expected={"output": 1},
        alternatives=(),
        rtol=0.0,
        atol=0.0,
    )


@pytest.mark.parametrize("case_id", HOSTILE_IDS)
@pytest.mark.parametrize(
    "inputs",
    [
        {"dim_s_env": "a'b\"c; $(touch PWNED)", "delta_s": 1},
        {"dim_s_env": list(range(200)), "delta_s": "'; touch PWNED; '"},
        {"x); __import__('os').system('touch PWNED'); (": 1},
    ],
    ids=["short", "long", "hostile-key"],
)
def test_a_reproduction_is_safe_to_paste_whatever_the_id_and_inputs(tmp_path, case_id, inputs):
    command = reproduction(_case(case_id, inputs), "adapter'$(touch PWNED):make", "dir'$(touch PWNED)")
    assert "\n" not in command
    argv = shlex.split(command)
    assert argv[:2] == ["python", "-c"] and len(argv) == 3
    tree = ast.parse(argv[2])
    strings = {
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
    }
    assert "adapter'$(touch PWNED):make" in strings
    calls = [
        node for node in ast.walk(tree) if isinstance(node, ast.Call) and not isinstance(node.func, ast.Call)
    ]
    names = {
        node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "") for node in calls
    }
    assert names <= {"load_adapter", "load_case", "print", "getattr", "num_subenvironments"}, names
    assert command.startswith("python -c ")
    shown = subprocess.run(  # the shell gives python exactly that source and runs nothing else
        ["bash", "-c", "printf %s " + command.removeprefix("python -c ")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    assert shown == argv[2] and not (tmp_path / "PWNED").exists()


def test_the_hand_checks_know_every_field_of_the_schema():
    from refimpl.conformance import vector_schema

    schema = SCHEMA.schema
    case = schema["$defs"]["case"]
    assert tuple(schema["required"]) == vector_schema._HEADER == tuple(schema["properties"])
    assert tuple(case["required"]) == vector_schema._CASE
    assert set(case["properties"]) == {*vector_schema._CASE, "output", "error", "alternatives"}
    assert schema["properties"]["schema"]["const"] == vector_schema.SCHEMA_NAME
