"""The checks a vector file must pass before the harness uses it: ``vectors/schema.json``, by hand, and more.

:func:`check_document` applies every rule of the shipped JSON Schema (draft 2020-12; a test runs both on
the shipped files and on hundreds of broken ones and requires the same verdict), with ECMA-262 regex
semantics (a pattern's ``$`` does not match before a trailing newline). It adds what a schema cannot
say: case ids unique, each case's function and flags defined in the header, tolerances within
``0 ≤ rtol ≤ 1e-3`` and ``0 ≤ atol ≤ 1e-6``, error patterns that compile. :func:`read_document` reads
the JSON (a regular file only, at most :data:`MAX_BYTES` of it: :mod:`.bounded`) and marks what a
JSON reader in another language could read differently: NaN and Infinity,
numbers out of the double range, duplicate keys, integers of more than 300 digits, and nesting deeper
than 64 levels (which also keeps every later step of the harness clear of Python's recursion limit).
The checks are hand-written so that the harness needs nothing but numpy (A-130).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .._validation import read_bounded

__all__ = [
    "ATOL_MAX",
    "MAX_BYTES",
    "MAX_CONTAINERS",
    "MAX_DEPTH",
    "RTOL_MAX",
    "SCHEMA_NAME",
    "VectorFileError",
    "check_document",
    "one_line",
    "read_document",
]

SCHEMA_NAME = "refimpl-conformance-vectors/1"
MAX_BYTES = 16 * 2**20
"""Largest vector file read (the shipped ones total about 130 kB)."""
MAX_DEPTH = 64
"""Deepest nesting of arrays and objects in a vector file (the shipped ones reach 7)."""
MAX_CONTAINERS = 100_000  # arrays and objects in one vector file: 110 × the shipped files' 904 (A-268)
RTOL_MAX, ATOL_MAX = 1e-3, 1e-6
"""Upper bounds of a file's tolerances: looser ones would let wrong answers pass."""
_MAX_DIGITS = 300
_MAX_PROBLEMS = 50

_ID = r"[a-z][a-z0-9_]*/[a-z0-9][a-z0-9.-]*"
_FILE, _FUNCTION, _FLAG, _AMBIGUITY = r"[a-z0-9_]+", r"[a-z][a-z0-9_]*", r"[a-z0-9][a-z0-9-]*", r"A-[0-9]{3}"
_HEADER: tuple[str, ...] = ("schema", "file", "title", "spec", "generator", "notes", "verdicts")
_HEADER += ("functions", "flags", "tolerances", "cases")
_CASE = ("id", "function", "comment", "flags", "verdict", "inputs")
_VERDICTS = ("valid", "invalid", "acceptable")


def one_line(text: str, limit: int = 1000) -> str:
    """``text`` on one line: newlines, tabs, escape sequences and other unprintable characters escaped."""
    out = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
    return out if len(out) <= limit else out[: limit - 3] + "..."


class VectorFileError(ValueError):
    """A vector file that cannot be trusted; ``problems`` lists each problem, one line naming the place."""

    def __init__(self, problems: Sequence[str]) -> None:
        self.problems = tuple(one_line(problem) for problem in problems)
        more = len(self.problems) - 1
        super().__init__(self.problems[0] + (f" (and {more} more problems)" if more else ""))


class _BadNumber:
    """A number that reads differently (or not at all) in other languages: NaN, 1e999, 400 digits."""

    def __init__(self, text: str) -> None:
        self.text = text if len(text) <= 20 else f"a number of {len(text)} characters"


class _Duplicated(dict[str, Any]):
    """An object in which a key occurs more than once (JSON readers disagree on which value wins)."""

    duplicate: str = ""


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result = dict(pairs)
    if len(result) == len(pairs):
        return result
    marked = _Duplicated(result)
    seen: set[str] = set()
    marked.duplicate = next(key for key, _ in pairs if key in seen or seen.add(key))  # type: ignore[func-returns-value]
    return marked


def _float(text: str) -> float | _BadNumber:
    value = float(text)
    return value if math.isfinite(value) else _BadNumber(text)


def _int(text: str) -> int | _BadNumber:
    return int(text) if len(text) <= _MAX_DIGITS else _BadNumber(text)


