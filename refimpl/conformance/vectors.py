"""The vector files: their layout on disk, reading them, and writing them byte for byte.

A vector file is one JSON object (schema ``schema.json`` beside the files, draft 2020-12): a header that
names the schema, the spec (the paper and the refimpl version), the generator and its version, every
function the cases call (with its equation), every flag (with the ambiguity-register ids it stands for)
and the float tolerances; then the cases. A case's identity is (file, generator version, id).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from .._validation import fail
from .vector_schema import SCHEMA_NAME, VectorFileError, check_document, read_document

__all__ = [
    "SCHEMA_FILE",
    "SCHEMA_NAME",
    "VECTORS_DIR",
    "Case",
    "VectorFileError",
    "dumps",
    "load_case",
    "load_file",
    "load_vectors",
    "vector_paths",
]

SCHEMA_FILE = "schema.json"
VECTORS_DIR = Path(__file__).resolve().parent / "vectors"
"""The vectors shipped with the package."""

Verdict = Literal["valid", "invalid", "acceptable"]


@dataclass(frozen=True)
class Case:
    """One case of a vector file, with what the harness needs from its file's header.

    ``expected`` is ``{"output": value}`` or ``{"error": {"type", "argument", "match"}}``;
    ``alternatives`` lists further outcomes of the same form that an ``acceptable`` case allows.
    """

    file: str
    id: str
    function: str
    equation: str
    comment: str
    flags: tuple[str, ...]
    inputs: dict[str, Any]
    verdict: Verdict
    expected: dict[str, Any]
    alternatives: tuple[dict[str, Any], ...]
    rtol: float
    atol: float


def load_file(path: str | Path) -> list[Case]:
    """Read and check the cases of one vector file (see :mod:`.vector_schema`).

    Any problem raises :class:`.vector_schema.VectorFileError` (a ``ValueError``) listing each one on
    one line that names the file and the case.
    """
    path = Path(path)
    document = read_document(path)
    problems = check_document(document, f"path={str(path)!r}")
    if problems:
        raise VectorFileError(problems)
    return _cases(path, document)


def _cases(path: Path, document: dict[str, Any]) -> list[Case]:
    functions, tolerances = document["functions"], document["tolerances"]
    return [
        Case(
            file=path.name,
            id=raw["id"],
            function=raw["function"],
            equation=functions[raw["function"]]["equation"],
            comment=raw["comment"],
            flags=tuple(raw["flags"]),
            inputs=raw["inputs"],
            verdict=raw["verdict"],
            expected={key: raw[key] for key in ("output", "error") if key in raw},
            alternatives=tuple(raw.get("alternatives", ())),
            rtol=float(tolerances["rtol"]),
            atol=float(tolerances["atol"]),
        )
        for raw in document["cases"]
    ]


def vector_paths(directory: str | Path | None = None) -> list[Path]:
    """The vector files of ``directory`` (default: the shipped ones), sorted by name, schema excluded."""
    folder = VECTORS_DIR if directory is None else Path(directory)
    if not folder.is_dir():
        fail("directory", str(folder), "must be an existing directory of vector files")
    return sorted(p for p in folder.glob("*.json") if p.name != SCHEMA_FILE)


def load_vectors(directory: str | Path | None = None) -> list[Case]:
    """Every case of every vector file in ``directory`` (default: the shipped vectors), file by file.

    A directory without vector files, or a case id found in two files, raises ``VectorFileError``.
    """
    paths = vector_paths(directory)
    if not paths:
        where = str(VECTORS_DIR if directory is None else directory)
        raise VectorFileError([f"directory={where!r}: holds no vector files (*.json besides {SCHEMA_FILE})"])
    cases: list[Case] = []
    first: dict[str, str] = {}
    for path in paths:
        for case in load_file(path):
            if case.id in first:
                raise VectorFileError(
                    [f"path={str(path)!r}: case {case.id!r}: the id is also in {first[case.id]}"]
                )
            first[case.id] = path.name
            cases.append(case)
    return cases


def load_case(file: str, case_id: str, directory: str | Path | None = None) -> Case:
    """One case by file name and id, for reproducing a failure."""
    folder = VECTORS_DIR if directory is None else Path(directory)
    matches = [case for case in load_file(folder / file) if case.id == case_id]
    if not matches:
        fail("case_id", case_id, f"is not a case of {file}")
    return matches[0]


def dumps(value: Any) -> str:
    """Canonical text of a vector file: 1-space indents, lists of scalars on one line, floats by repr.

    Python's float repr is the shortest string that reads back to the same double, so every number
    round-trips exactly; NaN and infinities are refused (JSON has none).
    """
    return _dump(value, 0) + "\n"


_INLINE_TEXT = 100  # lists of strings longer than this are written one item per line


def _is_scalar(value: Any) -> bool:
    return not isinstance(value, (dict, list))


def _dump(value: Any, depth: int) -> str:
    if _is_scalar(value):
        return json.dumps(value, ensure_ascii=False, allow_nan=False)
    if isinstance(value, list) and all(_is_scalar(item) for item in value):
        inline = "[" + ", ".join(_dump(item, depth) for item in value) + "]"
        if len(inline) <= _INLINE_TEXT or not any(isinstance(item, str) for item in value):
            return inline
    if not value:
        return "{}" if isinstance(value, dict) else "[]"
    pad, inner = " " * depth, " " * (depth + 1)
    items: Iterable[str]
    if isinstance(value, dict):
        items = (f"{inner}{json.dumps(key)}: {_dump(item, depth + 1)}" for key, item in value.items())
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    items = (inner + _dump(item, depth + 1) for item in value)
    return "[\n" + ",\n".join(items) + "\n" + pad + "]"
