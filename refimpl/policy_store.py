"""Trained policies on disk: one ``.npz`` per agent network, the training rewards, and a manifest.

A policy set is a folder holding ``manifest.json`` and, per scenario label (``10Lx3A`` …), the files
``<label>-agent<j>.npz`` (:mod:`refimpl.network_file`, A-057) and ``<label>-rewards.npy`` (the
per-episode team reward of training, for Fig. 2). The manifest records each scenario's training config,
seed, episodes, transitions and the SHA-256 of every file; loading checks all of it, within fixed size
limits, and never unpickles (A-150, A-151). The package ships one such set in ``refimpl/weights``
(:data:`SHIPPED`).

Saving is atomic at the level of the set (A-152): the new set is written into a temporary folder beside
the target, every file and folder is fsynced, and the folder is swapped in by renames under a lock file,
so at every instant the target loads as the whole old set or the whole new set; an existing set is
replaced only with ``force=True``.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import io
import json
import math
import os
import secrets
import shutil
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import MAX_DIGITS, HugeInt, check_int, fail, read_bounded, read_json
from .files import write_file
from .interrupts import signals_deferred
from .learning import TrainingConfig, TrainingResult
from .network_file import MAX_FILE_BYTES, decode_layers, read_npy
from .qnet import QNetwork

__all__ = [
    "MANIFEST_VERSION",
    "SHIPPED",
    "StoredPolicy",
    "check_target",
    "load_policies",
    "locked_target",
    "require_scenarios",
    "save_policies",
    "scenario_label",
]

MANIFEST_VERSION = 1
SHIPPED = Path(__file__).resolve().parent / "weights"
MAX_MANIFEST_BYTES = 1 << 20
MAX_REWARDS_BYTES = 64 << 20  # 8 million episodes
_ENTRY_KEYS = {"config", "seed", "episodes", "transitions", "networks", "rewards", "sha256"}
_HEX = frozenset("0123456789abcdef")

try:  # advisory locks where the platform has them; elsewhere an exclusive lock file
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms CI runs
    fcntl = None  # type: ignore[assignment]


def scenario_label(n_rooms: int, n_agents: int) -> str:
    """The paper's name of a scenario: ``10Lx3A`` for 10 locations and 3 agents."""
    check_int("n_rooms", n_rooms, minimum=1)
    check_int("n_agents", n_agents, minimum=1)
    return f"{n_rooms}Lx{n_agents}A"


@dataclass(frozen=True)
class StoredPolicy:
    """A trained team read back from disk."""

    label: str
    config: TrainingConfig
    seed: int
    networks: tuple[QNetwork, ...]
    episode_rewards: np.ndarray
    transitions: int


def _siblings(folder: Path) -> tuple[Path, Path, Path]:
    """The lock file, the finished new set and the displaced old set of a save into ``folder``."""
    parent, name = folder.parent, folder.name
    return parent / f".{name}.lock", parent / f".{name}.swap-new", parent / f".{name}.swap-old"


# --- saving ------------------------------------------------------------------------------------------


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
    if not folder.exists() and _siblings(folder)[1].exists() and not force:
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
    path = _siblings(folder)[0]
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
    _, ready, old = _siblings(folder)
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
    _, ready, old = _siblings(folder)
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


# --- loading ---------------------------------------------------------------------------------------


def _field(path: Path, field: str, value: Any, rule: str) -> None:
    fail("manifest", str(path), f"field {field}={value!r}: {rule}")


def _non_finite(value: Any, where: str) -> str | None:
    """The dotted path of the first NaN or infinity in a parsed JSON value, if any."""
    if isinstance(value, float) and not math.isfinite(value):
        return where
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        if found := _non_finite(item, f"{where}.{key}" if where else str(key)):
            return found
    return None


