"""How a case is declared and how its expected outcome is computed.

A vector file's cases are data: for each function, a table of rows — :class:`Valid`, :class:`Acceptable`
(with the alternatives the paper allows) or :class:`Invalid` (with the error it must raise). Building a
row runs :class:`refimpl.conformance.adapter.ReferenceAdapter` on its inputs and records the outcome,
checking that a declared error is raised as declared (type, argument, message) and that nothing else
raises, so the vectors cannot drift from the reference.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any, Protocol

import numpy as np

from ..._validation import fail
from ...firesearch import FireSearch
from ..adapter import ReferenceAdapter
from ..judging import names_argument
from .flags import FLAGS

__all__ = [
    "Acceptable",
    "Cases",
    "Function",
    "Invalid",
    "Raises",
    "Row",
    "Valid",
    "VectorFile",
    "initial_belief",
    "invalid",
    "network",
    "type_error",
    "value_error",
]


def _escape(text: str) -> str:
    """A regex matching ``text`` literally that escapes only what every common dialect treats as special."""
    return re.sub(r"([\\.^$*+?{}\[\]|()])", r"\\\1", text)


@dataclass(frozen=True)
class Raises:
    """An expected error: its type, the argument its message names, a fragment of refimpl's message."""

    type: type[Exception]
    argument: str
    fragment: str

    def to_json(self) -> dict[str, str]:
        return {"type": self.type.__name__, "argument": self.argument, "match": _escape(self.fragment)}

    def matches(self, exc: BaseException) -> bool:
        """Whether ``exc`` is this error: its type, naming the argument, containing the fragment."""
        message = str(exc)
        named = names_argument(message, self.argument)
        return isinstance(exc, self.type) and named and self.fragment in message


def value_error(argument: str, fragment: str) -> Raises:
    """A ValueError naming ``argument`` whose message contains ``fragment``."""
    return Raises(ValueError, argument, fragment)


def type_error(argument: str, fragment: str) -> Raises:
    """A TypeError naming ``argument`` whose message contains ``fragment``."""
    return Raises(TypeError, argument, fragment)


@dataclass(frozen=True)
class Function:
    """A function the vectors call: its arguments and what it returns (its place in the paper is its
    entry of :data:`refimpl.paper.INDEX`)."""

    arguments: dict[str, str]
    returns: str


class Row(Protocol):
    """A row of a case table: it declares itself on the :class:`Cases` of its function."""

    def declare(self, cases: Cases) -> None: ...


@dataclass(frozen=True)
class Valid:
    """A case in the paper's domain: refimpl's output is the only answer."""

    slug: str
    comment: str
    inputs: dict[str, Any]
    flags: tuple[str, ...] = ()

    def declare(self, cases: Cases) -> None:
        cases.add(self.slug, self.comment, self.flags, self.inputs, None, ())


@dataclass(frozen=True)
class Acceptable:
    """A case whose ``alternatives`` (outputs or :class:`Raises`) conform as well as refimpl's outcome."""

    slug: str
    comment: str
    alternatives: tuple[Any, ...]
    inputs: dict[str, Any]
    flags: tuple[str, ...] = ()

    def declare(self, cases: Cases) -> None:
        cases.add(self.slug, self.comment, self.flags, self.inputs, None, self.alternatives)


@dataclass(frozen=True)
class Invalid:
    """A case outside the domain: the implementation must reject it with ``raises``."""

    slug: str
    comment: str
    raises: Raises
    inputs: dict[str, Any]
    flags: tuple[str, ...] = ()

    def declare(self, cases: Cases) -> None:
        cases.add(self.slug, self.comment, self.flags, self.inputs, self.raises, ())


def invalid(*rows: tuple[Any, ...]) -> tuple[Invalid, ...]:
    """A compact table of invalid cases: each row is ``(slug, comment, raises, inputs[, flags])``."""
    return tuple(Invalid(*row) for row in rows)


@dataclass(frozen=True)
class VectorFile:
    """One vector file: its name, title, conventions, functions and the table of its cases by function.

    ``check`` runs on the built cases of the file (a property the cases must have beyond their outcome).
    """

    name: str
    title: str
    notes: tuple[str, ...]
    functions: dict[str, Function]
    table: Mapping[str, Sequence[Row]]
    check: Callable[[list[dict[str, Any]]], None] | None = field(default=None, compare=False)

    def cases(self) -> list[dict[str, Any]]:
        """Every case of the file, function by function, each with refimpl's outcome."""
        built = []
        for function, rows in self.table.items():
            cases = Cases(function)
            for row in rows:
                row.declare(cases)
            built += cases.built
        if self.check is not None:
            self.check(built)
        return built


_REFERENCE = ReferenceAdapter()


class Cases:
    """The cases of one function, in declaration order (``built``)."""

    def __init__(self, function: str) -> None:
        self.function = function
        self.built: list[dict[str, Any]] = []

    def add(
        self,
        slug: str,
        comment: str,
        flags: Sequence[str],
        inputs: dict[str, Any],
        raises: Raises | None,
        alternatives: Sequence[Any],
    ) -> None:
        case_id = f"{self.function}/{slug}"
        for flag in flags:
            if flag not in FLAGS:
                fail("flags", flag, f"of case {case_id} is not defined in FLAGS")
        verdict = "acceptable" if alternatives else "invalid" if raises else "valid"
        case: dict[str, Any] = {
            "id": case_id,
            "function": self.function,
            "comment": comment,
            "flags": list(flags),
        }
        case |= {"verdict": verdict, "inputs": inputs} | _reference_outcome(
            case_id, self.function, inputs, raises
        )
        if alternatives:
            case["alternatives"] = [
                {"error": item.to_json()} if isinstance(item, Raises) else {"output": item}
                for item in alternatives
            ]
        self.built.append(case)


def _reference_outcome(
    case_id: str, function: str, inputs: dict[str, Any], raises: Raises | None
) -> dict[str, Any]:
    """Run refimpl on the inputs; a declared error must be raised exactly as declared."""
    try:
        output = getattr(_REFERENCE, function)(**copy.deepcopy(inputs))
    except (ValueError, TypeError) as exc:
        message = str(exc)
        if raises is None or not isinstance(exc, raises.type) or raises.fragment not in message:
            raise RuntimeError(f"case {case_id}: refimpl raised {type(exc).__name__}: {message}") from exc
        if not names_argument(message, raises.argument):
            raise RuntimeError(f"case {case_id}: {message!r} does not name {raises.argument!r}") from exc
        return {"error": raises.to_json()}
    if raises is not None:
        raise RuntimeError(f"case {case_id}: refimpl returned {output!r}, the case declares {raises}")
    return {"output": output}


def network(seed: int, sizes: Sequence[int]) -> list[dict[str, Any]]:
    """A small network with weights and biases k/8 (dyadic, so its products and sums are exact)."""
    rng = np.random.default_rng(seed)
    layers = []
    for n_in, n_out in pairwise(sizes):
        W = rng.integers(-8, 9, size=(n_in, n_out)) / 8
        b = rng.integers(-4, 5, size=n_out) / 8
        layers.append({"W": W.tolist(), "b": b.tolist()})
    return layers


def initial_belief(n_rooms: int) -> list[float]:
    """The case study's initial belief over ``n_rooms`` rooms, as a list."""
    return FireSearch(n_rooms).initial_belief().tolist()
