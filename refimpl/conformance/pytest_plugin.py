"""The harness as a pytest plugin: ``pytest --refimpl-adapter=module:factory`` runs one item per case.

Installed with refimpl (entry point ``pytest11``), the plugin does nothing unless ``--refimpl-adapter``
or ``--refimpl-command`` is given; it then adds one item per vector case, named by the case id, that
fails with the same text as ``refimpl conformance``, marked ``refimpl``, ``refimpl_<function>``,
``refimpl_<verdict>`` and ``refimpl_flag_<flag>`` (registered, for ``-m``). The other options mirror the
CLI's: ``--refimpl-vectors``, ``--refimpl-skip``, ``--refimpl-xfail``, ``--refimpl-only``,
``--refimpl-require``, ``--refimpl-timeout`` and ``--refimpl-strict-messages``. The adapter runs in a
process of its own (as in the CLI); a session in which no case was verified, or a requirement was not
met (a case pytest's ``-k`` or ``--deselect`` left out is not verified), fails.
"""

from __future__ import annotations

import argparse
from typing import Any

import pytest

from .vector_schema import one_line

__all__ = ["CaseError", "CaseItem"]

_STATE = pytest.StashKey[Any]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("refimpl", "refimpl conformance vectors (docs/conformance.md)")
    group.addoption(
        "--refimpl-adapter",
        metavar="MODULE:FACTORY",
        help="run every conformance case through this adapter (a module, found in the current folder "
        "too, or path/to/file.py)",
    )
    group.addoption(
        "--refimpl-command",
        metavar="COMMAND",
        help="run every conformance case through this command, speaking the stdio protocol",
    )
    group.addoption(
        "--refimpl-vectors", metavar="DIR", help="vector directory (default: the shipped vectors)"
    )
    group.addoption("--refimpl-skip", metavar="FILE", help="patterns of cases not to run (ids or flag:NAME)")
    group.addoption("--refimpl-xfail", metavar="FILE", help="patterns of cases expected to fail")
    group.addoption("--refimpl-only", metavar="VERDICT[,VERDICT]", help="run only cases of these verdicts")
    group.addoption(
        "--refimpl-require",
        metavar="FUNCTION[,FUNCTION]",
        action="append",
        default=[],
        help="fail the session unless every case of these functions was verified ('all': every function; "
        "'shipped': every case shipped with this version)",
    )
    group.addoption(
        "--refimpl-timeout",
        metavar="SECONDS",
        help="time limit per case (default 60; at most a day; 0: none)",
    )
    group.addoption(
        "--refimpl-strict-messages",
        action="store_true",
        help="also match error messages to refimpl's wording",
    )


class _State:
    """The cases, the runner and the results of this session's conformance run."""

    def __init__(self, config: pytest.Config) -> None:
        from .commands import parse_command, parse_names, parse_seconds, parse_verdicts
        from .coverage import expand_require, unmatched_methods
        from .harness import DEFAULT_TIMEOUT, Runner, read_patterns
        from .stdio import FactoryError
        from .vectors import load_vectors

        option = config.option
        self.vectors = option.refimpl_vectors
        try:
            if option.refimpl_adapter and option.refimpl_command:
                raise ValueError("give --refimpl-adapter or --refimpl-command, not both")
            adapter = option.refimpl_adapter or parse_command(option.refimpl_command)
            only = parse_verdicts(option.refimpl_only) if option.refimpl_only else ()
            given = option.refimpl_timeout
            timeout = DEFAULT_TIMEOUT if given is None else parse_seconds(given)
            names = [name for text in option.refimpl_require for name in parse_names(text)]
            self.skip, self.xfail = read_patterns(option.refimpl_skip), read_patterns(option.refimpl_xfail)
            self.cases = load_vectors(self.vectors)
            functions = {case.function for case in self.cases}
            self.require = expand_require(names, functions)
            self.runner = Runner(
                adapter,
                skip=self.skip,
                xfail=self.xfail,
                only=only,
                strict_messages=option.refimpl_strict_messages,
                timeout=timeout,
                vectors=self.vectors,
            )
        except (argparse.ArgumentTypeError, ValueError, OSError, FactoryError) as exc:
            raise pytest.UsageError(f"refimpl conformance: {one_line(str(exc))}") from None
        self.adapter = self.runner.name
        self.unmatched = unmatched_methods(self.runner.methods, functions)
        self.results: list[Any] = []
        self.problem: str | None = None


