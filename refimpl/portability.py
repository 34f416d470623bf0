"""One machine standing in for many: refimpl's results under every BLAS kernel and SIMD path this CPU runs.

A-263 makes every product refimpl computes independent of the BLAS kernel, its thread count and numpy's
SIMD dispatch. This module checks it the way a user would see it: in child processes, each with its own
``OPENBLAS_CORETYPE`` / ``OPENBLAS_NUM_THREADS`` or ``NPY_DISABLE_CPU_FEATURES``, it runs
``refimpl vectors generate``, a short ``refimpl train`` and ``refimpl reproduce --json``, and compares
the bytes: the vectors with the shipped ones, everything else across the variants (and, on request, a
full-budget training with the shipped weights). Only the children's environment changes; the process
that runs the check keeps the one the machine set. ``refimpl portability`` is the command;
``tests/test_portability.py`` runs a small version of it; docs/determinism.md states the guarantee.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .conformance.vectors import VECTORS_DIR
from .policy_store import SHIPPED

__all__ = ["KERNELS", "REPORTED_AS", "Variant", "VariantResult", "check", "cpu_flags", "variants"]

KERNELS: dict[str, frozenset[str]] = {
    "SkylakeX": frozenset({"avx512f", "avx512cd", "avx512bw", "avx512dq", "avx512vl"}),
    "Haswell": frozenset({"avx2", "fma"}),
    "Sandybridge": frozenset({"avx"}),
    "Prescott": frozenset({"pni"}),  # SSE3 ("pni" in /proc/cpuinfo)
}
"""OpenBLAS's x86-64 kernels this check tries, with the CPU flags each one needs."""
REPORTED_AS = {"Prescott": "Katmai"}
"""Kernels OpenBLAS reports under another core name (its dynamic builds run Prescott as Katmai)."""

THREADS = (1, 2)


@dataclass(frozen=True)
class Variant:
    """One child environment: a name and the variables set on top of the machine's environment."""

    name: str
    env: dict[str, str]


@dataclass
class VariantResult:
    """What one variant's children produced: the kernel OpenBLAS reported and a digest per product."""

    variant: Variant
    kernel: str
    digests: dict[str, str] = field(default_factory=dict)


def cpu_flags(cpuinfo: str | None = None) -> frozenset[str]:
    """The CPU's feature flags from ``/proc/cpuinfo`` (empty where there is none)."""
    if cpuinfo is None:
        path = Path("/proc/cpuinfo")
        cpuinfo = path.read_text() if path.is_file() else ""
    for line in cpuinfo.splitlines():
        if line.startswith("flags"):
            return frozenset(line.partition(":")[2].split())
    return frozenset()


def _numpy_dispatch_features() -> list[str]:
    """numpy's dispatch targets this CPU runs (``NPY_DISABLE_CPU_FEATURES`` turns them off)."""
    umath = importlib.import_module("numpy._core._multiarray_umath")
    return [name for name in umath.__cpu_dispatch__ if umath.__cpu_features__.get(name)]


def variants(flags: frozenset[str] | None = None) -> tuple[list[Variant], list[str]]:
    """The variants this machine can run and, for each kernel it cannot, the reason it is skipped."""
    flags = cpu_flags() if flags is None else flags
    chosen, skipped = [Variant("machine default", {})], []
    x86 = platform.machine().lower() in ("x86_64", "amd64")
    for kernel, needs in KERNELS.items():
        if not x86:
            skipped.append(f"{kernel}: an x86-64 kernel, and this CPU is {platform.machine()}")
        elif not needs <= flags:
            skipped.append(f"{kernel}: the CPU lacks {', '.join(sorted(needs - flags))}")
        else:
            for threads in THREADS:
                env = {"OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": str(threads)}
                chosen.append(Variant(f"{kernel}, {threads} thread{'s' * (threads > 1)}", env))
    features = _numpy_dispatch_features()
    if features:
        chosen.append(Variant("numpy baseline SIMD only", {"NPY_DISABLE_CPU_FEATURES": " ".join(features)}))
    else:
        skipped.append("NPY_DISABLE_CPU_FEATURES: numpy runs no dispatched SIMD path on this CPU")
    return chosen, skipped


_KERNEL_PROBE = (
    "import numpy, threadpoolctl\n"
    "info = [i for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas']\n"
    "print(info[0]['architecture'] if info else 'no OpenBLAS')"
)


def _run(argv: list[str], env: dict[str, str]) -> bytes:
    done = subprocess.run(argv, env=env, capture_output=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv[2:])} exited {done.returncode}: {done.stderr.decode()[-500:]}")
    return done.stdout


