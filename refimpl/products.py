"""Matrix products whose bytes do not depend on the BLAS kernel, the thread count or the CPU (A-263).

A BLAS library sums the K products of a dot product in an order of its choosing — by kernel (Haswell,
SkylakeX, Sandybridge …), by thread count, with or without fused multiply-adds — and floating-point
addition is not associative, so the last digits of ``a @ b`` change from machine to machine. Near-tied
argmaxes of the Q-network then flip, and with them a mission, a trained network, a Table I cell.

refimpl's products take the order out of the BLAS's hands by giving it sums that are **exact**: every
operand is split, row by row (``a``) or column by column (``b``), into a scale ``2**e`` and two digits on
fixed grids, ``x = 2**e (hi + lo + residual)`` with ``|hi| <= 1`` a multiple of ``2**-β`` and ``|lo| <=
2**-(β+1)`` a multiple of ``2**-2β`` (the residual, below ``2**-(2β+1)``, is dropped). A product of two
digits is then an integer times a power of two with at most 2β bits, and the sum of K of them stays below
``2**53`` units when ``β = ⌊(53 − ⌈log2 K⌉) / 2⌋`` — so BLAS computes it without a single rounding, in
whatever order, with or without FMA, on however many threads. The two exact sums

    hh = Σ_k hi_a hi_b,      cross = Σ_k (hi_a lo_b + lo_a hi_b)      (also exact: K·2**2β units of 2**-3β)

are combined in one fixed order, ``((hh + cross) + 0.0) · 2**e_a · 2**e_b``, where ``+ 0.0`` makes an
exact zero ``+0`` whatever sign the BLAS gave it. The sums come out of two BLAS calls,
``hi_a @ [hi_b | lo_b]`` and ``lo_a @ hi_b`` (three plain products' work). The result is a deterministic
function of the operands' values. Its error is at most
``5 K 2**-2β max|a_i·| max|b_·j|`` plus one rounding (``2**-2β ≈ K 2**-53``): below ``5e-12 max·max``
for the network's K = 64, about ``1e-14`` in practice — a plain float64 product's error bound is
``K 2**-53 Σ|a_ik b_kj|``.

Why this holds on every machine, and where the argument stops (docs/determinism.md): the split uses only
IEEE-754 operations that are correctly rounded (``+``, ``−``, ``×`` by a power of two, ``frexp``,
``ldexp``), so any IEEE-754 binary64 machine computes the same digits; the BLAS is asked only for exact
sums. It needs round-to-nearest without flush-to-zero (numpy's default), and a BLAS that computes a
matrix product as sums of products — not Strassen-like schemes, which add operands before multiplying
(OpenBLAS uses the classical algorithm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Factor", "digit_bits", "matmul", "split_columns", "weighted_sums"]

_MANTISSA = 53  # bits of a float64 significand
_LIMIT = 2.0**1000  # entries must stay below it, so that every scale 2**e is finite


def digit_bits(k: int) -> int:
    """β: the bits of one digit for a contraction of length ``k`` — the largest β with
    ``k · 2**(2β) <= 2**53``, so that a sum of ``k`` digit products is exact (A-263)."""
    if k < 1:
        raise ValueError(f"k: the contraction length must be >= 1, got {k}")
    return (_MANTISSA - (k - 1).bit_length()) // 2


@dataclass(frozen=True)
class Factor:
    """The right operand ``b`` of :func:`matmul`, ``(..., K, N)``, split column by column (A-263).

    ``digits`` is ``(..., K, 2N)``: ``[hi | lo]``, the digits of each column; ``scales`` is ``(..., 1, N)``,
    each column's ``2**e``. A network splits each weight matrix once and reuses it for every forward
    (:class:`refimpl.qnet.QNetwork`).
    """

    digits: np.ndarray
    scales: np.ndarray
    blocks: np.ndarray | None = None  # [[hi, lo], [0, hi]], (2K, 2N), for one input row (2-D b only)

    @property
    def k(self) -> int:
        """The contraction length K."""
        return self.digits.shape[-2]

    @property
    def n(self) -> int:
        """The number of columns N."""
        return self.digits.shape[-1] // 2

    def __getitem__(self, index: slice) -> Factor:
        """The factor of ``b[index]`` (a slice of the batch dimensions): columns are split on their own."""
        return Factor(self.digits[index], self.scales[index])

    @property
    def beta(self) -> int:
        """β of :func:`digit_bits` for this contraction."""
        return digit_bits(self.k)


def _split(a: np.ndarray, axis: int, beta: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scales ``2**e`` (kept dims) and digits hi, lo of ``a`` along ``axis``: ``a ≈ 2**e (hi + lo)``,
    hi a multiple of ``2**-β`` with ``|hi| <= 1``, lo a multiple of ``2**-2β`` with ``|lo| <= 2**-(β+1)``
    (A-263)."""
    top = np.max(np.abs(a), axis=axis, keepdims=True)
    if top.size and top.max() >= _LIMIT:
        rule = "entries must be below 2**1000 in magnitude (A-263)"
        raise ValueError(f"matmul operand: {rule}, got {float(top.max())!r}")
    _, exponents = np.frexp(top)  # max|a| < 2**e along the axis (e = 0 for zeros)
    scales = np.ldexp(1.0, exponents)
    scaled = a / scales  # |scaled| < 1; dividing by a power of two is exact (bar underflow below the digits)
    shift = 1.5 * 2.0 ** (_MANTISSA - 1 - beta)  # adding it rounds to a multiple of 2**-β
    hi = scaled + shift
    hi -= shift
    lo = np.subtract(scaled, hi, out=scaled)  # exact: the rounding error of hi
    shift *= 2.0**-beta  # now it rounds to a multiple of 2**-2β
    lo += shift
    lo -= shift
    return scales, hi, lo


