"""The command line's safety rails (A-154 – A-156): one line for every failure, clean interrupts, outputs
checked before any work, and absurd sizes refused up front.

- Every failure is one line on stderr: ``refimpl: error: …`` with exit status 2 for the problems a user
  can meet (bad arguments and files, refused outputs, a full disk, not enough memory), or
  ``refimpl: internal error, please report: <type>: …`` with exit status 70 for a bug; ``--debug`` adds
  the traceback. Ctrl-C prints ``refimpl: interrupted`` (exit 130), SIGTERM ``refimpl: terminated``
  (exit 143); the atomic writers leave nothing half-written behind.
- Figures are written into a staging folder and moved into place, each marked as refimpl's own (a PNG
  ``tEXt`` chunk), so ``reproduce`` overwrites only figure files it wrote itself.
- A run whose worst-case memory exceeds what the machine (or the process's address-space limit) offers is
  refused before it starts, naming the option, the estimate and the limit.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import sys
import tempfile
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType

from .experiments import SCENARIOS
from .files import PNG_MARK, is_marked_png, marked_png, open_regular, printable, write_file
from .interrupts import catch
from .policies import PolicyError

__all__ = [
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_USAGE",
    "PNG_MARK",
    "Terminated",
    "available_memory",
    "check_figure_targets",
    "check_memory",
    "guarded",
    "write_marked_figures",
]

EXIT_USAGE = 2
EXIT_INTERNAL = 70  # EX_SOFTWARE of sysexits.h
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
EXPECTED: tuple[type[BaseException], ...] = (
    ValueError,
    TypeError,
    OSError,
    ImportError,
    PolicyError,
    MemoryError,
)


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks clean up as for Ctrl-C."""


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise Terminated


def _say(text: str) -> None:
    print(f"refimpl: {' '.join(text.split())}", file=sys.stderr)


def guarded(run: Callable[[], int], *, debug: bool = False) -> int:
    """Run a command; turn every exception into one line on stderr and an exit status (A-154)."""
    previous = catch(signal.SIGTERM, _on_sigterm)  # an ignored signal stays ignored
    interrupt = catch(signal.SIGINT, signal.default_int_handler)  # Ctrl-C: KeyboardInterrupt
    try:
        return run()
    except KeyboardInterrupt:
        _say("interrupted")
        return EXIT_INTERRUPTED
    except Terminated:
        _say("terminated")
        return EXIT_TERMINATED
    except EXPECTED as exc:
        if debug:
            traceback.print_exc()
        if isinstance(exc, MemoryError):
            _say("error: out of memory (give smaller sizes; see docs/security.md, Resources)")
        else:
            _say(f"error: {exc}")
        return EXIT_USAGE
    except Exception as exc:
        if debug:
            traceback.print_exc()
        _say(
            f"internal error, please report: {type(exc).__name__}: {str(exc)[:300]} "
            "(run with --debug for the traceback)"
        )
        return EXIT_INTERNAL
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, interrupt)


# --- figures -----------------------------------------------------------------------------------------


def check_figure_targets(folder: Path, names: Sequence[str]) -> None:
    """Refuse, before any work, an output folder where a figure would replace a file refimpl did not
    write (A-155): only a PNG that carries refimpl's mark may be overwritten, and never through a link."""
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise ValueError(f"--out={printable(folder)!r}: is a file or a link, not a folder")
    for name in names:
        path = folder / name
        if os.path.lexists(path) and not is_marked_png(path):
            raise ValueError(
                f"--out={printable(folder)!r}: {name} exists and was not written by refimpl; "
                "refimpl overwrites only its own figures (move the file or choose another --out)"
            )


def write_marked_figures(write: Callable[[Path], list[Path]], folder: Path) -> list[Path]:
    """Let ``write`` draw the figures into a staging folder inside ``folder``, then write each, marked,
    with refimpl's one writer (:func:`refimpl.files.write_file`): atomically, over nothing but a figure
    refimpl wrote, never through a link; an interrupted run leaves no partial figure behind."""
    folder.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".refimpl-figures-", dir=folder))
    try:
        paths = []
        for drawn in write(staging):
            with open_regular(drawn) as handle:
                png = handle.read()
            data = png if PNG_MARK in png[:200] else marked_png(png)
            paths.append(write_file(folder / drawn.name, data, replace=is_marked_png))
        return paths
    finally:
        shutil.rmtree(staging, ignore_errors=True)


# --- sizes -------------------------------------------------------------------------------------------


def physical_memory() -> int:
    """The machine's memory in bytes (8 GiB where the platform does not say)."""
    with contextlib.suppress(AttributeError, ValueError, OSError):
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    return 8 << 30


