"""The CLI subcommands ``refimpl vectors generate DIR`` and ``refimpl conformance --adapter ...``.

:func:`register` adds both to the ``refimpl`` parser; each sets ``handler`` to a function taking the
parsed ``argparse.Namespace`` and returning the exit status (see :func:`cmd_conformance`).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
import shlex
import stat
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from ..files import open_regular, printable, write_file
from .coverage import SHIPPED, coverage_problem, expand_require, unmatched_methods
from .generate import write_vectors
from .harness import DEFAULT_TIMEOUT, MAX_TIMEOUT, VERDICTS, Runner, read_patterns
from .reproduction import failure_text
from .results import REPORT_SCHEMA, Result, summarise
from .stdio import Command, FactoryError
from .vector_schema import VectorFileError, one_line
from .vectors import load_vectors

__all__ = ["cmd_conformance", "cmd_vectors_generate", "register"]

_FORMATTER = argparse.RawDescriptionHelpFormatter


def register(subparsers: Any) -> None:
    """Add ``vectors`` (with ``generate``) and ``conformance`` to an ``add_subparsers()`` object."""
    vectors = subparsers.add_parser(
        "vectors",
        help="write the conformance vectors",
        description="Conformance vectors: versioned JSON files any language can read (docs/conformance.md).",
        formatter_class=_FORMATTER,
    )
    actions = vectors.add_subparsers(dest="vectors_command", required=True, metavar="ACTION")
    generate = actions.add_parser(
        "generate",
        help="write every vector file and the schema into DIR",
        description="Write the vectors (expected outcomes computed by refimpl) and schema.json into DIR.",
        epilog="example:\n  refimpl vectors generate build/vectors",
        formatter_class=_FORMATTER,
    )
    generate.add_argument("directory", metavar="DIR", help="output directory (created if missing)")
    generate.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds other files (they are kept; refimpl's own names are replaced)",
    )
    generate.set_defaults(handler=cmd_vectors_generate)

    conformance = subparsers.add_parser(
        "conformance",
        help="check an implementation against the vectors through its adapter",
        description="Run every vector case through an adapter and report pass / fail / skip per case.\n"
        "Exit status: 0 a case was verified and every case that ran passed, 1 a case failed (or timed\n"
        "out), 2 nothing was verified (xfail and skip verify nothing), a requirement was not met, or the\n"
        "run could not start; 130 interrupted.",
        epilog="examples:\n"
        "  refimpl conformance --adapter refimpl.conformance.adapter:ReferenceAdapter --require shipped\n"
        "  refimpl conformance --adapter mypkg.adapter:make --skip skip.txt --report r.json\n"
        "  refimpl conformance --adapter ./my_adapter.py:Adapter --require all --only valid\n"
        '  refimpl conformance --command "node my_adapter.js" --require num_subenvironments,asrp_action',
        formatter_class=_FORMATTER,
    )
    which = conformance.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--adapter",
        metavar="MODULE:FACTORY",
        help="factory of a Python adapter: a module (installed, on PYTHONPATH or in the current folder) "
        "or a .py file path",
    )
    which.add_argument(
        "--command",
        metavar="COMMAND",
        help="an adapter in any language: a command (split as a shell would) that speaks the stdio "
        "protocol of docs/conformance.md",
    )
    conformance.add_argument("--skip", metavar="FILE", help="patterns of cases not to run (ids or flag:NAME)")
    conformance.add_argument("--xfail", metavar="FILE", help="patterns of cases expected to fail")
    conformance.add_argument(
        "--only",
        metavar="VERDICT[,VERDICT]",
        type=parse_verdicts,
        default=(),
        help="run only cases of these verdicts",
    )
    conformance.add_argument(
        "--require",
        metavar="FUNCTION[,FUNCTION]",
        type=parse_names,
        action="append",
        default=[],
        help="fail unless every case of these functions was verified (apart from those skipped on purpose); "
        f"'all' (every function of the vectors) or '{SHIPPED}' (every case shipped with this version)",
    )
    conformance.add_argument(
        "--timeout",
        metavar="SECONDS",
        type=parse_seconds,
        default=DEFAULT_TIMEOUT,
        help=f"time limit per case (default {DEFAULT_TIMEOUT:g}; at most {MAX_TIMEOUT:g}; 0 for none)",
    )
    conformance.add_argument("--report", metavar="FILE", help="write the JSON report here (kept up to date)")
    conformance.add_argument(
        "--vectors", metavar="DIR", help="vector directory (default: the shipped vectors)"
    )
    conformance.add_argument(
        "--strict-messages", action="store_true", help="also match error messages to refimpl's wording"
    )
    conformance.set_defaults(handler=cmd_conformance)


def parse_names(text: str) -> tuple[str, ...]:
    """Comma-separated names (``--require``, ``--only``); shared by the CLI and the pytest plugin."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: give one or more names separated by commas")
    return names


