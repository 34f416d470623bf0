"""One CPU standing in for many (A-263, docs/determinism.md): the vectors, a short training and a Table I
are the same bytes under other BLAS kernels, thread counts and numpy SIMD paths.

Only the child processes change ``OPENBLAS_*`` / ``NPY_DISABLE_CPU_FEATURES``; this process keeps the
machine's environment. ``refimpl portability`` runs the full matrix (every kernel the CPU runs, 1 and 2
threads, the 30,000-transition training and 1,000 missions a row); this test runs a smaller one.
"""

from __future__ import annotations

import os
import platform

import pytest

from refimpl.portability import KERNELS, Variant, check, cpu_flags, variants

X86 = platform.machine().lower() in ("x86_64", "amd64")
FLAGS = cpu_flags()


def test_cpu_flags_are_read_from_cpuinfo():
    text = "processor : 0\nflags\t\t: fpu sse2 pni avx avx2 fma\nbugs : none\n"
    assert cpu_flags(text) == frozenset({"fpu", "sse2", "pni", "avx", "avx2", "fma"})
    assert cpu_flags("no flags line") == frozenset()


def test_a_kernel_the_cpu_cannot_run_is_skipped_with_its_reason():
    chosen, skipped = variants(frozenset({"pni", "avx", "avx2", "fma"}))
    names = [v.name for v in chosen]
    assert names[0] == "machine default" and chosen[0].env == {}
    if X86:
        assert "Haswell, 2 threads" in names and not any(n.startswith("SkylakeX") for n in names)
        assert any(r.startswith("SkylakeX: the CPU lacks avx512bw") for r in skipped)
    else:
        assert all(r.endswith(f"this CPU is {platform.machine()}") for r in skipped[: len(KERNELS)])


def _pick() -> list[Variant]:
    """The machine default, one other kernel with two threads, one with one thread, and numpy's baseline."""
    chosen, _ = variants()
    by_name = {v.name: v for v in chosen}
    current = os.environ.get("OPENBLAS_CORETYPE", "")
    picked = [by_name["machine default"]]
    others = [k for k in KERNELS if k.lower() != current.lower() and f"{k}, 1 thread" in by_name]
    picked += [by_name[f"{k}, {t}"] for k, t in zip(others[:2], ("2 threads", "1 thread"), strict=False)]
    picked += [v for v in chosen if v.name == "numpy baseline SIMD only"]
    return picked


@pytest.mark.skipif(not X86 or not KERNELS["Sandybridge"] <= FLAGS, reason="needs an x86-64 CPU with AVX")
def test_vectors_training_and_table_are_the_same_bytes_under_other_kernels():
    pytest.importorskip("threadpoolctl", reason="the test extra's threadpoolctl tells the child's kernel")
    picked = _pick()
    assert len(picked) >= 3
    results, problems = check(picked, budget=2_000, missions=40)
    assert problems == []  # the bytes agree, and every child ran the kernel it asked for
    assert {"vectors", "training", "table"} <= set(results[0].digests)
