"""Writing the vector files: each file's header, its cases (:mod:`.cases`), canonical bytes.

Each function's ``equation`` in a header is its place in the index of the paper (:mod:`refimpl.paper`).

``refimpl vectors generate DIR`` calls :func:`write_vectors`. The output depends only on the refimpl
version and the cases, so regenerating gives identical bytes (a test checks the shipped files).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .. import __version__
from .._validation import fail
from ..paper import entry_of_vector
from .cases import FILES, FLAGS, VectorFile
from .neutral import check_language_neutral
from .ties import check_ties
from .vectors import SCHEMA_FILE, SCHEMA_NAME, VECTORS_DIR, dumps, load_vectors

__all__ = ["ATOL", "GENERATOR_VERSION", "PAPER", "RTOL", "build_files", "files_table", "write_vectors"]

GENERATOR_VERSION = 4
PAPER = "Extending Decision-Making Policies in Partially Observable Environments for Active Perception"
RTOL, ATOL = 1e-9, 1e-12
TOLERANCE_RULE = (
    "a float output matches when |actual - expected| <= atol + rtol * |expected|; "
    "integers, booleans, strings and null must match exactly (A-102)"
)
VERDICTS = {
    "valid": "the input is in the paper's domain and the output is the only answer",
    "invalid": "the input is outside the domain: the implementation must reject it with the error (A-100)",
    "acceptable": "the paper allows more than one outcome: the given one (refimpl's) or any of "
    "'alternatives' conforms (A-101)",
}


def _document(spec: VectorFile) -> dict[str, Any]:
    cases = spec.cases()
    used = sorted({flag for case in cases for flag in case["flags"]})
    return {
        "schema": SCHEMA_NAME,
        "file": spec.name,
        "title": spec.title,
        "spec": {"paper": PAPER, "implementation": "refimpl", "version": __version__},
        "generator": {"name": "refimpl.conformance.generate", "version": GENERATOR_VERSION},
        "notes": list(spec.notes),
        "verdicts": VERDICTS,
        "functions": {
            name: {"equation": entry_of_vector(name).place, "arguments": f.arguments, "returns": f.returns}
            for name, f in spec.functions.items()
        },
        "flags": {
            flag: {"description": FLAGS[flag][0], "ambiguities": list(FLAGS[flag][1])} for flag in used
        },
        "tolerances": {"rtol": RTOL, "atol": ATOL, "rule": TOLERANCE_RULE},
        "cases": cases,
    }


def build_files() -> dict[str, str]:
    """The text of every vector file by file name (``<name>.json``), and of ``schema.json``; every file
    is checked to mean the same in every language (:mod:`.neutral`) and to flag every tie its outcomes
    depend on (:mod:`.ties`)."""
    documents = {f"{spec.name}.json": _document(spec) for spec in FILES}
    texts = {name: dumps(document) for name, document in documents.items()}
    for name, text in texts.items():
        check_ties(name, documents[name]["cases"])
        check_language_neutral(name, text)
    texts[SCHEMA_FILE] = (VECTORS_DIR / SCHEMA_FILE).read_text(encoding="utf-8")
    return texts


def write_vectors(directory: str | Path) -> list[Path]:
    """Write every vector file and the schema into ``directory`` (created if missing); return the paths."""
    if isinstance(directory, bool) or not isinstance(directory, (str, Path)):
        fail("directory", directory, "must be a str or pathlib.Path", TypeError)
    folder = Path(directory)
    if folder.exists() and not folder.is_dir():
        fail("directory", str(folder), "must be a directory")
    texts = build_files()
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in texts.items():
        path = folder / name
        path.write_text(text, encoding="utf-8", newline="\n")
        paths.append(path)
    return paths


def files_table(directory: str | Path | None = None) -> str:
    """The table of docs/conformance.md: per vector file and function its place and its case counts."""
    rows = ["| file | function | paper | cases |", "|---|---|---|---|"]
    cases = load_vectors(directory)
    for spec in FILES:
        for index, function in enumerate(spec.functions):
            verdicts = [case.verdict for case in cases if case.function == function]
            parts = [f"{verdicts.count(v)} {v}" for v in ("valid", "acceptable", "invalid") if v in verdicts]
            name = f"`{spec.name}.json`" if index == 0 else ""
            place = entry_of_vector(function).place
            rows.append(f"| {name} | `{function}` | {place} | {len(verdicts)} ({', '.join(parts)}) |")
    return "\n".join(rows) + "\n"