def parse_verdicts(text: str) -> tuple[str, ...]:
    """Comma-separated verdicts for ``--only``, each one of ``VERDICTS``."""
    names = parse_names(text)
    for name in names:
        if name not in VERDICTS:
            raise argparse.ArgumentTypeError(f"{name!r}: must be one of {', '.join(VERDICTS)}")
    return names


def parse_seconds(text: str) -> float | None:
    """A per-case time limit in seconds; 0 means none (returned as ``None``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a number of seconds") from None
    if not 0 <= value <= MAX_TIMEOUT or math.isnan(value):
        raise argparse.ArgumentTypeError(f"{text!r}: must be between 0 (no limit) and {MAX_TIMEOUT:g} s")
    return value or None


def parse_command(text: str) -> Command:
    """The adapter command of ``--command`` (split as a POSIX shell splits words)."""
    try:
        argv = tuple(shlex.split(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: cannot be split into words ({exc})") from None
    if not argv:
        raise argparse.ArgumentTypeError(f"{text!r}: names no program")
    return Command(argv, text)


def cmd_vectors_generate(args: argparse.Namespace) -> int:
    """Handler of ``refimpl vectors generate DIR``."""
    paths = write_vectors(args.directory, force=args.force)
    print(f"wrote {len(paths)} files to {printable(args.directory)}")
    return 0


class _ReportFile:
    """The JSON report of a run, rewritten as cases finish (at most every ``_EVERY`` seconds, and at the
    end): a valid document throughout, ``partial`` until the run has finished."""

    _EVERY = 0.2

    def __init__(self, args: argparse.Namespace) -> None:
        self.path = Path(args.report) if args.report else None
        self.stream = self.path is not None and _report_target(self.path)
        self.results: list[Result] = []
        self.written = 0.0
        self.document: dict[str, Any] = {
            "schema": REPORT_SCHEMA,
            "adapter": args.adapter or args.command,
            "vectors": args.vectors,
            "strict_messages": args.strict_messages,
            "timeout": args.timeout,
            "only": list(args.only),
            "require": [name for names in args.require for name in names],
            "partial": True,
            "outcome": "running",
            "reason": "",
            "problems": [],
            "total": 0,
            "methods": [],
            "unmatched_methods": [],
        }
        self.write()

    def add(self, result: Result) -> None:
        self.results.append(result)
        if time.monotonic() - self.written >= self._EVERY:
            self.write()

    def finish(self, outcome: str, reason: str, *, partial: bool = False) -> None:
        self.document.update(outcome=outcome, reason=reason, partial=partial)
        self.write(final=True)

    def write(self, final: bool = False) -> None:
        if self.path is None:
            return
        document = self.document | {
            "summary": summarise(self.results),
            "cases": [result.to_dict() for result in self.results],
        }
        data = (json.dumps(document, indent=1) + "\n").encode("utf-8")
        if self.stream:  # a device or pipe: written once, at the end
            if final:
                _write_stream(self.path, data)
            return
        write_file(self.path, data, replace=_is_report, fsync=final)
        self.written = time.monotonic()


_REPORT_MARK = b'"schema": "refimpl-conformance-report/'


def _is_report(path: Path) -> bool:
    """Whether ``path`` is a regular file (not a link) that is empty or a report refimpl wrote."""
    if path.is_symlink() or not path.is_file():
        return False
    with open_regular(path) as handle:
        head = handle.read(256)
    return head == b"" or _REPORT_MARK in head


def _report_target(path: Path) -> bool:
    """Check ``--report`` before any work (A-267); True if it is a stream (a pipe or a terminal, also
    through a link such as /dev/stdout), written once at the end, False for a file refimpl replaces."""
    shown = f"--report={printable(path)!r}"
    if not os.path.lexists(path):
        return False
    with contextlib.suppress(OSError):
        if stat.S_ISFIFO(path.stat().st_mode) or stat.S_ISCHR(path.stat().st_mode):
            return True
    if path.is_symlink():
        raise ValueError(f"{shown}: is a link; refimpl never writes through one (give the file's own path)")
    if not _is_report(path):
        raise ValueError(f"{shown}: exists and is not a refimpl report; refimpl replaces only its reports")
    return False


def _write_stream(path: Path, data: bytes) -> None:
    """Write ``data`` to a pipe or terminal; a pipe that nobody reads is an error, not a wait."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OSError(exc.errno, "a pipe that nobody reads", str(path)) from None
        raise
    try:
        os.set_blocking(fd, True)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
    finally:
        os.close(fd)


