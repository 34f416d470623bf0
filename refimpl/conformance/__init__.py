"""Conformance vectors and the harness that checks another implementation against refimpl.

- :mod:`.vectors`: the JSON vector files (schema ``vectors/schema.json``), loading and canonical writing;
- :mod:`.cases`: the cases as data, one module per vector file;
- :mod:`.generate`: the files, with expected outcomes computed by refimpl (``refimpl vectors generate``);
- :mod:`.adapter`: the :class:`Adapter` protocol an implementation plugs in through, and refimpl's own;
  :mod:`.loading` finds an adapter by name (``module:factory``);
- :mod:`.vector_schema`: the checks every vector file passes before it is used (the schema, by hand);
- :mod:`.harness`: running an adapter on the cases (``refimpl conformance --adapter module:factory``):
  :mod:`.judging` (pass / fail / skip of one case), :mod:`.results` (the report), :mod:`.coverage`
  (whether a run verified what it must), :mod:`.reproduction` (a failure's text and reproducer);
- :mod:`.worker`, :mod:`.outcome`, :mod:`.serve`: calling the adapter, in a process of its own;
- :mod:`.stdio`, :mod:`.processes`: the stdio protocol any language speaks, and the processes that carry it;
- :mod:`.commands`: the two CLI subcommands, and the report;
- :mod:`.pytest_plugin`: the harness as a pytest plugin (``pytest --refimpl-adapter=module:factory``).

docs/conformance.md explains the files field by field and how to write an adapter.
"""

from .adapter import Adapter, ReferenceAdapter, load_adapter
from .harness import run_case, run_cases
from .results import Report, Result
from .vectors import VECTORS_DIR, Case, load_case, load_vectors

__all__ = [
    "VECTORS_DIR",
    "Adapter",
    "Case",
    "ReferenceAdapter",
    "Report",
    "Result",
    "load_adapter",
    "load_case",
    "load_vectors",
    "run_case",
    "run_cases",
]
