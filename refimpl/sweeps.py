"""Independent runs (evaluations, trainings) over scenarios and seeds, through any executor.

A sweep maps a task function over task specifications and returns the results in task order. Each
task must be a pure function of its specification (its randomness comes from a seed inside the spec),
so the results do not depend on the executor: serial, threads, local processes or a
``dask.distributed`` cluster (``Client.get_executor()``) all give the same list (A-093).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any, TypeVar

from ._validation import check_int, fail
from .evaluation import Evaluation
from .fast import evaluate_batched
from .interrupts import blocked, signals_deferred

__all__ = ["EvaluationTask", "evaluate_sweep", "note", "pool_map", "run_evaluation", "sweep"]

Task = TypeVar("Task")
Result = TypeVar("Result")


def sweep(
    function: Callable[[Task], Result],
    tasks: Sequence[Task],
    *,
    executor: Executor | None = None,
    progress: Callable[[Result], None] | None = None,
) -> list[Result]:
    """``[function(task) for task in tasks]``, computed by ``executor`` (A-093).

    ``executor`` is any :class:`concurrent.futures.Executor`; by default a process pool with one worker
    per local core (at most one per task) is created and shut down. With a process or cluster executor,
    ``function`` and the tasks must be picklable (a module-level function, no lambdas). ``progress``, if
    given, is called with each result as it becomes available, in task order.
    """
    if not callable(function):
        fail("function", function, "must be callable (task -> result)", TypeError)
    if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence):
        fail("tasks", tasks, "must be a sequence of task specifications", TypeError)
    if executor is not None and not isinstance(executor, Executor):
        fail("executor", executor, "must be a concurrent.futures.Executor or None", TypeError)
    if len(tasks) == 0:
        return []
    if executor is None:
        return pool_map(function, tasks, min(len(tasks), os.cpu_count() or 1), on_result=_in_order(progress))
    results = []
    for result in executor.map(function, tasks):
        results.append(result)
        if progress is not None:
            progress(result)
    return results


def _in_order(progress: Callable[[Result], None] | None) -> Callable[[int, Result], None] | None:
    """An ``on_result`` that calls ``progress`` with each result in task order, as soon as it can."""
    if progress is None:
        return None
    report = progress
    held: dict[int, Result] = {}
    following = 0

    def on_result(index: int, result: Result) -> None:
        nonlocal following
        held[index] = result
        while following in held:
            report(held.pop(following))
            following += 1

    return on_result


def _describe(process: Any) -> str:
    code = process.exitcode
    if code is not None and code < 0:
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(-code).name}"
    return f"exit status {code}"


class _Pool:
    """Local worker processes, each on a pipe of its own, driven by one thread: the caller's (A-262).

    No thread of the pool runs beside the caller, so an interrupt, a worker's death or an error all take
    one path, :meth:`stop`: every worker is terminated (killed if it does not end within a second) and
    joined, every pipe closed, and nothing is left for the interpreter to wait for at exit.
    """

    def __init__(self) -> None:
        self.workers: list[tuple[Any, Connection]] = []

    def start(self, workers: int, initializer: Callable[..., None] | None, initargs: tuple[Any, ...]) -> None:
        """Start ``workers`` processes; each is in :attr:`workers` before it starts, so :meth:`stop`
        reaches every process an interrupt may leave behind."""
        context = multiprocessing.get_context()
        for _ in range(workers):
            ours, theirs = context.Pipe(duplex=True)
            arguments = (theirs, ours, initializer, initargs)
            process = context.Process(target=_serve, args=arguments, daemon=True, name="refimpl-worker")
            self.workers.append((process, ours))
            # No interrupt may land between the fork and the moment the process object knows its child:
            # another thread (a progress bar's) can take the signal while this one blocks it, and the
            # interrupt would then be raised inside start(), leaving a child no one stops.
            # The child inherits the block, until it handles the signals itself.
            with signals_deferred(), blocked(signal.SIGINT, signal.SIGTERM):
                process.start()
            theirs.close()

    def map(
        self,
        function: Callable[[Any], Any],
        tasks: Sequence[Any],
        on_result: Callable[[int, Any], None],
        on_note: Callable[[Any], None] | None,
    ) -> None:
        """Run every task once, each on an idle worker; ``on_result(index, result)`` as each finishes,
        ``on_note(payload)`` for each :func:`note` a task sends. A task's exception is raised here; a
        worker that dies is ``ChildProcessError``."""
        waiting = list(range(len(tasks)))[::-1]
        busy: dict[Connection, int] = {}
        idle = [connection for _, connection in self.workers]
        sentinels = {process.sentinel: process for process, _ in self.workers}
        left = len(tasks)
        while left:
            while idle and waiting:
                connection, index = idle.pop(), waiting.pop()
                busy[connection] = index
                with contextlib.suppress(BrokenPipeError):  # a dead worker is reported by its sentinel
                    connection.send((function, tasks[index]))
            ready = wait([*busy, *sentinels])
            for connection in [c for c in busy if c in ready]:
                try:
                    kind, payload = connection.recv()
                except EOFError:
                    continue  # the worker died: its sentinel says how
                if kind == "note":
                    if on_note is not None:
                        on_note(payload)
                    continue
                index = busy.pop(connection)
                idle.append(connection)
                if kind == "error":
                    raise payload
                left -= 1
                on_result(index, payload)
            for sentinel in [s for s in sentinels if s in ready]:
                process = sentinels[sentinel]
                process.join()
                raise ChildProcessError(
                    f"a worker process of the sweep died ({_describe(process)}: out of memory, or killed); "
                    "the run is abandoned"
                )

    def stop(self) -> None:
        """Terminate and join every worker, then close every pipe; a second Ctrl-C or SIGTERM waits until
        this is done."""
        with signals_deferred():
            self._stop()

    def _stop(self) -> None:
        for process, _ in self.workers:
            with contextlib.suppress(AttributeError, ValueError, OSError):  # never started, or gone
                process.terminate()
        for process, connection in self.workers:
            with contextlib.suppress(AssertionError, ValueError):  # AssertionError: never started
                process.join(1.0)
                if process.exitcode is None:
                    process.kill()
                    process.join()
            connection.close()

    def close(self) -> None:
        """Ask every worker to end once its pipe is read, then stop them all."""
        for _, connection in self.workers:
            with contextlib.suppress(OSError):
                connection.send(None)
        for process, _ in self.workers:
            process.join(5.0)
        self.stop()


_CONNECTION: Connection | None = None  # in a worker: its pipe to the parent


def _serve(
    connection: Connection,
    parents_end: Connection,
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
) -> None:
    """A worker's loop: run each task received, send back its result or its exception.

    Workers ignore Ctrl-C (the parent stops them), so an interrupt prints one line, not one each; SIGTERM
    ends a worker at once (a forked worker would otherwise inherit the parent's handler). A forked worker
    closes its copy of the parent's end of its pipe, so that it reads the end of the pipe, and ends, if
    the parent dies without stopping it."""
    global _CONNECTION
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):  # blocked by the parent while this process started
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    parents_end.close()
    _CONNECTION = connection
    if initializer is not None:
        initializer(*initargs)
    while True:
        try:
            item = connection.recv()
        except (EOFError, OSError):
            return
        if item is None:
            return
        function, task = item
        try:
            reply: tuple[str, Any] = ("done", function(task))
        except BaseException as exc:  # sent to the parent, which raises it
            reply = ("error", exc)
        try:
            connection.send(reply)
        except (OSError, EOFError):
            return
        except Exception as exc:  # a result or an exception that cannot be pickled
            connection.send(("error", RuntimeError(f"a task's outcome cannot be sent back: {exc}")))


def note(payload: Any) -> None:
    """In a worker of :func:`pool_map`, send ``payload`` to the parent's ``on_note`` (progress reports)."""
    if _CONNECTION is None:
        raise RuntimeError("note() is for the workers of refimpl.sweeps.pool_map")
    _CONNECTION.send(("note", payload))


def pool_map(
    function: Callable[[Task], Result],
    tasks: Sequence[Task],
    workers: int,
    *,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    on_result: Callable[[int, Result], None] | None = None,
    on_note: Callable[[Any], None] | None = None,
) -> list[Result]:
    """``[function(task) for task in tasks]`` on ``workers`` local processes of their own (A-262).

    Ctrl-C (``KeyboardInterrupt``), SIGTERM (whatever the handler raises), a task's exception or a
    worker's death (``ChildProcessError``) all take one path: every worker is terminated and joined, its
    results abandoned, and the exception raised here; no process or thread of the pool outlives the call.
    ``on_result(index, result)`` is called as each task finishes; ``on_note`` receives what tasks send
    with :func:`note`.
    """
    results: dict[int, Result] = {}

    def finished(index: int, result: Result) -> None:
        results[index] = result
        if on_result is not None:
            on_result(index, result)

    pool = _Pool()  # no process yet: an interrupt from here on finds every started worker in the pool
    try:
        pool.start(workers, initializer, initargs)
        pool.map(function, tasks, finished, on_note)
    except BaseException:
        pool.stop()
        raise
    pool.close()
    return [results[index] for index in range(len(tasks))]


@dataclass(frozen=True)
class EvaluationTask:
    """One evaluation (a row of Table I on one seed): the arguments of :func:`refimpl.evaluation.evaluate`.

    ``team`` holds picklable decision rules (QPolicy over a QNetwork, Greedy, …); ``options`` are the
    mission options (``pse_rooms``, ``l``, ``reading``, …).
    """

    n_rooms: int
    n_agents: int
    team: tuple[Any, ...]
    missions: int = 100
    seed: int = 0
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_int("n_rooms", self.n_rooms, minimum=1)
        check_int("n_agents", self.n_agents, minimum=1)
        check_int("missions", self.missions, minimum=1)
        check_int("seed", self.seed, minimum=0)
        if not isinstance(self.team, tuple) or len(self.team) == 0:
            fail("team", self.team, "must be a non-empty tuple of decision rules", TypeError)
        if not isinstance(self.options, Mapping):
            fail("options", self.options, "must be a mapping of mission options", TypeError)


def run_evaluation(task: EvaluationTask) -> Evaluation:
    """Evaluate one task with the vectorised twin; equal to ``evaluate(...)`` with the same arguments."""
    if not isinstance(task, EvaluationTask):
        fail("task", task, "must be an EvaluationTask", TypeError)
    return evaluate_batched(
        task.n_rooms, task.n_agents, list(task.team), missions=task.missions, seed=task.seed, **task.options
    )


def evaluate_sweep(tasks: Sequence[EvaluationTask], *, executor: Executor | None = None) -> list[Evaluation]:
    """:func:`run_evaluation` over ``tasks`` (e.g. scenarios × seeds) through :func:`sweep`, in order."""
    return sweep(run_evaluation, tasks, executor=executor)
