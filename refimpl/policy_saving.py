"""Saving a policy set (the format of :mod:`refimpl.policy_store`), atomic at the level of the set (A-152).

The new set is written into a temporary folder beside the target, every file and folder is fsynced, and
the folder is swapped in by renames under a lock file, so at every instant the target loads as the whole
old set or the whole new set; an existing set is replaced only with ``force=True``.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import io
import json
import os
import secrets
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ._validation import fail, read_bounded, read_json
from .files import write_file
from .interrupts import signals_deferred
from .learning import TrainingResult
from .policy_store import MANIFEST_VERSION, MAX_MANIFEST_BYTES, scenario_label, swap_paths

__all__ = ["check_target", "locked_target", "save_policies"]

try:  # advisory locks where the platform has them; elsewhere an exclusive lock file
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms CI runs
    fcntl = None  # type: ignore[assignment]


def check_target(directory: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Refuse, before any work, a ``directory`` that :func:`save_policies` may not write (A-153): a file,
    a folder of other files, an existing policy set unless ``force``, a folder that cannot be created,
    or a set another process is writing. Returns the folder as an absolute :class:`~pathlib.Path`."""
    if not isinstance(directory, (str, os.PathLike)):
        fail("directory", directory, "must be a str or os.PathLike", TypeError)
    if not isinstance(force, bool):
        fail("force", force, "must be True or False", TypeError)
    folder = Path(os.path.abspath(directory))
    _refuse(folder, force)
    ancestor = folder.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
        fail("directory", str(folder), f"cannot be created: {ancestor} is not a writable folder")
    if folder.parent.is_dir() and folder not in _HELD:
        with _lock(folder):
            pass
    return folder


def _refuse(folder: Path, force: bool) -> None:
    replace = "already holds a policy set; give --force (force=True) to replace it"
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        fail("directory", str(folder), "is a file or a link, not a folder for a policy set")
    entries = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
    if entries and "manifest.json" not in entries:
        fail("directory", str(folder), f"holds files but no policy set ({', '.join(entries[:3])} …); "
             "refimpl replaces only a policy set")  # fmt: skip
    if entries and not force:
        fail("directory", str(folder), replace)
    if foreign := sorted(set(entries) - _set_files(folder)):
        fail("directory", str(folder), f"holds files that are not part of its policy set {foreign}; "
             "refimpl does not delete them")  # fmt: skip
    if not folder.exists() and swap_paths(folder)[1].exists() and not force:
        fail("directory", str(folder), f"{replace} (its last save was interrupted; the set loads)")


def _set_files(folder: Path) -> set[str]:
    """manifest.json and the files its entries name (nothing, if the manifest is unreadable)."""
    try:
        manifest = read_json(read_bounded(folder / "manifest.json", MAX_MANIFEST_BYTES), "manifest", "")
        return {"manifest.json"} | {n for e in manifest["scenarios"].values() for n in e["sha256"]}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return {"manifest.json"}


def _acquire(folder: Path, path: Path) -> int:
    busy = f"is being written by another process (it holds {path}); try again when it has finished"
    for _ in range(10):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | (0 if fcntl else os.O_EXCL), 0o644)
        except FileExistsError:
            fail("directory", str(folder), busy)
        if fcntl is None:
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            current = os.stat(path).st_ino == os.fstat(fd).st_ino
        except BlockingIOError:
            os.close(fd)
            fail("directory", str(folder), busy)
        except FileNotFoundError:
            current = False
        if current:
            return fd
        os.close(fd)  # the previous holder removed the file after we opened it: lock afresh
    fail("directory", str(folder), busy)
    raise AssertionError  # unreachable: fail raises


_HELD: set[Path] = set()  # the folders whose lock this process holds through locked_target


@contextlib.contextmanager
def locked_target(directory: str | os.PathLike[str], *, force: bool = False) -> Iterator[Path]:
    """Check ``directory`` as :func:`check_target` does, then hold its lock until the block ends (A-265):
    a second writer is refused at once, before it trains, and :func:`save_policies` into the folder
    inside the block uses the lock already held. Missing parent folders are created, and removed again if
    the block fails. Yields the folder as an absolute :class:`~pathlib.Path`."""
    folder = check_target(directory, force=force)
    created = []
    for parent in reversed(folder.parents):
        if not parent.exists():
            parent.mkdir()
            created.append(parent)
    try:
        with _lock(folder):
            _HELD.add(folder)
            try:
                yield folder
            finally:
                _HELD.discard(folder)
    except BaseException:
        for parent in reversed(created):
            with contextlib.suppress(OSError):
                parent.rmdir()
        raise


