"""Trained policies on disk: one ``.npz`` per agent network, the training rewards, and a manifest.

A policy set is a folder holding ``manifest.json`` and, per scenario label (``10Lx3A`` …), the files
``<label>-agent<j>.npz`` (:meth:`refimpl.qnet.QNetwork.save`, A-057) and ``<label>-rewards.npy`` (the
per-episode team reward of training, for Fig. 2). The manifest records each scenario's training config,
seed, episodes, transitions and the SHA-256 of every file; loading checks all of it and never unpickles.
The package ships one such set in ``refimpl/weights`` (:data:`SHIPPED`).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import fail
from .learning import TrainingConfig, TrainingResult
from .qnet import QNetwork

__all__ = ["MANIFEST_VERSION", "SHIPPED", "StoredPolicy", "load_policies", "save_policies", "scenario_label"]

MANIFEST_VERSION = 1
SHIPPED = Path(__file__).resolve().parent / "weights"


def scenario_label(n_rooms: int, n_agents: int) -> str:
    """The paper's name of a scenario: ``10Lx3A`` for 10 locations and 3 agents."""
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


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save_policies(results: list[TrainingResult], directory: str | os.PathLike[str]) -> Path:
    """Write trained teams and their manifest into ``directory`` (created if needed)."""
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    scenarios = {}
    for result in results:
        label = scenario_label(result.config.n_rooms, result.config.n_agents)
        files = []
        for j, network in enumerate(result.networks):
            name = f"{label}-agent{j}.npz"
            network.save(folder / name)
            files.append(name)
        rewards = f"{label}-rewards.npy"
        np.save(folder / rewards, np.asarray(result.episode_rewards, dtype="<f8"), allow_pickle=False)
        scenarios[label] = {
            "config": result.config.to_dict(),
            "seed": result.seed,
            "episodes": result.episodes,
            "transitions": result.transitions,
            "networks": files,
            "rewards": rewards,
            "sha256": {name: _sha256(folder / name) for name in [*files, rewards]},
        }
    manifest = {"format_version": MANIFEST_VERSION, "scenarios": scenarios}
    path = folder / "manifest.json"
    path.write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def _read_manifest(folder: Path) -> dict[str, Any]:
    path = folder / "manifest.json"
    if not path.is_file():
        fail("directory", str(folder), "holds no manifest.json (train with `refimpl reproduce --train`)")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        fail("manifest", str(path), f"is not valid JSON ({exc})")
    if not isinstance(manifest, dict) or manifest.get("format_version") != MANIFEST_VERSION:
        fail("manifest", str(path), f"must be a policy manifest of format_version {MANIFEST_VERSION}")
    if not isinstance(manifest.get("scenarios"), dict):
        fail("manifest", str(path), "must map scenario labels to entries")
    return manifest


def _checked_file(folder: Path, name: Any, digests: dict[str, str]) -> Path:
    if not isinstance(name, str) or Path(name).name != name or name not in digests:
        fail("manifest file name", name, "must be a plain file name listed with its sha256")
    path = folder / name
    if not path.is_file():
        fail("policy file", str(path), "is missing")
    if _sha256(path) != digests[name]:
        fail("policy file", str(path), "does not match the sha256 in the manifest (corrupted or replaced)")
    return path


def _load_rewards(path: Path) -> np.ndarray:
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        fail("policy file", str(path), f"is not a plain .npy array, nothing is unpickled ({exc})")


def load_policies(directory: str | os.PathLike[str] = SHIPPED) -> dict[str, StoredPolicy]:
    """Read every team of a policy set, validating manifest, digests and network files."""
    folder = Path(directory)
    manifest = _read_manifest(folder)
    loaded = {}
    for label, entry in manifest["scenarios"].items():
        try:
            config = TrainingConfig(**(entry["config"] | {"hidden": tuple(entry["config"]["hidden"])}))
            digests = dict(entry["sha256"])
            networks = tuple(QNetwork.load(_checked_file(folder, n, digests)) for n in entry["networks"])
            rewards_path = _checked_file(folder, entry["rewards"], digests)
            rewards = _load_rewards(rewards_path)
            seed, transitions = int(entry["seed"]), int(entry["transitions"])
        except (KeyError, TypeError, AttributeError) as exc:
            fail("manifest", str(folder / "manifest.json"), f"entry {label!r} is malformed ({exc!r})")
        if label != scenario_label(config.n_rooms, config.n_agents) or len(networks) != config.n_agents:
            fail("manifest", label, "label, config and number of networks disagree")
        expected = (2 * (config.n_rooms + 1), config.n_rooms + 1)
        if any((n.n_inputs, n.n_outputs) != expected for n in networks):
            fail("policy file", label, f"networks must map {expected[0]} inputs to {expected[1]} outputs")
        if rewards.ndim != 1 or rewards.dtype != np.float64 or rewards.size != entry.get("episodes"):
            fail("policy file", str(rewards_path), "must hold one float64 reward per training episode")
        loaded[label] = StoredPolicy(label, config, seed, networks, rewards, transitions)
    return loaded