def split_columns(b: np.ndarray) -> Factor:
    """Split ``b`` (``(..., K, N)``, finite float64) column by column for :func:`matmul` (A-263)."""
    b = np.asarray(b, dtype=np.float64)
    scales, hi, lo = _split(b, -2, digit_bits(b.shape[-2]))
    digits = np.concatenate([hi, lo], axis=-1)
    if b.ndim != 2:
        return Factor(digits, scales)
    blocks = np.zeros((2 * b.shape[0], 2 * b.shape[1]))
    blocks[: b.shape[0]], blocks[b.shape[0] :, b.shape[1] :] = digits, hi
    return Factor(digits, scales, blocks)


def _vector_product(a: np.ndarray, factor: Factor) -> np.ndarray:
    """:func:`matmul` of one input vector in fewer numpy calls, the same bytes: one BLAS call on
    ``[hi | lo] @ [[hi_b, lo_b], [0, hi_b]]``, and the row's scale kept in the digits (``2**e hi`` rounds at
    ``2**(e-β)``: exact, since ``|e| < 900`` keeps every digit product a normal number)."""
    assert factor.blocks is not None
    k, n, beta = factor.k, factor.n, factor.beta
    top = float(np.max(np.abs(a)))
    exponent = math.frexp(top)[1]
    if not -900 < exponent < 900:
        return matmul(a[None, :], Factor(factor.digits, factor.scales))[0]
    digits = np.empty(2 * k)
    hi, lo = digits[:k], digits[k:]
    shift = math.ldexp(1.5, exponent + _MANTISSA - 1 - beta)  # rounds to a multiple of 2**(e-β)
    np.add(a, shift, out=hi)
    hi -= shift
    np.subtract(a, hi, out=lo)
    shift = math.ldexp(shift, -beta)  # now to a multiple of 2**(e-2β)
    lo += shift
    lo -= shift
    sums = np.matmul(digits, factor.blocks)  # 2**e (hi·hi | hi·lo + lo·hi), both exact
    total = sums[n:] + sums[:n]  # the one rounding, as in matmul
    total += 0.0
    total *= factor.scales[0]
    return total


def matmul(a: np.ndarray, b: np.ndarray | Factor) -> np.ndarray:
    """``a @ b`` computed as exact digit sums, the same bytes under every BLAS kernel, thread count and
    CPU (A-263).

    ``a`` is ``(..., M, K)`` or ``(K,)``; ``b`` is ``(..., K, N)`` or a :class:`Factor` of one (split
    once, reused). Batch dimensions broadcast as in ``numpy.matmul``. Each output entry depends only on its
    row of ``a`` and its column of ``b``, so a row computed alone equals the same row inside a batch.
    Inputs must be finite float64 (the callers check them).
    """
    factor = b if isinstance(b, Factor) else split_columns(b)
    if a.ndim == 1 and factor.blocks is not None:
        return _vector_product(a, factor)
    rows = a[None, :] if a.ndim == 1 else a
    scales, hi, lo = _split(rows, -1, digit_bits(factor.k))
    n = factor.n
    sums = np.matmul(hi, factor.digits)  # hi·hi | hi·lo, both exact
    total = np.matmul(lo, factor.digits[..., :n])  # lo·hi, exact
    total += sums[..., n:]  # the cross sum: exact
    total += sums[..., :n]  # the one rounding
    total += 0.0  # an exact zero is +0, whatever sign the BLAS gave it
    total *= scales  # 2**e_a, then 2**e_b: exact, or rounded once where the result under- or overflows
    total *= factor.scales
    return total[0] if a.ndim == 1 else total


def weighted_sums(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``weights @ values`` for small operands, summed by numpy rather than a BLAS (A-263).

    ``weights`` is ``(M, K)`` or ``(K,)``, ``values`` ``(K, N)``. Entry ``(i, j)`` is ``Σ_k w_ik v_kj``: the
    K products are laid out along a contiguous row and summed by numpy's pairwise summation, whose order
    is fixed by numpy's source, not by the CPU. It costs ``M·K·N`` memory, so it serves the consensus and
    Bayes-filter sums (a few agents, one belief); the Q-network uses :func:`matmul`. Unlike :func:`matmul`
    it keeps full float64 precision for every entry, however small.
    """
    terms = np.multiply(np.expand_dims(weights, -2), values.T, order="C")  # (M, N, K) or (N, K): w_ik v_kj
    return terms.sum(axis=-1)  # along the contiguous k: the same pairwise sum as a 1-D row