def _read_manifest(folder: Path, fd: int) -> tuple[Path, dict[str, Any]]:
    path = folder / "manifest.json"
    try:
        data = read_bounded("manifest.json", MAX_MANIFEST_BYTES, name="manifest", dir_fd=fd)
    except (FileNotFoundError, IsADirectoryError):
        fail("directory", str(folder), "holds no manifest.json (train with `refimpl reproduce --train`)")
    except ValueError as exc:  # too large, or not a regular file: named by the manifest's path
        fail("manifest", str(path), str(exc).partition(": ")[2])
    manifest = read_json(data, "manifest", str(path), huge_ints=True)
    if not isinstance(manifest, dict) or manifest.get("format_version") != MANIFEST_VERSION:
        fail("manifest", str(path), f"must be a policy manifest of format_version {MANIFEST_VERSION}")
    if set(manifest) != {"format_version", "scenarios"} or not isinstance(manifest["scenarios"], dict):
        fail("manifest", str(path), "must hold exactly format_version and scenarios (labels to entries)")
    if where := _non_finite(manifest, ""):
        fail("manifest", str(path), f"field {where}: NaN and Infinity are not numbers a manifest may hold")
    if where := _huge(manifest, ""):
        fail("manifest", str(path), f"field {where}: an integer of more than {MAX_DIGITS} digits is no count "
             "or seed a manifest may hold")  # fmt: skip
    return path, manifest


def _huge(value: Any, where: str) -> str | None:
    """The dotted path of the first integer too long to parse (:class:`HugeInt`) in a parsed JSON value."""
    if isinstance(value, HugeInt):
        return where
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        if found := _huge(item, f"{where}.{key}" if where else str(key)):
            return found
    return None


def _plain_name(path: Path, field: str, name: Any) -> str:
    if (
        not isinstance(name, str)
        or name in ("", ".", "..", "manifest.json")
        or any(c in name for c in "/\\\0")
        or Path(name).name != name
    ):
        _field(path, field, name, "manifest file name must be a plain file name inside the policy folder")
    return name


def _read_file(
    folder: Path, fd: int, manifest: Path, field: str, name: str, digest: str, limit: int
) -> bytes:
    path = folder / name
    try:
        info = os.lstat(name, dir_fd=fd)
    except FileNotFoundError:
        fail("policy file", str(path), f"is missing (named by {field} of {manifest})")
    if stat.S_ISLNK(info.st_mode):
        inside = os.path.realpath(folder)
        if os.path.commonpath([inside, os.path.realpath(path)]) != inside:
            fail("policy file", str(path), f"is a link that leaves the policy folder (named by {field})")
    elif not stat.S_ISREG(info.st_mode):
        fail("policy file", str(path), "is not a regular file")
    hasher = hashlib.sha256()
    try:  # a link inside the folder to a FIFO or a device is refused on opening, without a wait
        data = read_bounded(name, limit, name="policy file", chunk=hasher.update, dir_fd=fd)
    except ValueError as exc:
        fail("policy file", str(path), str(exc).partition(": ")[2])
    if hasher.hexdigest() != digest:
        fail("policy file", str(path), "does not match the sha256 in the manifest (corrupted or replaced)")
    return data


def _load_entry(folder: Path, fd: int, manifest: Path, label: Any, entry: Any) -> StoredPolicy:
    where = f"scenarios.{label}"
    if not isinstance(entry, dict) or set(entry) != _ENTRY_KEYS:
        _field(manifest, where, sorted(entry) if isinstance(entry, dict) else entry,
               f"entry {label!r} is malformed: must hold exactly {sorted(_ENTRY_KEYS)}")  # fmt: skip
    raw = entry["config"]
    if not isinstance(raw, dict) or not isinstance(raw.get("hidden"), list):
        _field(manifest, f"{where}.config", raw, "must be a training config with a list of hidden widths")
    try:
        config = TrainingConfig(**(raw | {"hidden": tuple(raw["hidden"])}))
    except (TypeError, ValueError) as exc:
        fail("manifest", str(manifest), f"field {where}.config: {exc}")
    for key, minimum in (("seed", 0), ("episodes", 1), ("transitions", 1)):
        try:
            check_int(key, entry[key], minimum=minimum)
        except (TypeError, ValueError) as exc:
            fail("manifest", str(manifest), f"field {where}.{key}: {exc}")
    if label != scenario_label(config.n_rooms, config.n_agents):
        _field(manifest, where, label, f"label, config and number of networks disagree ({config.n_rooms} "
               f"rooms, {config.n_agents} agents)")  # fmt: skip
    names, digests = entry["networks"], entry["sha256"]
    if not isinstance(names, list) or len(names) != config.n_agents:
        _field(manifest, f"{where}.networks", names, f"label, config and number of networks disagree: "
               f"must list {config.n_agents} files")  # fmt: skip
    names = [_plain_name(manifest, f"{where}.networks[{j}]", n) for j, n in enumerate(names)]
    rewards_name = _plain_name(manifest, f"{where}.rewards", entry["rewards"])
    wanted = {*names, rewards_name}
    if (
        not isinstance(digests, dict)
        or set(digests) != wanted
        or len(wanted) != len(names) + 1
        or not all(isinstance(d, str) and len(d) == 64 and set(d) <= _HEX for d in digests.values())
    ):
        _field(
            manifest, f"{where}.sha256", digests, "must map each listed file, once, to its sha256 (64 hex)"
        )
    expected = (2 * (config.n_rooms + 1), *config.hidden, config.n_rooms + 1)
    networks = []
    for j, name in enumerate(names):
        data = _read_file(folder, fd, manifest, f"{where}.networks[{j}]", name, digests[name], MAX_FILE_BYTES)
        network = QNetwork(decode_layers(data, f"path={str(folder / name)!r}"))
        if network.layer_sizes != expected:
            fail("policy file", str(folder / name), f"has layer sizes {network.layer_sizes}; {where}.config "
                 f"(hidden {list(config.hidden)}) requires {expected}")  # fmt: skip
        networks.append(network)
    rewards_path = folder / rewards_name
    data = _read_file(folder, fd, manifest, f"{where}.rewards", rewards_name, digests[rewards_name],
                      MAX_REWARDS_BYTES)  # fmt: skip
    try:
        rewards = read_npy(data, f"path={str(rewards_path)!r}", kinds="f")
    except ValueError as exc:
        fail("policy file", str(rewards_path), f"is not a plain .npy array, nothing is unpickled ({exc})")
    if rewards.ndim != 1 or rewards.dtype.itemsize != 8 or rewards.size != entry["episodes"]:
        fail("policy file", str(rewards_path), f"must hold one float64 reward per training episode "
             f"({where}.episodes = {entry['episodes']})")  # fmt: skip
    if not np.all(np.isfinite(rewards)):
        fail("policy file", str(rewards_path), "holds NaN or infinite rewards")
    return StoredPolicy(
        label, config, entry["seed"], tuple(networks), rewards.astype(np.float64), entry["transitions"]
    )