def markers(cases: Any) -> dict[str, str]:
    """The markers of the cases' items, each with what it selects: ``refimpl`` (every case),
    ``refimpl_<function>``, ``refimpl_<verdict>`` and ``refimpl_flag_<flag>``."""
    found = {"refimpl": "a refimpl conformance case"}
    for case in cases:
        found[f"refimpl_{case.function}"] = f"a conformance case of {case.function} ({case.equation})"
        found[f"refimpl_{case.verdict}"] = f"a conformance case of verdict {case.verdict}"
        for flag in case.flags:
            found[f"refimpl_flag_{flag}"] = f"a conformance case carrying the flag {flag}"
    return found


def _case_markers(case: Any) -> list[str]:
    flags = [f"refimpl_flag_{flag}" for flag in case.flags]
    return ["refimpl", f"refimpl_{case.function}", f"refimpl_{case.verdict}", *flags]


def pytest_configure(config: pytest.Config) -> None:
    """Register the cases' markers (so that ``--markers`` and ``--strict-markers`` know them)."""
    option = config.option
    if not (getattr(option, "refimpl_adapter", None) or getattr(option, "refimpl_command", None)):
        return
    from .vectors import load_vectors

    try:
        cases = load_vectors(option.refimpl_vectors)
    except (ValueError, OSError):  # reported as a usage error when the session starts
        return
    for name, about in markers(cases).items():
        config.addinivalue_line("markers", f"{name}: {about}")


def pytest_sessionstart(session: pytest.Session) -> None:
    option = session.config.option
    if option.refimpl_adapter or option.refimpl_command:
        session.config.stash[_STATE] = _State(session.config)


def pytest_report_header(config: pytest.Config) -> list[str]:
    state = config.stash.get(_STATE, None)
    if state is None:
        return []
    lines = [f"refimpl conformance: adapter {state.adapter}, {len(state.cases)} cases"]
    if state.unmatched:
        lines.append(
            f"note: the adapter's public methods {', '.join(state.unmatched)} match no vector function"
        )
    return lines


class CaseError(Exception):
    """A case that failed; its message is the harness's failure text."""


class CaseItem(pytest.Item):
    """One vector case run through the adapter."""

    def __init__(self, *, case: Any, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.case = case

    def runtest(self) -> None:
        from .reproduction import failure_text

        state = self.config.stash[_STATE]
        result = state.runner.run(self.case)
        state.results.append(result)
        if result.status == "skip":
            pytest.skip(one_line(result.message))
        if result.status in ("fail", "xfail"):  # an xfail fails under its xfail marker: pytest's XFAIL
            raise CaseError(failure_text(result, state.adapter, state.vectors))

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> str:
        if isinstance(excinfo.value, CaseError):
            return str(excinfo.value)
        return str(super().repr_failure(excinfo))

    def reportinfo(self) -> tuple[str, int | None, str]:
        return self.case.file, None, self.case.id


class _Cases(pytest.Collector):
    def collect(self) -> list[pytest.Item]:
        from .harness import selected

        state = self.config.stash[_STATE]
        items: list[pytest.Item] = []
        for case in state.cases:
            item = CaseItem.from_parent(self, name=case.id, case=case)
            for name in _case_markers(case):
                item.add_marker(name)
            if selected(case, state.xfail):
                item.add_marker(pytest.mark.xfail(reason="listed in the xfail patterns", strict=False))
            items.append(item)
        return items


@pytest.hookimpl(tryfirst=True)  # before -k and -m deselect
def pytest_collection_modifyitems(
    session: pytest.Session, config: pytest.Config, items: list[pytest.Item]
) -> None:
    if _STATE in config.stash:
        collector = _Cases.from_parent(session, name="refimpl-conformance", nodeid="refimpl-conformance")
        cases = collector.collect()
        report = pytest.CollectReport(
            collector.nodeid, "passed", None, list[pytest.Item | pytest.Collector](cases)
        )
        session.ihook.pytest_collectreport(report=report)  # so that "collected N items" counts them
        items.extend(cases)


def pytest_sessionfinish(session: pytest.Session) -> None:
    from .coverage import coverage_problem

    state = session.config.stash.get(_STATE, None)
    if state is None:
        return
    state.runner.close()
    if not session.config.option.collectonly:
        state.problem = coverage_problem(state.results, state.require, state.cases)
        if state.problem is not None and session.exitstatus == pytest.ExitCode.OK:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter: Any, config: pytest.Config) -> None:
    state = config.stash.get(_STATE, None)
    if state is not None and state.problem:
        terminalreporter.write_line(f"refimpl conformance: error: {one_line(state.problem)}", red=True)
