"""The harness: run an adapter on the vectors, compare, and report pass / fail / skip per case.

Each case goes through the skip and xfail patterns and the verdict filter, then to the adapter, and its
outcome is judged (:mod:`.judging`) into a :class:`.results.Result`; a failure carries its reproduction
(:mod:`.reproduction`), and :mod:`.coverage` says whether the run verified what it had to. An adapter
named ``"module:factory"`` or given as a :class:`.stdio.Command` runs in a process of its own, driven
over the stdio protocol (:mod:`.processes`), each case (its call and the ``--strict-messages`` match)
within the time limit; an adapter object runs here, without one.
"""

from __future__ import annotations

import fnmatch
import sys
import time
from collections.abc import Callable, Collection, Iterable, Sequence
from pathlib import Path

from .._validation import fail, read_bounded
from .judging import Search, judge
from .processes import CommandProcess, Matcher
from .reproduction import reproduction
from .results import Report, Result
from .stdio import Command
from .vectors import Case
from .worker import call, public_methods

__all__ = [
    "DEFAULT_TIMEOUT",
    "MAX_PATTERN_BYTES",
    "MAX_TIMEOUT",
    "VERDICTS",
    "Runner",
    "python_command",
    "read_patterns",
    "run_case",
    "run_cases",
    "selected",
]

DEFAULT_TIMEOUT = 60.0
"""Seconds a case may take in a worker process before it fails as timed out (A-131)."""
MAX_TIMEOUT = 86400.0
"""Longest per-case time limit accepted (a day); 0 or ``None`` means none."""
MAX_PATTERN_BYTES = 2**20
"""Largest skip or xfail file read (A-150)."""
VERDICTS = ("valid", "invalid", "acceptable")


def run_case(adapter: object, case: Case, *, strict_messages: bool = False) -> Result:
    """Call the adapter's method for ``case`` here, on a copy of its inputs, and judge the outcome.

    In this process a ``KeyboardInterrupt`` stops the run (it cannot be told from Ctrl-C) and there is
    no time limit: :class:`Runner` with an adapter name runs the adapter in a worker process instead.
    """
    return judge(
        case,
        call(adapter, case.function, case.inputs, catch_interrupt=False),
        strict_messages=strict_messages,
    )


def read_patterns(path: str | Path | None) -> tuple[str, ...]:
    """Patterns of a skip or xfail file: one per line, ``#`` starts a comment, blank lines ignored.

    A pattern is a case id with shell wildcards (``replay_mission/*``) or ``flag:NAME`` (every case
    carrying that flag). ``None`` gives no patterns.
    """
    if path is None:
        return ()
    if not isinstance(path, (str, Path)):
        fail("path", path, "must be a str, a pathlib.Path or None", TypeError)
    data = read_bounded(path, MAX_PATTERN_BYTES, name="pattern file")  # a regular file only
    try:
        lines = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        fail("pattern file", str(path), f"is not UTF-8 text ({exc.reason} at byte {exc.start})")
    return tuple(line.split("#", 1)[0].strip() for line in lines if line.split("#", 1)[0].strip())


def selected(case: Case, patterns: Iterable[str]) -> bool:
    """Whether any pattern (see :func:`read_patterns`) selects ``case``."""
    for pattern in patterns:
        if pattern.startswith("flag:"):
            if pattern[len("flag:") :] in case.flags:
                return True
        elif fnmatch.fnmatchcase(case.id, pattern):
            return True
    return False


def python_command(spec: str) -> Command:
    """The command that serves the Python adapter ``spec`` (``"module:factory"``) over the stdio protocol."""
    return Command(
        (sys.executable, "-m", "refimpl.conformance.serve", spec), spec, python_path=tuple(sys.path)
    )


