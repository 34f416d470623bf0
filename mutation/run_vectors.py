"""The conformance vectors, through refimpl's own adapter, as the only test suite of a mutation run.

Exit 0 when every shipped case passes with strict messages, 1 at the first case that does not (printed).
mutmut runs this once per mutant (``mutation/mutate.py``; docs/conformance.md, "Mutation score").
"""

import sys

from refimpl.conformance.adapter import ReferenceAdapter
from refimpl.conformance.harness import run_case
from refimpl.conformance.vectors import load_vectors


def main() -> int:
    adapter = ReferenceAdapter()
    for case in load_vectors():
        result = run_case(adapter, case, strict_messages=True)
        if result.status != "pass":
            print(f"{case.id}: {result.status}: {result.message}")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