def _folder_digest(folder: Path) -> str:
    """One sha256 over every file's name and bytes, in name order."""
    digest = hashlib.sha256()
    for path in sorted(folder.iterdir()):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _kernel(env: dict[str, str]) -> str:
    try:
        return _run([sys.executable, "-c", _KERNEL_PROBE], env).decode().strip()
    except RuntimeError:
        return "unknown (install threadpoolctl to see it)"


def _run_variant(variant: Variant, budget: int, missions: int, full: bool, scratch: Path) -> VariantResult:
    env = os.environ | variant.env
    refimpl = [sys.executable, "-m", "refimpl"]
    result = VariantResult(variant, _kernel(env))
    _run([*refimpl, "vectors", "generate", str(scratch / "vectors")], env)
    result.digests["vectors"] = _folder_digest(scratch / "vectors")
    _run([*refimpl, "train", "--budget", str(budget), "--out", str(scratch / "train")], env)
    result.digests["training"] = _folder_digest(scratch / "train")
    table = _run(
        [*refimpl, "reproduce", "--missions", str(missions), "--json", "--out", str(scratch / "f")], env
    )
    result.digests["table"] = hashlib.sha256(table).hexdigest()
    if full:
        _run([*refimpl, "train", "--out", str(scratch / "full")], env)
        result.digests["full training"] = _folder_digest(scratch / "full")
    return result


def check(
    chosen: Iterable[Variant],
    *,
    budget: int = 30_000,
    missions: int = 1_000,
    full: bool = False,
    report: Callable[[VariantResult], None] | None = None,
) -> tuple[list[VariantResult], list[str]]:
    """Run every variant's children; return their results and the disagreements (empty when all agree).

    The vectors must equal the shipped ones, the full training (``full=True``) the shipped weights, and
    every other product must be the same bytes in every variant.
    """
    results: list[VariantResult] = []
    expected = {"vectors": _folder_digest(VECTORS_DIR)}
    if full:
        expected["full training"] = _folder_digest(SHIPPED)
    for variant in chosen:
        with tempfile.TemporaryDirectory(prefix="refimpl-portability-") as scratch:
            results.append(_run_variant(variant, budget, missions, full, Path(scratch)))
        if report is not None:
            report(results[-1])
    problems = []
    for result in results:
        asked = result.variant.env.get("OPENBLAS_CORETYPE")
        known = not result.kernel.startswith("unknown")  # without threadpoolctl nobody can tell
        if (
            asked
            and known
            and result.kernel.lower() not in (asked.lower(), REPORTED_AS.get(asked, asked).lower())
        ):
            problems.append(f"{result.variant.name}: OpenBLAS ran the {result.kernel} kernel, not {asked}")
    for product in results[0].digests if results else ():
        reference = expected.get(product, results[0].digests[product])
        source = "the shipped files" if product in expected else results[0].variant.name
        for result in results:
            if result.digests[product] != reference:
                problems.append(f"{product}: {result.variant.name} differs from {source}")
    return results, problems


def _print_result(result: VariantResult) -> None:
    digests = "  ".join(f"{name} {digest[:12]}" for name, digest in result.digests.items())
    print(f"{result.variant.name:<26} kernel {result.kernel:<12} {digests}", flush=True)


def cmd_portability(args: argparse.Namespace) -> int:
    """``refimpl portability``: run the check, print a line per variant and the verdict."""
    chosen, skipped = variants()
    for reason in skipped:
        print(f"skipped: {reason}")
    _, problems = check(
        chosen, budget=args.budget, missions=args.missions, full=args.full, report=_print_result
    )
    for problem in problems:
        print(f"DIFFERS: {problem}")
    verdict = "the same bytes under every variant" if not problems else f"{len(problems)} disagreement(s)"
    print(f"{len(chosen)} variants: {verdict}")
    return 1 if problems else 0


def register(subparsers: Any) -> None:
    """Add ``portability`` to an ``add_subparsers()`` object."""
    parser = subparsers.add_parser(
        "portability",
        help="check that every result is the same bytes under every BLAS kernel this CPU runs",
        description="In child processes, one per OpenBLAS kernel this CPU can run (OPENBLAS_CORETYPE)\n"
        "with 1 and 2 threads and one with numpy's SIMD paths off (NPY_DISABLE_CPU_FEATURES), regenerate\n"
        "the vectors, train briefly and evaluate Table I, then compare the bytes (A-263,\n"
        "docs/determinism.md). Exit status 0 when every variant agrees (and the vectors equal the shipped\n"
        "ones), 1 otherwise.",
        epilog="examples:\n  refimpl portability\n  refimpl portability --full   # also the full training",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--budget", type=int, default=30_000, help="agent transitions of the short training")
    parser.add_argument("--missions", type=int, default=1_000, help="missions per Table I row")
    parser.add_argument(
        "--full",
        action="store_true",
        help="also train at the full budget and compare with the shipped weights",
    )
    parser.set_defaults(handler=cmd_portability)
