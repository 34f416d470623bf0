"""Whether a run says anything: a run that verified no case is never green (an ``xfail`` or a skip
verifies nothing), every required function must be covered case by case, and ``--require shipped`` means
every case of the vectors shipped with this version; adapter methods that match no function are named."""

from __future__ import annotations

import difflib
from collections.abc import Collection, Iterable, Mapping, Sequence

from .._validation import fail
from .results import Result, summarise
from .vectors import VECTORS_DIR, Case, load_vectors

__all__ = ["SHIPPED", "coverage_problem", "expand_require", "unmatched_methods"]

SHIPPED = "shipped"
"""The requirement ``--require shipped``: every case of the vectors shipped with this version verified."""


def unmatched_methods(methods: Iterable[str], functions: Collection[str]) -> list[str]:
    """The adapter's methods that match no vector function, each with a close name if any."""
    out = []
    for name in methods:
        if name not in functions:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            out.append(f"{name} (did you mean {close[0]}?)" if close else name)
    return out


def expand_require(require: Iterable[str], functions: Collection[str]) -> list[str]:
    """The functions a run requires: ``all`` is every function of the vectors, ``shipped`` stays as it
    is (every case of the shipped vectors, see :func:`coverage_problem`); unknown names raise."""
    names: list[str] = []
    for name in require:
        if name == "all":
            names.extend(sorted(functions))
        elif name in functions or name == SHIPPED:
            names.append(name)
        else:
            close = difflib.get_close_matches(name, sorted(functions), n=1, cutoff=0.8)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            fail("require", name, f"is not a function of the vectors, 'all' or '{SHIPPED}'{hint}")
    return list(dict.fromkeys(names))


def _unverified(
    cases: Sequence[Case], results: Mapping[tuple[str, str], Result], declared: bool
) -> list[str]:
    """Why each case is not verified: no result (not run), or its status; ``declared`` lets the run's
    own skip patterns and verdict filter leave cases out."""
    why = []
    for case in cases:
        result = results.get((case.file, case.id))
        if result is None or result.case != case:
            why.append(
                f"{case.id}: not run" if result is None else f"{case.id}: differs from the shipped case"
            )
        elif not result.verified and not (declared and result.deselected):
            why.append(f"{case.id}: {result.status}" + (f" ({result.message})" if result.message else ""))
    return why


def coverage_problem(
    results: Sequence[Result], require: Iterable[str] = (), cases: Sequence[Case] | None = None
) -> str | None:
    """None when the run verified a case and covered every requirement, else why not (one line).

    A case is verified when it passed (``pass``, ``xpass``); an ``xfail`` or a skip verifies nothing.
    A required function is covered when every one of its ``cases`` (default: those with a result) was
    verified, apart from those the run itself deselected (skip patterns, verdict filter): a case with
    no result, such as one pytest's ``-k`` left out, is not. ``shipped`` requires every case of the
    vectors shipped with this version of refimpl verified, unchanged, with no exception.
    """
    require = list(require)
    if not any(result.verified for result in results):
        if not results:
            return "nothing was verified: no case ran"
        reasons = sorted({result.message for result in results if result.status == "skip"})
        why = "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else "")
        if all(result.status == "skip" for result in results):
            return f"nothing ran: all {len(results)} cases were skipped ({why})"
        counts = summarise(results)
        listed = ", ".join(f"{n} {status}" for status, n in counts.items() if n)
        note = "; an xfail verifies nothing" if counts["xfail"] else ""
        return f"nothing was verified: no case passed ({listed}{note})"
    by_key = {(result.case.file, result.case.id): result for result in results}
    universe = list(cases) if cases is not None else [result.case for result in results]
    for function in require:
        if function == SHIPPED:
            continue
        own = [case for case in universe if case.function == function]
        missed = _unverified(own, by_key, declared=True)
        checked = sum(by_key[(c.file, c.id)].verified for c in own if (c.file, c.id) in by_key)
        if not checked:
            return f"required function {function} was not checked: none of its {len(own)} cases was verified"
        if missed:
            return (
                f"required function {function} is not fully covered: {len(missed)} of its {len(own)} "
                f"cases were not verified ({missed[0]})"
            )
    if SHIPPED in require:
        shipped = load_vectors(VECTORS_DIR)
        missed = _unverified(shipped, by_key, declared=False)
        if missed:
            return (
                f"--require {SHIPPED}: {len(missed)} of the {len(shipped)} shipped cases were not verified "
                f"({missed[0]})"
            )
    return None
