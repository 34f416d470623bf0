"""Trained policies on disk: one ``.npz`` per agent network, the training rewards, and a manifest.

A policy set is a folder holding ``manifest.json`` and, per scenario label (``10Lx3A`` …), the files
``<label>-agent<j>.npz`` (:mod:`refimpl.network_file`, A-057) and ``<label>-rewards.npy`` (the
per-episode team reward of training, for Fig. 2). The manifest records each scenario's training config,
seed, episodes, transitions and the SHA-256 of every file; loading checks all of it, within fixed size
limits, and never unpickles (A-150, A-151). The package ships one such set in ``refimpl/weights``
(:data:`SHIPPED`).

Saving, atomic at the level of the set (A-152), is :mod:`refimpl.policy_saving`; this module holds the
format and the reader, which follows a save that replaces the set while it reads (A-264).
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import MAX_DIGITS, HugeInt, check_int, fail, read_bounded, read_json
from .learning import TrainingConfig
from .network_file import MAX_FILE_BYTES, decode_layers, read_npy
from .qnet import QNetwork

__all__ = [
    "MANIFEST_VERSION",
    "SHIPPED",
    "StoredPolicy",
    "load_policies",
    "require_scenarios",
    "scenario_label",
]

MANIFEST_VERSION = 1
SHIPPED = Path(__file__).resolve().parent / "weights"
MAX_MANIFEST_BYTES = 1 << 20
MAX_REWARDS_BYTES = 64 << 20  # 8 million episodes
_ENTRY_KEYS = {"config", "seed", "episodes", "transitions", "networks", "rewards", "sha256"}
_HEX = frozenset("0123456789abcdef")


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


def swap_paths(folder: Path) -> tuple[Path, Path, Path]:
    """The lock file, the finished new set and the displaced old set of a save into ``folder``."""
    parent, name = folder.parent, folder.name
    return parent / f".{name}.lock", parent / f".{name}.swap-new", parent / f".{name}.swap-old"


# --- loading ---------------------------------------------------------------------------------------


def _field(path: Path, field: str, value: Any, rule: str) -> None:
    fail("manifest", str(path), f"field {field}={value!r}: {rule}")


def _first(value: Any, found: Callable[[Any], bool], where: str = "") -> str | None:
    """The dotted path of the first item of a parsed JSON value (the value itself included) for which
    ``found`` holds, if any."""
    if found(value):
        return where
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        if (path := _first(item, found, f"{where}.{key}" if where else str(key))) is not None:
            return path
    return None


def _non_finite(value: Any) -> bool:
    return isinstance(value, float) and not math.isfinite(value)


def _huge(value: Any) -> bool:
    """An integer too long to parse (:class:`HugeInt`)."""
    return isinstance(value, HugeInt)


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
    if (where := _first(manifest, _non_finite)) is not None:
        fail("manifest", str(path), f"field {where}: NaN and Infinity are not numbers a manifest may hold")
    if (where := _first(manifest, _huge)) is not None:
        fail("manifest", str(path), f"field {where}: an integer of more than {MAX_DIGITS} digits is no count "
             "or seed a manifest may hold")  # fmt: skip
    return path, manifest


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
    ready = swap_paths(Path(os.path.abspath(folder)))[1]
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