def available_memory() -> int:
    """Bytes a process may use: the physical memory, or the address-space limit of the process if lower."""
    total = physical_memory()
    with contextlib.suppress(ImportError, ValueError, OSError):
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            total = min(total, soft)
    return total


def _human(n: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if n < 1000:
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} EB"


def check_memory(option: str, needed: int, formula: str, *, budget: int | None = None) -> None:
    """Refuse a run whose worst-case memory ``needed`` (from ``formula``) exceeds what is available."""
    limit = available_memory() if budget is None else budget
    if needed > limit:
        raise ValueError(
            f"{option}: the run needs up to {_human(needed)} of memory ({formula}), more than the "
            f"{_human(limit)} available; give smaller sizes"
        )


def mission_bytes(rooms: int, agents: int, max_steps: int) -> int:
    """Worst-case bytes one evaluated mission holds: its trace keeps, per step and agent, a belief over
    rooms + 1 states and its inputs (about 4 float64 vectors), plus a fixed overhead."""
    return 4096 + 32 * max_steps * agents * (rooms + 1)


def study_mission_bytes(rooms: int, agents: int) -> int:
    """Worst-case bytes one mission of the sensitivity study holds while its task runs (no trace is kept):
    128 B × agents × (rooms + 1) plus 8 kB, over twice the 15.9 kB measured for 25Lx8A (A-269)."""
    return 8192 + 128 * agents * (rooms + 1)


WORKER_BYTES = 256 << 20  # a worker process's own memory (interpreter, numpy, Dask), A-269
WORKERS_PER_CORE = 8  # beyond this, more single-threaded workers only share the same cores


def _check_study(args: argparse.Namespace) -> None:
    """The up-front checks of ``sensitivity`` (A-269): the workers within bounds, the missions of one
    task within one process's memory, and every worker's task and the results within the machine's."""
    from .sensitivity.study import variants

    cores = os.cpu_count() or 1
    if args.workers is not None and not 1 <= args.workers <= WORKERS_PER_CORE * cores:
        raise ValueError(
            f"--workers={args.workers}: must lie in 1 … {WORKERS_PER_CORE * cores} "
            f"({WORKERS_PER_CORE} per core of the {cores} here; each task runs on one core)"
        )
    per_task = max(args.missions, 1) * max(len(args.seeds), 1)
    sizes = f"--missions={args.missions} --seeds={len(args.seeds)} seeds"
    worst = max(study_mission_bytes(rooms, agents) for rooms, agents in SCENARIOS)
    check_memory(sizes, per_task * worst, f"missions × seeds × {_human(worst)} per mission of one task")
    tasks = len(variants(None)) * sum(2 if s == SCENARIOS[0] else 3 for s in SCENARIOS)
    workers = args.workers if args.workers is not None else min(tasks, cores)
    whole = workers * (WORKER_BYTES + per_task * worst) + tasks * per_task * 9
    check_memory(
        f"{sizes} --workers={workers}",
        whole,
        f"workers × ({_human(WORKER_BYTES)} + a task) + 9 B per mission of the {tasks} tasks",
        budget=physical_memory(),
    )


def check_sizes(args: argparse.Namespace) -> None:
    """The up-front size checks of ``evaluate``, ``show``, ``reproduce``, ``train`` and ``sensitivity``
    (A-156, A-269)."""
    if args.command == "sensitivity":
        _check_study(args)
    if args.command in ("evaluate", "show"):  # sizes below 1 are left to the library, which names the rule
        per_mission = mission_bytes(args.rooms, args.agents, max(args.max_steps, 1))
        missions = getattr(args, "missions", 1)  # show runs one mission
        sizes = f"--rooms={args.rooms} --agents={args.agents}" + (f" --missions={missions}" * (missions != 1))
        check_memory(
            f"{sizes} --max-steps={args.max_steps}",
            max(missions, 1) * per_mission,
            "missions × (32 B × max steps × agents × (rooms + 1) + 4 kB)",
        )
    if args.command == "reproduce":
        worst = max(mission_bytes(rooms, agents, 30) for rooms, agents in SCENARIOS)
        check_memory(
            f"--missions={args.missions}",
            max(args.missions, 1) * worst,
            f"missions × {_human(worst)} per row",
        )
    if args.command in ("train", "reproduce") and getattr(args, "train", True):
        episodes = args.episodes if args.episodes is not None else args.budget
        check_memory(
            f"--episodes={args.episodes}" if args.episodes is not None else f"--budget={args.budget}",
            64 * max(episodes, 1),
            "64 B of rewards per episode, at most one episode per agent transition",
        )
