"""Writing the vector files: each file's header, its cases (:mod:`.cases`), canonical bytes.

Each function's ``equation`` in a header is its place in the index of the paper (:mod:`refimpl.paper`).

``refimpl vectors generate DIR`` calls :func:`write_vectors`. The output depends only on the refimpl
version and the cases, so regenerating gives identical bytes (a test checks the shipped files).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .. import __version__
from .._validation import fail
from ..files import always, open_regular, printable, write_file
from ..paper import entry_of_vector
from .cases import FILES, FLAGS, VectorFile
from .neutral import check_language_neutral
from .ties import check_ties
from .vectors import SCHEMA_FILE, SCHEMA_NAME, VECTORS_DIR, dumps, load_vectors

__all__ = ["ATOL", "GENERATOR_VERSION", "PAPER", "RTOL", "build_files", "files_table", "write_vectors"]

GENERATOR_VERSION = 6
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
    with open_regular(VECTORS_DIR / SCHEMA_FILE) as handle:
        texts[SCHEMA_FILE] = handle.read().decode("utf-8")
    return texts


_MARKS = (b'"schema": "refimpl-conformance-vectors/', b'"$id": "urn:refimpl:conformance-vectors:')


def _is_ours(path: Path) -> bool:
    """Whether ``path`` is a regular file (not a link) that refimpl's generator wrote: a vector file or the
    schema, known by its header."""
    if path.is_symlink() or not path.is_file():
        return False
    try:
        head = _read_head(path)
    except (OSError, ValueError):
        return False
    return any(mark in head for mark in _MARKS)


def _read_head(path: Path, size: int = 512) -> bytes:
    """The first ``size`` bytes of the regular file ``path``."""
    with open_regular(path) as handle:
        return handle.read(size)


def _check_folder(folder: Path, names: list[str], force: bool) -> None:
    """Refuse, before any work, a ``folder`` the vectors may not be written into (A-266): a file or a
    link, or, without ``force``, a non-empty folder that is not a vector set (every entry one of the
    generator's files, written by it); with ``force`` the generator's names are replaced (a link as a
    name, never through it) and every other entry is left alone."""
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        fail("directory", printable(folder), "is a file or a link, not a folder for the vectors")
    if force or not folder.is_dir():
        return
    entries = sorted(os.listdir(folder))
    foreign = [name for name in entries if name not in names or not _is_ours(folder / name)]
    if foreign:
        fail("directory", printable(folder), f"holds files that are not refimpl's vectors "
             f"({', '.join(map(printable, foreign[:3]))}{' …' if len(foreign) > 3 else ''}); refimpl writes "
             "only into an empty folder or a vector set: give --force (force=True) to write its files beside "
             "them")  # fmt: skip


def write_vectors(directory: str | Path, *, force: bool = False) -> list[Path]:
    """Write every vector file and the schema into ``directory`` (created if missing); return the paths.

    A non-empty folder that is not a vector set is refused unless ``force``; each file is written by
    :func:`refimpl.files.write_file` (atomically, never through a link, A-261, A-266)."""
    if isinstance(directory, bool) or not isinstance(directory, (str, Path)):
        fail("directory", directory, "must be a str or pathlib.Path", TypeError)
    if not isinstance(force, bool):
        fail("force", force, "must be True or False", TypeError)
    folder = Path(directory)
    names = [f"{spec.name}.json" for spec in FILES] + [SCHEMA_FILE]
    _check_folder(folder, names, force)
    texts = build_files()
    folder.mkdir(parents=True, exist_ok=True)
    replace = always if force else _is_ours
    return [write_file(folder / name, text.encode("utf-8"), replace=replace) for name, text in texts.items()]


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
