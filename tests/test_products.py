"""refimpl.products (A-263): matrix products whose bytes do not depend on the BLAS kernel.

The kernel itself is varied in child processes by tests/test_portability.py; here the properties that
make the bytes kernel-independent are checked in one process: the digit sums are exact, so permuting the
contraction index — which changes the order of every sum — changes no byte, and a row's result does not
depend on the rows beside it. The error against exact rational arithmetic stays within the documented
bound.
"""

from __future__ import annotations

import hashlib
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.products import digit_bits, matmul, split_columns, weighted_sums


def _operands(seed: int, m: int, k: int, n: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """Random operands whose entries span ``spread`` decades, with signs: sums that cancel and round."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((m, k)) * 10.0 ** rng.uniform(-spread, spread, (m, k))
    b = rng.standard_normal((k, n)) * 10.0 ** rng.uniform(-spread, spread, (k, n))
    return a, b


shapes = st.tuples(
    st.integers(0, 2**32 - 1),
    st.integers(1, 9),
    st.integers(1, 130),
    st.integers(1, 9),
    st.sampled_from([0, 3, 12]),
)


@settings(max_examples=120, deadline=None)
@given(shapes)
def test_permuting_the_contraction_index_changes_no_byte(case):
    """Every sum the BLAS computes is exact, so any order of the K terms gives the same bytes (a plain
    float64 product would change in its last digits)."""
    seed, m, k, n, spread = case
    a, b = _operands(seed, m, k, n, spread)
    order = np.random.default_rng(seed + 1).permutation(k)
    assert matmul(a, b).tobytes() == matmul(a[:, order], b[order]).tobytes()


@settings(max_examples=80, deadline=None)
@given(shapes)
def test_a_row_alone_equals_that_row_in_a_batch(case):
    seed, m, k, n, spread = case
    a, b = _operands(seed, m, k, n, spread)
    factor = split_columns(b)
    batch = matmul(a, factor)
    for i in range(m):
        assert matmul(a[i], factor).tobytes() == batch[i].tobytes()
        assert matmul(a[i : i + 1], b).tobytes() == batch[i : i + 1].tobytes()


def test_stacked_operands_equal_each_slice():
    a = np.random.default_rng(0).standard_normal((3, 5, 64))
    b = np.random.default_rng(1).standard_normal((3, 64, 11))
    stacked = matmul(a, b)
    factor = split_columns(b)
    for j in range(3):
        assert stacked[j].tobytes() == matmul(a[j], b[j]).tobytes()
        assert factor[j : j + 1].digits.tobytes() == split_columns(b[j : j + 1]).digits.tobytes()


@pytest.mark.parametrize("k", [1, 2, 22, 64, 512])
def test_the_error_stays_within_the_documented_bound(k):
    """|matmul(a, b) - a·b| <= 5 K 2**-2β max|a_i·| max|b_·j| + one rounding, against exact fractions."""
    a, b = _operands(k, 3, k, 4, 6)
    got = matmul(a, b)
    beta = digit_bits(k)
    for i in range(3):
        for j in range(4):
            exact = sum(Fraction(float(a[i, t])) * Fraction(float(b[t, j])) for t in range(k))
            bound = 5 * k * 2.0 ** (-2 * beta) * np.abs(a[i]).max() * np.abs(b[:, j]).max()
            assert abs(Fraction(float(got[i, j])) - exact) <= Fraction(bound) + abs(exact) * Fraction(
                2.0**-52
            )


def test_digit_bits_is_the_largest_exact_width():
    for k in (1, 2, 3, 22, 63, 64, 65, 512, 10**6):
        beta = digit_bits(k)
        assert k * 2 ** (2 * beta) <= 2**53 < k * 2 ** (2 * beta + 2)
    with pytest.raises(ValueError, match=r"k: the contraction length must be >= 1, got 0"):
        digit_bits(0)


def test_an_exact_zero_is_positive_zero():
    a = np.array([[1.0, -1.0], [0.0, 0.0]])
    b = np.array([[-2.0], [-2.0]])
    out = matmul(a, b)
    assert out.tobytes() == np.zeros((2, 1)).tobytes()  # +0.0, not -0.0


def test_huge_and_tiny_entries():
    """Scales reach both ends of the exponent range: 1e300 x 1e-300, and subnormal rows."""
    a = np.array([[1e300, 3e299], [1e-310, 2e-310]])
    b = np.array([[1e-300, 1e10], [2e-300, 1e300]])
    with pytest.warns(RuntimeWarning, match="overflow"):  # 1e310 is no float64, as in numpy's own product
        out = matmul(a, b)
    np.testing.assert_allclose(out, [[1.6, np.inf], [0.0, 2e-10]], rtol=1e-14)  # 5e-610 underflows to 0
    with pytest.raises(ValueError, match=r"matmul operand: entries must be below 2\*\*1000 in magnitude"):
        matmul(np.array([[1e302]]), np.ones((1, 1)))


def test_the_product_of_a_fixed_input_keeps_its_bytes():
    """The definition (digits, their widths, the order of the final sums) pins these bytes: any change to
    it changes every trained network and vector, and must be a new generator version (CHANGELOG.md)."""
    a, b = _operands(7, 4, 64, 11, 3)
    digest = hashlib.sha256(matmul(a, b).tobytes()).hexdigest()
    assert digest == "2e01234db8db1ad4073f033c2460c1f9315dbc4af32e322c9cd02bd2e3f615bd"


def test_weighted_sums_are_the_pairwise_sum_of_the_products():
    rng = np.random.default_rng(3)
    w, v = rng.random((4, 9)), rng.random((9, 5))
    out = weighted_sums(w, v)
    for i in range(4):
        assert weighted_sums(w[i], v).tobytes() == out[i].tobytes()
        for j in range(5):
            assert out[i, j] == np.sum(w[i] * v[:, j])
    np.testing.assert_allclose(out, w @ v, rtol=1e-15)


BLAS_CALLS = {"dot", "matmul", "einsum", "inner", "tensordot", "vdot", "outer", "kron"}


def test_no_module_but_products_hands_a_product_to_the_blas():
    """Every float product refimpl computes goes through refimpl.products (A-263): no ``@``, no ``np.dot``
    / ``np.matmul`` / ``np.einsum`` …, no ``np.linalg`` anywhere else in the package."""
    import ast
    from pathlib import Path

    import refimpl

    root = Path(refimpl.__file__).parent
    found = []
    for path in sorted(root.rglob("*.py")):
        if path.name == "products.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.BinOp, ast.AugAssign)) and isinstance(node.op, ast.MatMult):
                found.append(f"{path.relative_to(root)}:{node.lineno} @")
            if isinstance(node, ast.Attribute) and (node.attr in BLAS_CALLS or node.attr == "linalg"):
                found.append(f"{path.relative_to(root)}:{node.lineno} .{node.attr}")
    assert found == []