def read_document(path: Path) -> Any:
    """The JSON value of ``path``; :class:`VectorFileError` if it cannot be read as JSON (one problem)."""
    where = one_line(f"path={str(path)!r}")
    try:
        data = read_bounded(path, MAX_BYTES, name="path")  # a regular file only, at most the limit
        containers = data.count(b"[") + data.count(b"{")  # strings' brackets too: an upper bound
        if containers > MAX_CONTAINERS:
            raise VectorFileError([f"{where}: holds {containers:,} arrays and objects, more than the limit "
                                   f"of {MAX_CONTAINERS:,} (A-268)"])  # fmt: skip
        text = data.decode("utf-8")
    except VectorFileError:
        raise
    except UnicodeDecodeError as exc:
        raise VectorFileError([f"{where}: is not UTF-8 text ({exc.reason} at byte {exc.start})"]) from None
    except ValueError as exc:  # not a regular file, or grown past the limit while read
        raise VectorFileError([one_line(str(exc))]) from None
    except OSError as exc:
        raise VectorFileError([f"{where}: cannot be read ({exc.strerror or exc})"]) from None
    try:
        return json.loads(
            text, object_pairs_hook=_object, parse_float=_float, parse_int=_int, parse_constant=_BadNumber
        )
    except json.JSONDecodeError as exc:
        raise VectorFileError(
            [f"{where}: is not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"]
        ) from None
    except RecursionError:
        raise VectorFileError(
            [f"{where}: is nested too deeply to read (the limit is {MAX_DEPTH} levels)"]
        ) from None


def _kind(value: Any) -> str:
    if isinstance(value, _BadNumber):
        return "a number other languages cannot read"
    names = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array"}
    return "null" if value is None else "an object" if isinstance(value, dict) else names[type(value)]


def _is_int(value: Any) -> bool:  # JSON Schema: a number with no fractional part is an integer
    return (isinstance(value, int) and not isinstance(value, bool)) or (
        isinstance(value, float) and value.is_integer()
    )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _Checker:
    """Collects problems as ``"<file>: <place>: <problem>"``."""

    def __init__(self, where: str) -> None:
        self.where, self.problems = where, []  # type: tuple[str, list[str]]

    def add(self, place: str, problem: str) -> None:
        self.problems.append(f"{self.where}: {place}: {problem}")

    def fields(self, place: str, value: Any, required: Sequence[str], optional: Sequence[str] = ()) -> bool:
        """An object with every required key and no unknown one; False when it is not an object."""
        if not isinstance(value, dict):
            self.add(place, f"must be an object, got {_kind(value)}")
            return False
        for key in required:
            if key not in value:
                self.add(place, f"missing field {key!r}")
        for key in value:
            if key not in required and key not in optional:
                self.add(place, f"unknown field {key!r}")
        return True

    def string(self, place: str, value: Any, pattern: str | None = None, *, nonempty: bool = False) -> None:
        if not isinstance(value, str):
            self.add(place, f"must be a string, got {_kind(value)}")
        elif nonempty and not value:
            self.add(place, "must not be empty")
        elif pattern is not None and re.fullmatch(pattern, value) is None:
            self.add(place, f"{value!r} does not match {pattern!r}")

    def strings(self, place: str, value: Any, pattern: str | None = None, *, nonempty: bool = False) -> None:
        if not isinstance(value, list):
            self.add(place, f"must be an array, got {_kind(value)}")
            return
        if nonempty and not value:
            self.add(place, "must not be empty")
        for index, item in enumerate(value):
            self.string(f"{place}[{index}]", item, pattern)

    def mapping(self, place: str, value: Any, pattern: str) -> dict[str, Any]:
        """An object whose keys match ``pattern``; its valid part (empty when it is not an object)."""
        if not isinstance(value, dict):
            self.add(place, f"must be an object, got {_kind(value)}")
            return {}
        for key in value:
            if re.fullmatch(pattern, key) is None:
                self.add(place, f"the key {key!r} does not match {pattern!r}")
        return value

    def error(self, place: str, value: Any) -> None:
        if not self.fields(place, value, ("type", "argument", "match")):
            return
        if "type" in value and value["type"] not in ("ValueError", "TypeError"):
            self.add(f"{place}.type", f"must be 'ValueError' or 'TypeError', got {value['type']!r}")
        if "argument" in value:
            self.string(f"{place}.argument", value["argument"], nonempty=True)
        if "match" in value:
            self.string(f"{place}.match", value["match"])
            if isinstance(value["match"], str):
                try:
                    re.search(value["match"], "")  # compiles the pattern
                except re.error as exc:
                    self.add(f"{place}.match", f"is not a regular expression ({exc})")

    def walk(self, place: str, value: Any, depth: int) -> None:
        """Numbers other languages read differently, duplicate keys and nesting beyond MAX_DEPTH.

        Depth first, one iterator per open container and no path built until a problem needs it: the
        walk holds memory for the depth, not for the size, of the value (A-268)."""
        found: dict[str, str] = {}
        keys: list[Any] = []  # the keys from ``value`` down to the container being walked
        stack: list[Iterator[tuple[Any, Any]]] = [iter([(None, value)])]
        while stack:
            step = next(stack[-1], None)
            if step is None:
                stack.pop()
                if keys:
                    keys.pop()
                continue
            key, item = step
            if isinstance(item, _BadNumber):
                where = _path(keys, key) or "value"
                found.setdefault("number", f"{where}: {item.text} is not a finite JSON number")
            elif isinstance(item, (dict, list)):
                if depth + len(stack) - 1 >= MAX_DEPTH:
                    where = _path(keys, key) or "value"
                    found.setdefault("depth", f"{where}: nested deeper than {MAX_DEPTH} levels")
                    continue
                if isinstance(item, _Duplicated):
                    where = _path(keys, key) or "object"
                    found.setdefault("key", f"{where}: the key {item.duplicate!r} occurs twice")
                if key is not None or stack[1:]:
                    keys.append(key)
                stack.append(iter(item.items() if isinstance(item, dict) else enumerate(item)))
        for problem in found.values():
            self.add(place, problem)


