"""The cases of every vector file, as data: one module per file, in the paper's order.

Each module holds a ``TABLE`` (function → rows of :class:`Valid`, :class:`Acceptable` and :class:`Invalid`
cases) and the ``FILE`` that carries it with its header; the expected outcomes are computed by refimpl
when the files are generated (:mod:`refimpl.conformance.generate`). The unit tests reuse the invalid
rows through :func:`rejections`, so the rules an input must break are written once.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from . import (
    completion,
    consensus,
    distribution,
    firesearch,
    missions,
    policies,
    pomdp,
    qnet,
    subenvironments,
    success,
)
from .base import Acceptable, Cases, Function, Invalid, Raises, Valid, VectorFile
from .flags import FLAGS

__all__ = [
    "FILES",
    "FLAGS",
    "Acceptable",
    "Cases",
    "Function",
    "Invalid",
    "Raises",
    "Rejection",
    "Valid",
    "VectorFile",
    "rejections",
]

FILES: tuple[VectorFile, ...] = (
    pomdp.FILE,  # §II-A
    qnet.FILE,  # §II-B
    consensus.FILE,  # §II-C
    subenvironments.FILE,  # §III-A
    distribution.FILE,  # §III-B
    completion.FILE,  # §III-C
    firesearch.FILE,  # §IV
    policies.FILE,  # §III-A over §IV
    missions.FILE,  # §III over §IV
    success.FILE,  # §IV-A
)
"""Every vector file, in the paper's order."""


class Rejection(NamedTuple):
    """An invalid case of the vectors: its id, its inputs (as JSON gives them) and the error it raises."""

    id: str
    inputs: dict[str, Any]
    raises: Raises


def rejections(function: str) -> list[Rejection]:
    """The invalid cases of ``function`` (a vector function name), in file order."""
    found = [
        Rejection(f"{function}/{row.slug}", row.inputs, row.raises)
        for spec in FILES
        for row in spec.table.get(function, ())
        if isinstance(row, Invalid)
    ]
    if not found and not any(function in spec.functions for spec in FILES):
        raise ValueError(f"function={function!r}: is not a function of the vectors")
    return found
