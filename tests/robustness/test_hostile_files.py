"""Policy files, network files and vector files made by someone hostile: pickled, truncated, mismatched,
oversized payloads give one clear ValueError naming the file and never run code."""

import hashlib
import io
import json
import os
import pickle
import re
import tempfile
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from refimpl.conformance.vectors import VECTORS_DIR, load_file
from refimpl.learning import TrainingConfig, TrainingResult
from refimpl.mission import run_mission
from refimpl.policies import PolicyError
from refimpl.policy_store import load_policies, save_policies
from refimpl.qnet import QNetwork

# --- 3. policy files ------------------------------------------------------------------------------------


class Trap:
    """Unpickling this object creates a directory: proof that a loader ran code from a file."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def npz_with(**arrays):
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def npy_with(array):
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


PICKLED = {
    "raw pickle": lambda trap: pickle.dumps(trap),
    "pickled network dict": lambda trap: pickle.dumps({"W0": np.ones((2, 2)), "trap": trap}),
    ".npy object array": lambda trap: npy_with(np.array([trap, None], dtype=object)),
    ".npz object member": lambda trap: npz_with(
        format_version=np.array(1), layer_sizes=np.array([1, 1]), W0=np.array([trap], dtype=object)
    ),
}


@pytest.mark.parametrize("kind", sorted(PICKLED))
def test_loaders_refuse_pickled_payloads_without_running_them(tmp_path, kind):
    marker = tmp_path / "code-ran"
    content = PICKLED[kind](Trap(marker))
    path = tmp_path / "policy.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: not a readable .npz archive")):
        QNetwork.load(path)
    with pytest.raises(ValueError, match=r"data=<\d+ bytes>: not a readable \.npz archive"):
        QNetwork.from_bytes(content)
    assert not marker.exists(), "a loader unpickled the payload"


def test_the_trap_works():
    """The test above can fail: unpickling the payload does run its code."""
    with tempfile.TemporaryDirectory() as folder:
        marker = Path(folder) / "code-ran"
        pickle.loads(pickle.dumps(Trap(marker)))  # on purpose, on our own payload
        assert marker.is_dir()


def saved(tmp_path, n_inputs, n_outputs, scale=1.0):
    network = QNetwork.init(n_inputs, n_outputs, (4,), rng=np.random.default_rng(0))
    layers = [(W * scale, b) for W, b in network.layers]
    path = tmp_path / "policy.npz"
    QNetwork(layers).save(path)
    return QNetwork.load(path)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the 1e300 weights, on purpose
@pytest.mark.parametrize(
    ("n_inputs", "n_outputs", "scale", "problem"),
    [
        (20, 11, 1.0, r"x=.*must have shape \(20,\) or \(B, 20\), got \(22,\)"),
        (22, 9, 1.0, r"q_function returned .*expected 11 finite action values"),
        (22, 11, 1e300, r"q_function returned array\(\[ inf, -inf.*expected 11 finite action values"),
    ],
)
def test_a_mismatched_or_overflowing_policy_file_fails_the_mission_naming_agent_and_step(
    tmp_path, n_inputs, n_outputs, scale, problem
):
    network = saved(tmp_path, n_inputs, n_outputs, scale)
    with pytest.raises(PolicyError, match=r"(?s)agent 0 at step 1: its policy failed: " + problem):
        run_mission(10, 3, [network], rng=np.random.default_rng(0))


def test_a_directory_or_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(IsADirectoryError):
        QNetwork.load(tmp_path)
    with pytest.raises(FileNotFoundError):
        QNetwork.load(tmp_path / "nothing.npz")


def tiny_policy_set(folder):
    """A one-agent policy set of a 2-room PSE, written by the public writer."""
    config = TrainingConfig(n_rooms=2, n_agents=1, transitions=1, hidden=(3,))
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0))
    save_policies([TrainingResult(config, 0, (network,), np.zeros(2), 1)], folder)
    return folder


def replace_file(folder, name, content):
    """Overwrite a policy file and update its digest, as someone who controls the folder could."""
    (folder / name).write_bytes(content)
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest["scenarios"]["2Lx1A"]["sha256"][name] = hashlib.sha256(content).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")


@pytest.mark.parametrize(
    ("name", "kind", "problem"),
    [
        ("2Lx1A-agent0.npz", "raw pickle", r"not a readable \.npz archive"),
        ("2Lx1A-agent0.npz", ".npz object member", r"not a readable \.npz archive .*[Oo]bject arrays"),
        ("2Lx1A-rewards.npy", ".npy object array", r"is not a plain \.npy array, nothing is unpickled"),
        ("2Lx1A-rewards.npy", "raw pickle", r"is not a plain \.npy array, nothing is unpickled"),
    ],
)
def test_the_policy_store_refuses_pickles_with_valid_digests(tmp_path, name, kind, problem):
    folder = tiny_policy_set(tmp_path / "set")
    assert load_policies(folder)["2Lx1A"].networks[0].layer_sizes == (6, 3, 3)
    marker = tmp_path / "code-ran"
    replace_file(folder, name, PICKLED[kind](Trap(marker)))
    with pytest.raises(ValueError, match=re.escape(name) + r".*: " + problem):
        load_policies(folder)
    assert not marker.exists(), "the policy store unpickled the payload"


@pytest.mark.parametrize(
    "name", ["/etc/passwd", "../set/2Lx1A-agent0.npz", "sub/2Lx1A-agent0.npz", "", 7, "..", ".", "a\\b"]
)
def test_the_policy_store_reads_only_plain_names_inside_its_folder(tmp_path, name):
    folder = tiny_policy_set(tmp_path / "set")
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest["scenarios"]["2Lx1A"]["networks"] = [name]
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
    with pytest.raises(
        ValueError,
        match=r"manifest=.*: field scenarios.2Lx1A.networks\[0\]=.*: .*must be a plain file name",
    ):
        load_policies(folder)


def vector_file(tmp_path, edit):
    """A copy of a shipped conformance vector file, broken by ``edit`` (text -> text)."""
    source = next(p for p in sorted(VECTORS_DIR.glob("*.json")) if p.name != "schema.json")
    path = tmp_path / source.name
    path.write_text(edit(source.read_text(encoding="utf-8")), encoding="utf-8")
    return path


def test_a_vector_file_that_is_not_one_is_refused_naming_the_path(tmp_path):
    path = vector_file(tmp_path, lambda text: "[1, 2]")
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: is not a vector file")):
        load_file(path)


def test_a_truncated_vector_file_names_the_path(tmp_path):
    path = vector_file(tmp_path, lambda text: text[: len(text) // 2])
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}")):
        load_file(path)


@pytest.mark.parametrize("key", ['"functions"', '"id"'])
def test_a_vector_file_missing_a_key_is_a_clear_value_error(tmp_path, key):
    path = vector_file(tmp_path, lambda text: text.replace(key, '"renamed"', 1))
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}")):
        load_file(path)


def deflated_bomb(n_floats):
    """A valid-looking .npz whose one compressed member inflates to ``n_floats`` float64 zeros."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (n_floats,)}
    )
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive, archive.open("W0.npy", "w") as member:
        member.write(header.getvalue())
        zeros = bytes(1 << 20)
        for _ in range(8 * n_floats >> 20):
            member.write(zeros)
    return buffer.getvalue()


def test_a_compressed_bomb_is_refused_before_it_inflates():
    content = deflated_bomb(5 << 20)
    assert len(content) < 100_000
    tracemalloc.start()
    try:
        with pytest.raises(ValueError):
            QNetwork.from_bytes(content)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * len(content) + (1 << 20), f"peak {peak} bytes for a {len(content)}-byte file"