@contextlib.contextmanager
def _lock(folder: Path) -> Iterator[None]:
    """Hold the lock file beside ``folder`` (removed on release); refuse at once if another writer holds
    it (A-152). Taking and releasing it cannot be cut in half by Ctrl-C or SIGTERM. Inside
    :func:`locked_target` of the same folder, the lock is already held."""
    if folder in _HELD:
        yield
        return
    path = swap_paths(folder)[0]
    with signals_deferred():
        fd = _acquire(folder, path)
    try:
        yield
    finally:
        with signals_deferred():
            os.unlink(path)
            os.close(fd)


def _recover(folder: Path) -> None:
    """Finish or undo a save that was killed (under the lock, so no save is running)."""
    _, ready, old = swap_paths(folder)
    if ready.exists():
        if folder.exists():
            shutil.rmtree(ready)  # killed before the swap: the old set is whole where it was
        else:
            os.rename(ready, folder)  # killed between the two renames: finish the swap
    if old.exists():
        shutil.rmtree(old)
    for stale in folder.parent.glob(f".{glob.escape(folder.name)}.tmp-*"):
        shutil.rmtree(stale, ignore_errors=True)


def _write_file(folder: Path, name: str, data: bytes) -> str:
    """Write ``data`` as a new file of the staging folder, flushed to the disk (refimpl's one writer,
    :func:`refimpl.files.write_file`), and return its SHA-256."""
    write_file(folder / name, data)
    return hashlib.sha256(data).hexdigest()


def _fsync_folder(folder: Path) -> None:
    if os.name == "nt":  # pragma: no cover - folders cannot be opened for fsync there
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _npy_bytes(rewards: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.asarray(rewards, dtype="<f8"), allow_pickle=False)
    return buffer.getvalue()


def _write_set(results: list[TrainingResult], staging: Path) -> None:
    scenarios = {}
    for result in results:
        label = scenario_label(result.config.n_rooms, result.config.n_agents)
        digests = {}
        for j, network in enumerate(result.networks):
            digests[f"{label}-agent{j}.npz"] = _write_file(
                staging, f"{label}-agent{j}.npz", network.to_bytes()
            )
        rewards = f"{label}-rewards.npy"
        digests[rewards] = _write_file(staging, rewards, _npy_bytes(result.episode_rewards))
        scenarios[label] = {
            "config": result.config.to_dict(),
            "seed": result.seed,
            "episodes": result.episodes,
            "transitions": result.transitions,
            "networks": [f"{label}-agent{j}.npz" for j in range(len(result.networks))],
            "rewards": rewards,
            "sha256": digests,
        }
    manifest = {"format_version": MANIFEST_VERSION, "scenarios": scenarios}
    _write_file(staging, "manifest.json", (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode())
    _fsync_folder(staging)


def save_policies(
    results: list[TrainingResult], directory: str | os.PathLike[str], *, force: bool = False
) -> Path:
    """Write trained teams and their manifest as the policy set ``directory``, atomically (A-152).

    The set is written into a temporary folder beside ``directory`` and swapped in by renames under the
    lock file ``.<name>.lock``, so ``directory`` always loads as the whole old or the whole new set, and
    a second writer is refused while one runs. Refuses what :func:`check_target` refuses (an existing set
    unless ``force``). Returns the path of the new manifest.
    """
    if not isinstance(results, list) or not all(isinstance(r, TrainingResult) for r in results):
        fail("results", results, "must be a list of TrainingResult", TypeError)
    labels = [scenario_label(r.config.n_rooms, r.config.n_agents) for r in results]
    if not results or len(set(labels)) != len(labels):
        fail("results", labels, "must hold at least one result and one result per scenario")
    folder = check_target(directory, force=force)
    _, ready, old = swap_paths(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    with _lock(folder):
        _recover(folder)
        _refuse(folder, force)
        staging = folder.parent / f".{folder.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            os.mkdir(staging)
            _write_set(results, staging)
            os.rename(staging, ready)  # the whole new set now exists under one name
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        with signals_deferred():  # the swap: two renames that Ctrl-C or SIGTERM cannot separate
            if folder.exists():
                os.rename(folder, old)
            os.rename(ready, folder)
            _fsync_folder(folder.parent)
            shutil.rmtree(old, ignore_errors=True)
    return folder / "manifest.json"
