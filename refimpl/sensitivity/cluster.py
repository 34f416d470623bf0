"""Where a sensitivity study's tasks run (A-226, A-262): local processes, or a Dask cluster's executor —
a new ``LocalCluster``, or a running scheduler — started, watched and stopped here.

Needs the optional ``dask`` extra for a cluster; local processes need nothing.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import re
import signal
from collections.abc import Iterator
from concurrent.futures import Executor
from contextlib import AbstractContextManager, contextmanager
from multiprocessing import resource_tracker
from typing import Any

from .._validation import check_int, fail
from ..interrupts import blocked, signals_deferred

__all__ = ["dask_executor"]


ADDRESS = r"([A-Za-z][A-Za-z0-9+.-]*://)?(\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+):[0-9]{1,5}"  # host:port


def dask_executor(
    scheduler: str | None, workers: int | None = None
) -> AbstractContextManager[Executor | None]:
    """The executor for a study's sweep (A-226): None (local processes) when ``scheduler`` is None, else
    a Dask ``Client``'s executor — on a new ``LocalCluster`` of ``workers`` processes for ``"local"``
    (default: one per core), or on the scheduler at the address ``scheme://host:port`` or ``host:port``
    given (``dask`` extra). The arguments are checked here, before any cluster is started or reached."""
    if scheduler is not None and not isinstance(scheduler, str):
        fail("scheduler", scheduler, "must be None, 'local' or a scheduler address (str)", TypeError)
    if scheduler not in (None, "local") and not re.fullmatch(ADDRESS, scheduler):
        fail("scheduler", scheduler, "must be 'local' or an address scheme://host:port or host:port")
    if workers is not None:
        workers = check_int("workers", workers, minimum=1)
        if scheduler != "local":
            fail("workers", workers, f"sets the processes of scheduler='local' only, not of {scheduler!r}")
    return _dask_executor(scheduler, workers)


@contextmanager
def _dask_executor(scheduler: str | None, workers: int | None) -> Iterator[Executor | None]:
    if scheduler is None:
        yield None
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise ImportError("a Dask scheduler needs dask.distributed: pip install 'refimpl[dask]'") from exc
    if scheduler != "local":
        with Client(scheduler) as client, _worker_deaths():
            yield client.get_executor()
        return
    cluster = client = None
    # distributed's sync() answers an interrupt with a callback that can fail in its event loop's thread
    # (a NameError of distributed's own), which tornado would print as a traceback: one line is promised
    tornado = logging.getLogger("tornado.application")
    level = tornado.level
    tornado.setLevel(logging.CRITICAL + 1)
    try:
        # A cluster half started cannot be stopped: Ctrl-C and SIGTERM wait for its start. Its processes
        # and threads start with Ctrl-C blocked, for good: a terminal's Ctrl-C stops them through the parent.
        # The resource tracker is started first: starting it unblocks Ctrl-C in the thread that does.
        with signals_deferred(), _quiet_resource_tracker(), blocked(signal.SIGINT):
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                dashboard_address=None,
                # no dashboard; the scheduler's HTTP server on a free local port, not Dask's default 8787,
                # which a second cluster on the machine would find taken and warn about on the terminal
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)
        with _worker_deaths():
            yield client.get_executor()
    except BaseException:
        _abandon(cluster, client)
        raise
    finally:
        tornado.setLevel(level)
    client.close()
    cluster.close()


@contextmanager
def _quiet_resource_tracker() -> Iterator[None]:
    """Start multiprocessing's resource tracker now, and the cluster's workers inside, with their warnings
    about the semaphores of killed workers silenced: after an abandoned cluster (A-262) the tracker would
    print them to the terminal once the command has exited.

    Started here, the tracker is not started by the first worker's launch: multiprocessing unblocks
    Ctrl-C in the thread that starts the tracker, and every worker would then be launched with Ctrl-C
    deliverable, to print a traceback if it met one while its interpreter starts."""
    quiet = "ignore::UserWarning:multiprocessing.resource_tracker"
    before = os.environ.get("PYTHONWARNINGS")
    os.environ["PYTHONWARNINGS"] = quiet if not before else f"{before},{quiet}"
    try:
        if os.name == "posix":  # the tracker is POSIX only
            resource_tracker.ensure_running()
        yield
    finally:
        if before is None:
            del os.environ["PYTHONWARNINGS"]
        else:
            os.environ["PYTHONWARNINGS"] = before


@contextmanager
def _worker_deaths() -> Iterator[None]:
    """A task whose workers kept dying (Dask's ``KilledWorker``) as ``ChildProcessError`` (exit 2)."""
    from distributed import KilledWorker

    try:
        yield
    except KilledWorker as exc:
        raise ChildProcessError(
            f"Dask workers died running a task of the study (out of memory, or killed): {exc}"
        ) from None


def _abandon(cluster: Any, client: Any) -> None:
    """Stop a LocalCluster at once after Ctrl-C, SIGTERM or an error (A-262): Dask's logs silenced, its
    worker processes killed and joined, then the client and cluster closed within seconds, whatever
    they say, and the cluster marked closed."""
    with signals_deferred():
        logging.getLogger("distributed").setLevel(logging.CRITICAL + 1)
        workers = multiprocessing.active_children()
        for process in workers:
            process.kill()
        for process in workers:
            process.join(5.0)
        for closing in (client, cluster):
            if closing is not None:
                with contextlib.suppress(Exception):
                    closing.close(timeout=2)
        if cluster is not None:  # closed as far as it goes: Dask's exit hook would wait 10 s more for it
            from distributed.core import Status

            cluster.status = Status.closed