def _path(keys: list[Any], key: Any) -> str:
    """The dotted path of ``key`` below ``keys`` (``a.b[3].c``), as the problems name a place."""
    path = ""
    for step in [*keys, key] if key is not None else keys:
        path += f"[{step}]" if isinstance(step, int) else f".{step}" if path else str(step)
    return path


def check_document(document: Any, where: str) -> list[str]:
    """Every problem of one vector file's JSON value (empty when none), each one line; ``where`` names it."""
    check = _Checker(one_line(where))
    if not isinstance(document, dict):
        return [f"{check.where}: is not a vector file: it must be a JSON object, got {_kind(document)}"]
    if document.get("schema") != SCHEMA_NAME:
        return [f"{check.where}: is not a vector file: its 'schema' must be {SCHEMA_NAME!r}"]
    if isinstance(document, _Duplicated):
        check.add("header", f"the key {document.duplicate!r} occurs twice at the top level")
    check.fields("header", document, _HEADER)
    for key, value in document.items():
        if key != "cases":
            check.walk(key, value, 1)
    _header(check, document)
    functions: dict[str, Any] = document["functions"] if isinstance(document.get("functions"), dict) else {}
    flags: dict[str, Any] = document["flags"] if isinstance(document.get("flags"), dict) else {}
    if "cases" not in document:
        return check.problems[:_MAX_PROBLEMS]
    cases = document["cases"]
    if not isinstance(cases, list) or not cases:
        check.add(
            "cases", f"must be a non-empty array, got {_kind(cases) if cases != [] else 'an empty one'}"
        )
        return check.problems[:_MAX_PROBLEMS]
    seen: set[str] = set()
    for index, case in enumerate(cases):
        name = case.get("id") if isinstance(case, dict) else None
        place = f"case {name!r}" if isinstance(name, str) and name else f"cases[{index}]"
        check.walk(place, case, 2)
        _case(check, place, case, functions, flags)
        if isinstance(name, str):
            if name in seen:
                check.add(place, "the id occurs twice in this file")
            seen.add(name)
        if len(check.problems) >= _MAX_PROBLEMS:
            break
    return check.problems[:_MAX_PROBLEMS]


def _header(check: _Checker, document: dict[str, Any]) -> None:
    if "file" in document:
        check.string("file", document["file"], _FILE)
    if "title" in document:
        check.string("title", document["title"])
    if "spec" in document and check.fields("spec", document["spec"], ("paper", "implementation", "version")):
        spec = document["spec"]
        for key in ("paper", "version"):
            if key in spec:
                check.string(f"spec.{key}", spec[key])
        if spec.get("implementation", "refimpl") != "refimpl":
            check.add("spec.implementation", f"must be 'refimpl', got {spec['implementation']!r}")
    if "generator" in document and check.fields("generator", document["generator"], ("name", "version")):
        generator = document["generator"]
        if "name" in generator:
            check.string("generator.name", generator["name"])
        version = generator.get("version", 1)
        if not _is_int(version) or version < 1:
            check.add("generator.version", f"must be an integer >= 1, got {_kind(version)} {version!r}")
    if "notes" in document:
        check.strings("notes", document["notes"])
    if "verdicts" in document and check.fields("verdicts", document["verdicts"], _VERDICTS):
        for verdict, text in document["verdicts"].items():
            check.string(f"verdicts.{verdict}", text)
    if "functions" in document:
        functions = check.mapping("functions", document["functions"], _FUNCTION)
        if isinstance(document["functions"], dict) and not functions:
            check.add("functions", "must define at least one function")
        for name, function in functions.items():
            _function(check, f"functions.{name}", function)
    if "flags" in document:
        for name, flag in check.mapping("flags", document["flags"], _FLAG).items():
            if check.fields(f"flags.{name}", flag, ("description", "ambiguities")):
                if "description" in flag:
                    check.string(f"flags.{name}.description", flag["description"])
                if "ambiguities" in flag:
                    check.strings(f"flags.{name}.ambiguities", flag["ambiguities"], _AMBIGUITY, nonempty=True)
    if "tolerances" in document:
        _tolerances(check, document["tolerances"])


