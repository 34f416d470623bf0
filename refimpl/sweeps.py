"""Independent runs (evaluations, trainings) over scenarios and seeds, through any executor.

A sweep maps a task function over task specifications and returns the results in task order. Each
task must be a pure function of its specification (its randomness comes from a seed inside the spec),
so the results do not depend on the executor: serial, threads, local processes or a
``dask.distributed`` cluster (``Client.get_executor()``) all give the same list (A-093).
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, TypeVar, cast

from ._validation import check_int, fail
from .evaluation import Evaluation
from .fast import evaluate_batched

__all__ = ["EvaluationTask", "evaluate_sweep", "run_evaluation", "sweep"]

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
        with interruptible_pool(min(len(tasks), os.cpu_count() or 1)) as pool:
            return sweep(function, tasks, executor=pool, progress=progress)
    results = []
    for result in executor.map(function, tasks):
        results.append(result)
        if progress is not None:
            progress(result)
    return results


def _start_worker(initializer: Callable[..., None] | None, *initargs: Any) -> None:
    """Pool workers ignore Ctrl-C (the parent stops them), so an interrupt prints one line, not one each;
    SIGTERM ends a worker at once (a forked worker would otherwise inherit the parent's handler)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if initializer is not None:
        initializer(*initargs)


@contextlib.contextmanager
def interruptible_pool(
    workers: int, initializer: Callable[..., None] | None = None, initargs: tuple[Any, ...] = ()
) -> Iterator[ProcessPoolExecutor]:
    """A local process pool that Ctrl-C or SIGTERM stops at once: its workers are terminated rather than
    waited for (``ProcessPoolExecutor`` alone would finish every running task first)."""
    pool = ProcessPoolExecutor(workers, initializer=functools.partial(_start_worker, initializer, *initargs))
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


def _stop(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's workers and let its manager thread finish, so that the interpreter can exit.

    A worker terminated while it sends a result leaves half a message in the result pipe; the pool's
    manager thread would wait for the rest for ever, and the interpreter waits for that thread at exit.
    Once the workers are gone, the parent's own end is the pipe's last writer: closing it turns the wait
    into an end of file, which the manager treats as a broken pool and cleans up. There is no public way
    to do either before Python 3.14, hence the private attributes.
    """
    processes = list((pool._processes or {}).values())
    results = pool._result_queue
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5.0)
        if process.exitcode is None:  # still starting, or ignoring SIGTERM
            process.kill()
            process.join()
    if results is not None:
        cast(Any, results)._writer.close()
    pool.shutdown(wait=False, cancel_futures=True)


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