def load_policies(directory: str | os.PathLike[str] = SHIPPED) -> dict[str, StoredPolicy]:
    """Read every team of a policy set, validating manifest, digests and network files (A-150, A-151).

    The set is read through its folder opened once, so a save that swaps a new set in meanwhile cannot
    mix the two; a reader that meets a swap (the folder it read is no longer the one at ``directory``)
    follows it and reads again (A-264). A save killed between its two renames left the whole new set
    beside the folder; it is read from there (the next save finishes the swap). Every problem with the
    content is one ``ValueError`` naming the file and the field; a missing folder or file is the
    ``OSError`` it is.
    """
    folder = Path(directory)
    for _ in range(_FOLLOWS):
        opened = _open_set(folder)
        if opened is None:  # no folder, or a file: the manifest check says so
            fail("directory", str(folder), "holds no manifest.json (train with `refimpl reproduce --train`)")
        where, fd = opened
        try:
            path, manifest = _read_manifest(where, fd)
            scenarios = manifest["scenarios"].items()
            return {label: _load_entry(where, fd, path, label, entry) for label, entry in scenarios}
        except (OSError, ValueError):
            if not _moved(where, fd):
                raise
        finally:
            os.close(fd)
    fail("directory", str(folder), f"was replaced by another save each of {_FOLLOWS} times it was read")


_FOLLOWS = 100  # swaps a reader follows before it gives up


def _open_set(folder: Path) -> tuple[Path, int] | None:
    """The folder of the set at ``folder`` and its descriptor: the folder itself or, between the two
    renames of a swap, the finished new set beside it; None if neither is a folder."""
    ready = _siblings(Path(os.path.abspath(folder)))[1]
    for where in (folder, ready, folder):  # the swap may rename ready to folder between two tries
        try:
            return where, os.open(where, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        except (FileNotFoundError, NotADirectoryError):
            continue
    return None


def _moved(where: Path, fd: int) -> bool:
    """Whether ``where`` no longer names the folder open as ``fd``: a save swapped it meanwhile."""
    opened = os.fstat(fd)
    try:
        now = os.stat(where)
    except OSError:
        return True
    return (now.st_dev, now.st_ino) != (opened.st_dev, opened.st_ino)


def require_scenarios(policies: dict[str, StoredPolicy], labels: list[str], source: str) -> None:
    """Refuse a policy set that lacks a scenario a command needs, naming the set and the labels."""
    if missing := [label for label in labels if label not in policies]:
        fail("manifest", source, f"field scenarios: lacks {missing}, which this command needs")