class Runner:
    """Runs cases one at a time: skip and xfail patterns, a verdict filter, then the adapter.

    ``adapter`` is an object (called in this process, with no time limit), a ``"module:factory"`` name
    (served by :mod:`.serve` in a process of its own) or a :class:`.stdio.Command` (any language, over
    the stdio protocol). In a process each case has ``timeout`` seconds (``None``: no limit) for its
    call and its strict-message match; starting it may raise :class:`.stdio.FactoryError`. ``vectors``
    is the directory the cases came from (for the reproduction lines). Use as a context manager, or
    call :meth:`close`.
    """

    def __init__(
        self,
        adapter: object,
        *,
        skip: Iterable[str] = (),
        xfail: Iterable[str] = (),
        only: Collection[str] = (),
        strict_messages: bool = False,
        timeout: float | None = DEFAULT_TIMEOUT,
        vectors: str | None = None,
    ) -> None:
        for verdict in only:
            if verdict not in VERDICTS:
                fail("only", verdict, f"must be one of {', '.join(VERDICTS)}")
        if timeout is not None and not (
            isinstance(timeout, (int, float)) and not isinstance(timeout, bool) and 0 < timeout <= MAX_TIMEOUT
        ):
            fail("timeout", timeout, f"must be a positive number of seconds up to {MAX_TIMEOUT:g}, or None")
        self.skip, self.xfail, self.only = tuple(skip), tuple(xfail), tuple(only)
        self.strict_messages, self.timeout, self.vectors = strict_messages, timeout, vectors
        self._adapter: object = adapter
        self.command: Command | None = None
        self._process: CommandProcess | None = None
        self._matcher: Matcher | None = None
        if isinstance(adapter, str):
            adapter = python_command(adapter)
        if isinstance(adapter, Command):
            self.name, self.command = adapter.name, adapter
            self._process = CommandProcess(adapter, timeout)
            self._process.start()
            self.methods = self._process.methods
        else:
            self.name, self.command = f"{type(adapter).__module__}:{type(adapter).__qualname__}", None
            self.methods = public_methods(adapter)

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the adapter's process and the matcher's, if any."""
        if self._process is not None:
            self._process.close()
        if self._matcher is not None:
            self._matcher.close()

    def _search(self, deadline: float | None) -> Search:
        if self._matcher is None:
            self._matcher = Matcher()
        matcher = self._matcher
        return lambda pattern, text: matcher.search(pattern, text, deadline)

    def run(self, case: Case) -> Result:
        """The result of one case (with its reproduction line when it fails)."""
        if selected(case, self.skip):
            return Result(case, "skip", "listed in the skip patterns", deselected=True)
        if self.only and case.verdict not in self.only:
            return Result(
                case, "skip", f"verdict {case.verdict} not selected (only {', '.join(self.only)})", True
            )
        if self._process is not None:
            deadline = None if self.timeout is None else time.monotonic() + self.timeout
            outcome = self._process.call(case.function, case.inputs, case.id, deadline)
            result = judge(case, outcome, strict_messages=self.strict_messages, search=self._search(deadline))
        else:
            outcome = call(self._adapter, case.function, case.inputs, catch_interrupt=False)
            result = judge(case, outcome, strict_messages=self.strict_messages)
        if selected(case, self.xfail) and result.status in ("pass", "fail"):
            result = Result(case, "xfail" if result.status == "fail" else "xpass", result.message)
        if result.status in ("fail", "xfail"):
            line = reproduction(case, self.name, self.vectors, command=self.command)
            result = Result(case, result.status, result.message, result.deselected, line)
        return result


def run_cases(
    adapter: object,
    cases: Sequence[Case],
    *,
    adapter_name: str | None = None,
    skip: Iterable[str] = (),
    xfail: Iterable[str] = (),
    only: Collection[str] = (),
    strict_messages: bool = False,
    timeout: float | None = DEFAULT_TIMEOUT,
    on_result: Callable[[Result], None] | None = None,
) -> Report:
    """Run every case (see :class:`Runner`); ``skip`` and ``xfail`` are patterns (:func:`read_patterns`).

    A case selected by ``skip``, or whose verdict is not in ``only`` (when given), is not run. A failing
    case selected by ``xfail`` becomes ``xfail`` and a passing one ``xpass``; neither counts as a
    failure, and an ``xfail`` verifies nothing. ``on_result`` is called after each case (to write a
    report as the run goes).
    """
    options = {"skip": skip, "xfail": xfail, "only": only, "strict_messages": strict_messages}
    with Runner(adapter, timeout=timeout, **options) as runner:  # type: ignore[arg-type]
        results = []
        for case in cases:
            results.append(runner.run(case))
            if on_result is not None:
                on_result(results[-1])
    return Report(adapter_name or runner.name, strict_messages, tuple(results), runner.methods)