def _function(check: _Checker, place: str, function: Any) -> None:
    if not check.fields(place, function, ("equation", "arguments", "returns")):
        return
    for key in ("equation", "returns"):
        if key in function:
            check.string(f"{place}.{key}", function[key])
    if "arguments" in function:
        for argument, text in check.mapping(f"{place}.arguments", function["arguments"], ".*").items():
            check.string(f"{place}.arguments.{argument}", text)


def _tolerances(check: _Checker, tolerances: Any) -> None:
    if not check.fields("tolerances", tolerances, ("rtol", "atol", "rule")):
        return
    if "rule" in tolerances:
        check.string("tolerances.rule", tolerances["rule"])
    for key, bound in (("rtol", RTOL_MAX), ("atol", ATOL_MAX)):
        if key not in tolerances:
            continue
        value = tolerances[key]
        if not _is_number(value):
            check.add(f"tolerances.{key}", f"must be a number, got {_kind(value)}")
        elif not 0 <= value <= bound:
            check.add(f"tolerances.{key}", f"must lie in [0, {bound:g}], got {value!r}")


def _case(check: _Checker, place: str, case: Any, functions: dict[str, Any], flags: dict[str, Any]) -> None:
    if not check.fields(place, case, _CASE, ("output", "error", "alternatives")):
        return
    if "id" in case:
        check.string(f"{place}: id", case["id"], _ID)
    function = case.get("function")
    if "function" in case:
        check.string(f"{place}: function", function)
    if isinstance(function, str) and function not in functions:
        check.add(place, f"its function {function!r} is not defined in the header's 'functions'")
    if "comment" in case:
        check.string(f"{place}: comment", case["comment"])
    case_flags = case.get("flags", [])
    if "flags" in case:
        check.strings(f"{place}: flags", case_flags)
    if isinstance(case_flags, list):
        names = [flag for flag in case_flags if isinstance(flag, str)]
        if len(set(names)) < len(names):
            check.add(f"{place}: flags", "lists a flag twice")
        for flag in names:
            if flag not in flags:
                check.add(f"{place}: flags", f"the flag {flag!r} is not defined in the header's 'flags'")
    if "inputs" in case and not isinstance(case["inputs"], dict):
        check.add(f"{place}: inputs", f"must be an object, got {_kind(case['inputs'])}")
    if "error" in case:
        check.error(f"{place}: error", case["error"])
    if "alternatives" in case:
        _alternatives(check, f"{place}: alternatives", case["alternatives"])
    _verdict(check, place, case)


def _alternatives(check: _Checker, place: str, alternatives: Any) -> None:
    if not isinstance(alternatives, list) or not alternatives:
        check.add(place, f"must be a non-empty array, got {_kind(alternatives)}")
        return
    for index, outcome in enumerate(alternatives):
        where = f"{place}[{index}]"
        if not isinstance(outcome, dict) or len(outcome) != 1:
            check.add(where, "must be an object with exactly one of 'output' and 'error'")
        elif "error" in outcome:
            check.error(f"{where}.error", outcome["error"])
        elif "output" not in outcome:
            check.add(where, f"unknown field {next(iter(outcome))!r}")


def _verdict(check: _Checker, place: str, case: dict[str, Any]) -> None:
    verdict = case.get("verdict")
    has = {key for key in ("output", "error", "alternatives") if key in case}
    if verdict == "valid":
        if "output" not in has:
            check.add(place, "a valid case without 'output'")
        for key in sorted(has - {"output"}):
            check.add(place, f"a valid case must not have {key!r}")
    elif verdict == "invalid":
        if "error" not in has:
            check.add(place, "an invalid case without 'error'")
        for key in sorted(has - {"error"}):
            check.add(place, f"an invalid case must not have {key!r}")
    elif verdict == "acceptable":
        if "alternatives" not in has:
            check.add(place, "an acceptable case without 'alternatives'")
        if len(has & {"output", "error"}) != 1:
            check.add(place, "an acceptable case must have exactly one of 'output' and 'error'")
    elif "verdict" in case:
        check.add(f"{place}: verdict", f"must be one of {', '.join(_VERDICTS)}, got {verdict!r}")