def _error(report: _ReportFile | None, reason: str, status: int = 2, outcome: str = "error") -> int:
    print(f"refimpl: error: {one_line(reason)}", file=sys.stderr)
    if report is not None:
        report.finish(outcome, one_line(reason), partial=outcome == "interrupted")
    return status


def cmd_conformance(args: argparse.Namespace) -> int:
    """Handler of ``refimpl conformance``: print failures and a summary, keep the report up to date.

    Exit status 0 when every case that ran passed, 1 when a case failed, 2 when nothing was checked,
    a required function was not covered or the run could not start, 130 when interrupted; every
    non-zero status comes with one line on stderr, and the report (if any) says what happened.
    """
    try:
        report = _ReportFile(args)
    except OSError as exc:
        return _error(None, f"--report={args.report!r}: cannot be written ({exc.strerror or exc})")
    except ValueError as exc:
        return _error(None, str(exc))
    try:
        return _run(args, report)
    except KeyboardInterrupt:
        done, total = len(report.results), report.document["total"]
        return _error(report, f"interrupted after {done} of {total} cases", 130, "interrupted")
    except BaseException as exc:  # a bug: the report still says the run did not finish
        report.finish(
            "error", f"the harness failed: {type(exc).__name__}: {one_line(str(exc))}", partial=True
        )
        raise


def _run(args: argparse.Namespace, report: _ReportFile) -> int:
    try:
        skip, xfail = read_patterns(args.skip), read_patterns(args.xfail)
    except OSError as exc:
        return _error(report, f"cannot read a pattern file: {exc.filename}: {exc.strerror or exc}")
    except ValueError as exc:  # not a regular file, too large, not UTF-8
        return _error(report, f"cannot read a pattern file: {exc}")
    try:
        adapter: str | Command = args.adapter or parse_command(args.command)
    except argparse.ArgumentTypeError as exc:
        return _error(report, f"--command={exc}")
    try:
        cases = load_vectors(args.vectors)
    except VectorFileError as exc:
        report.document["problems"] = list(exc.problems)
        return _error(report, str(exc))
    except ValueError as exc:
        return _error(report, str(exc))
    functions = {case.function for case in cases}
    try:
        require = expand_require([name for names in args.require for name in names], functions)
    except ValueError as exc:
        return _error(report, f"--{exc}")
    report.document["total"] = len(cases)
    options = {"skip": skip, "xfail": xfail, "only": args.only, "strict_messages": args.strict_messages}
    try:
        runner = Runner(adapter, timeout=args.timeout, vectors=args.vectors, **options)
    except FactoryError as exc:
        return _error(report, str(exc))
    with runner:
        unmatched = unmatched_methods(runner.methods, functions)
        report.document.update(methods=list(runner.methods), unmatched_methods=unmatched)
        if unmatched:
            print(f"note: the adapter's public methods {', '.join(unmatched)} match no vector function")
        for case in cases:
            result = runner.run(case)
            report.add(result)
            if result.status == "fail":
                print(failure_text(result, runner.name, args.vectors), flush=True)
    return _conclude(report, require, cases)


def _conclude(report: _ReportFile, require: list[str], cases: list[Any]) -> int:
    results = report.results
    skipped = Counter(result.message for result in results if result.status == "skip")
    for reason, count in sorted(skipped.items()):
        print(f"skip {count}: {one_line(reason)}")
    summary = summarise(results)
    print("conformance: " + ", ".join(f"{count} {status}" for status, count in summary.items()))
    if summary["fail"]:
        failed = [result.case.id for result in results if result.status == "fail"]
        ran = len(results) - summary["skip"]
        listed = ", ".join(failed[:3]) + (", ..." if len(failed) > 3 else "")
        reason = f"{len(failed)} of {ran} cases that ran failed ({listed})"
        print(f"refimpl: conformance failed: {reason}", file=sys.stderr)
        report.finish("failed", reason)
        return 1
    problem = coverage_problem(results, require, cases)
    if problem is not None:
        unmatched, methods = report.document["unmatched_methods"], report.document["methods"]
        if unmatched and len(unmatched) == len(methods):  # the adapter implements no function at all
            problem += f"; the adapter's methods {', '.join(unmatched)} match no vector function"
        return _error(report, problem, outcome="not-checked")
    report.finish("passed", "")
    return 0
