"""The CLI subcommands ``refimpl vectors generate DIR`` and ``refimpl conformance --adapter ...``.

:func:`register` adds both to the ``refimpl`` parser; each sets ``handler`` to a function taking the
parsed ``argparse.Namespace`` and returning the exit status (0 all passed, 1 some case failed).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

from .adapter import load_adapter
from .generate import write_vectors
from .harness import failure_text, read_patterns, run_cases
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
    generate.set_defaults(handler=cmd_vectors_generate)

    conformance = subparsers.add_parser(
        "conformance",
        help="check an implementation against the vectors through its adapter",
        description="Run every vector case through an adapter and report pass / fail / skip per case.",
        epilog="example:\n  refimpl conformance --adapter mypkg.adapter:make --skip skip.txt --report r.json",
        formatter_class=_FORMATTER,
    )
    conformance.add_argument(
        "--adapter", required=True, metavar="MODULE:FACTORY", help="factory of the adapter"
    )
    conformance.add_argument("--skip", metavar="FILE", help="patterns of cases not to run (ids or flag:NAME)")
    conformance.add_argument("--xfail", metavar="FILE", help="patterns of cases expected to fail")
    conformance.add_argument("--report", metavar="FILE", help="write the JSON report here")
    conformance.add_argument(
        "--vectors", metavar="DIR", help="vector directory (default: the shipped vectors)"
    )
    conformance.add_argument(
        "--strict-messages", action="store_true", help="also match error messages to refimpl's wording"
    )
    conformance.set_defaults(handler=cmd_conformance)


def cmd_vectors_generate(args: argparse.Namespace) -> int:
    """Handler of ``refimpl vectors generate DIR``."""
    paths = write_vectors(args.directory)
    print(f"wrote {len(paths)} files to {args.directory}")
    return 0


def cmd_conformance(args: argparse.Namespace) -> int:
    """Handler of ``refimpl conformance``: print failures and a summary, write the report, 1 on failure."""
    adapter = load_adapter(args.adapter)
    report = run_cases(
        adapter,
        load_vectors(args.vectors),
        adapter_name=args.adapter,
        skip=read_patterns(args.skip),
        xfail=read_patterns(args.xfail),
        strict_messages=args.strict_messages,
    )
    for result in report.results:
        if result.status == "fail":
            print(failure_text(result, args.adapter, args.vectors))
    skipped = Counter(result.message for result in report.results if result.status == "skip")
    for reason, count in sorted(skipped.items()):
        print(f"skip {count}: {reason}")
    print("conformance: " + ", ".join(f"{count} {status}" for status, count in report.summary.items()))
    if args.report:
        Path(args.report).write_text(json.dumps(report.to_dict(), indent=1) + "\n", encoding="utf-8")
    return 0 if report.ok else 1
