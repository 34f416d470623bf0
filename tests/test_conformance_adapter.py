"""Every vector case as one pytest test, run through the adapter named by an environment variable.

    REFIMPL_ADAPTER=mypkg.adapter:make pytest tests/test_conformance_adapter.py

REFIMPL_ADAPTER defaults to refimpl's own adapter; REFIMPL_SKIP and REFIMPL_XFAIL name pattern files
(see ``refimpl.conformance.harness.read_patterns``), REFIMPL_VECTORS another vector directory, and
REFIMPL_STRICT_MESSAGES=1 also matches error messages to refimpl's wording (on by default for refimpl).
"""

import os

import pytest

from refimpl.conformance.adapter import load_adapter
from refimpl.conformance.harness import failure_text, read_patterns, run_cases
from refimpl.conformance.vectors import load_vectors

REFERENCE = "refimpl.conformance.adapter:ReferenceAdapter"
ADAPTER = os.environ.get("REFIMPL_ADAPTER") or REFERENCE
VECTORS = os.environ.get("REFIMPL_VECTORS") or None
STRICT = os.environ.get("REFIMPL_STRICT_MESSAGES", "1" if ADAPTER == REFERENCE else "0") == "1"
SKIP = read_patterns(os.environ.get("REFIMPL_SKIP") or None)
XFAIL = read_patterns(os.environ.get("REFIMPL_XFAIL") or None)
CASES = load_vectors(VECTORS)


@pytest.fixture(scope="module")
def adapter():
    return load_adapter(ADAPTER)


@pytest.mark.parametrize("case", CASES, ids=[case.id for case in CASES])
def test_vector(adapter, case):
    (result,) = run_cases(
        adapter, [case], adapter_name=ADAPTER, skip=SKIP, xfail=XFAIL, strict_messages=STRICT
    ).results
    if result.status == "skip":
        pytest.skip(result.message)
    if result.status == "xfail":
        pytest.xfail(result.message)
    if result.status == "fail":
        pytest.fail(failure_text(result, ADAPTER, VECTORS), pytrace=False)
