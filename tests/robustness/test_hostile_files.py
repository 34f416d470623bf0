"""Policy files, network files and vector files made by someone hostile: pickled, truncated, mismatched,
oversized payloads give one clear ValueError naming the file and never run code."""

import hashlib
import io
import json
import os
import pickle
import re
import struct
import subprocess
import sys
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
from refimpl.policy_saving import save_policies
from refimpl.policy_store import load_policies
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


# --- hostile files under a 1 GiB memory cap (issue 12) --------------------------------------------------

CAPPED = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
kind, path = sys.argv[1], sys.argv[2]
from refimpl.conformance.vectors import load_file
from refimpl.policy_store import load_policies
from refimpl.qnet import QNetwork
load = {"network": QNetwork.load, "set": load_policies, "vectors": load_file}[kind]
try:
    load(path)
except ValueError as exc:
    print("ValueError", exc)
except BaseException as exc:
    print("ESCAPED", type(exc).__name__, exc)
else:
    print("ACCEPTED")
"""


def under_one_gib(kind, path):
    """Run a loader on ``path`` in a child process whose address space is capped at 1 GiB."""
    env = os.environ | {
        "PYTHONPATH": str(Path(__file__).resolve().parents[2]),
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
    }
    command = [sys.executable, "-c", CAPPED, kind, str(path)]
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


def npy_header(descr, shape):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": descr, "fortran_order": False, "shape": shape})
    return header.getvalue()


def npz_members(**members):
    """An uncompressed .npz whose members are the given raw ``.npy`` bytes."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for name, content in members.items():
            archive.writestr(f"{name}.npy", content)
    return buffer.getvalue()


def valid_members():
    network = QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0))
    with zipfile.ZipFile(io.BytesIO(network.to_bytes())) as archive:
        return {info.filename[:-4]: archive.read(info) for info in archive.infolist()}


def zero_width_bomb():
    """~50 KB: ``activations`` claims 10**12 zero-width strings; ``.tolist()`` on it would need terabytes."""
    members = valid_members()
    members["activations"] = npy_header("<U0", (10**12,)) + bytes(50_000)
    return npz_members(**members)


def shape_claim():
    members = valid_members()
    members["W0"] = npy_header("<f8", (2**40, 2**20)) + bytes(64)
    return npz_members(**members)


def member_table_claim():
    content = bytearray(NET_BYTES())
    end = content.rfind(b"PK\x05\x06")
    content[end + 8 : end + 12] = struct.pack("<HH", 65535, 65535)
    return bytes(content)


def NET_BYTES():
    return QNetwork.init(6, 3, (3,), rng=np.random.default_rng(0)).to_bytes()


HOSTILE_NETWORKS = {
    "zero-width dtype claiming 10**12 items": (zero_width_bomb, r"dtype <U0 is refused"),
    "a shape of 2**60 floats over 64 bytes": (shape_claim, r"header claims shape \(1099511627776, 1048576\)"),
    "a member table of 65535 entries": (member_table_claim, r"member table claims 65535 members"),
    "an object member": (
        lambda: npz_members(**(valid_members() | {"W0": npy_header("|O", (2,)) + bytes(16)})),
        r"object arrays",
    ),
    "a structured dtype": (
        lambda: npz_members(**(valid_members() | {"b0": npy_header([("a", "<f8")], (3,)) + bytes(24)})),
        r"is refused here",
    ),
}


@pytest.mark.parametrize("kind", sorted(HOSTILE_NETWORKS))
def test_a_hostile_network_file_is_refused_under_one_gib(tmp_path, kind):
    content, problem = HOSTILE_NETWORKS[kind]
    path = tmp_path / "agent.npz"
    path.write_bytes(content())
    assert len(path.read_bytes()) < 100_000
    line = under_one_gib("network", path)
    assert line.startswith(f"ValueError path={str(path)!r}: ") and re.search(problem, line), line
    assert "\n" not in line


def sparse(path, size):
    with open(path, "wb") as handle:
        handle.truncate(size)


def hostile_set(tmp_path, kind):
    """A valid one-scenario policy set, then broken in one way."""
    folder = tiny_policy_set(tmp_path / "set")
    if kind == "a sparse 10 GB network file":
        sparse(folder / "2Lx1A-agent0.npz", 10 << 30)
    elif kind == "a sparse 10 GB manifest":
        sparse(folder / "manifest.json", 10 << 30)
    elif kind == "a zero-width bomb with its digest":
        replace_file(folder, "2Lx1A-agent0.npz", zero_width_bomb())
    elif kind == "rewards claiming 2**50 episodes":
        replace_file(folder, "2Lx1A-rewards.npy", npy_header("<f8", (2**50,)) + bytes(16))
    elif kind == "a manifest nested 100,000 deep":
        (folder / "manifest.json").write_text("[" * 100_000 + "]" * 100_000)
    return folder


HOSTILE_SETS = {
    "a sparse 10 GB network file": r"2Lx1A-agent0\.npz'?: is larger than the limit of 67,108,864 bytes",
    "a sparse 10 GB manifest": r"manifest\.json'?: is larger than the limit of 1,048,576 bytes",
    "a zero-width bomb with its digest": r"2Lx1A-agent0\.npz'?: not a readable \.npz archive .*<U0",
    "rewards claiming 2**50 episodes": r"2Lx1A-rewards\.npy'?: is not a plain \.npy array.*header claims",
    "a manifest nested 100,000 deep": r"manifest\.json'?: is not valid JSON here: it nests deeper",
}


@pytest.mark.parametrize("kind", sorted(HOSTILE_SETS))
def test_a_hostile_policy_set_is_refused_under_one_gib(tmp_path, kind):
    folder = hostile_set(tmp_path, kind)
    line = under_one_gib("set", folder)
    assert line.startswith("ValueError ") and re.search(HOSTILE_SETS[kind], line), line
    assert "\n" not in line


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (lambda text: "[" * 100_000 + "]" * 100_000, r"is nested too deeply to read"),
        (lambda text: text.replace('"output"', '"outcome"').replace('"error"', '"failure"'), r"case '"),
    ],
)
def test_a_deep_or_incomplete_vector_file_is_refused_naming_it_under_one_gib(tmp_path, edit, problem):
    path = vector_file(tmp_path, edit)
    line = under_one_gib("vectors", path)
    assert line.startswith(f"ValueError path={str(path)!r}: ") and re.search(problem, line), line
