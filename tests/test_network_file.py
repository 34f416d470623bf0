"""Tests for refimpl.network_file: the .npz format of a Q-network (A-057) and its bounded reading (A-150)."""

import io
import pickle
import re
import zipfile
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refimpl.network_file import FORMAT_VERSION
from refimpl.qnet import QNetwork


def random_layers(rng, sizes):
    return [
        (rng.standard_normal((n_in, n_out)), rng.standard_normal(n_out)) for n_in, n_out in pairwise(sizes)
    ]


def tiny_net():
    """No hidden layer, zero weights, biases (1, 2): q = (1, 2) whatever the input."""
    return QNetwork([(np.zeros((3, 2)), np.array([1.0, 2.0]))])


def case_study_net(seed=0):
    return QNetwork.init(22, 11, rng=np.random.default_rng(seed))


def test_save_load_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(11)
    net = QNetwork(random_layers(rng, [22, 64, 64, 11]))
    path = tmp_path / "agent0"  # no suffix: save writes exactly this path
    net.save(path)
    assert path.read_bytes() == net.to_bytes()
    loaded = QNetwork.load(path)
    for (W, b), (W2, b2) in zip(net.layers, loaded.layers, strict=True):
        assert W.tobytes() == W2.tobytes() and b.tobytes() == b2.tobytes()
    x = rng.standard_normal(22)
    np.testing.assert_array_equal(loaded(x), net(x))
    assert QNetwork.load(str(path)).to_bytes() == net.to_bytes()
    assert QNetwork.from_bytes(bytearray(net.to_bytes())).to_bytes() == net.to_bytes()


def test_saved_file_layout_is_plain_npz(tmp_path):
    path = tmp_path / "net.npz"
    case_study_net().save(path)
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == sorted(
            ["format_version", "layer_sizes", "activations", "W0", "b0", "W1", "b1", "W2", "b2"]
        )
        assert data["format_version"].dtype == np.int64 and int(data["format_version"]) == FORMAT_VERSION
        assert data["layer_sizes"].dtype == np.int64
        assert data["layer_sizes"].tolist() == [22, 64, 64, 11]
        assert data["activations"].dtype.kind == "U"
        assert data["activations"].tolist() == ["relu", "relu", "linear"]
        assert data["W1"].dtype == np.float64 and data["W1"].shape == (64, 64)


def npz_bytes(**arrays):
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def valid_arrays():
    W0, b0 = np.ones((2, 3)), np.zeros(3)
    W1, b1 = np.ones((3, 1)), np.zeros(1)
    return {
        "format_version": np.array(1, dtype=np.int64),
        "layer_sizes": np.array([2, 3, 1], dtype=np.int64),
        "activations": np.array(["relu", "linear"]),
        "W0": W0,
        "b0": b0,
        "W1": W1,
        "b1": b1,
    }


def test_valid_arrays_fixture_loads():
    assert QNetwork.from_bytes(npz_bytes(**valid_arrays())).layer_sizes == (2, 3, 1)


def test_big_endian_arrays_load():
    arrays = {key: value.astype(value.dtype.newbyteorder(">")) for key, value in valid_arrays().items()}
    net = QNetwork.from_bytes(npz_bytes(**arrays))
    assert net.to_bytes() == QNetwork.from_bytes(npz_bytes(**valid_arrays())).to_bytes()


def pickled_object_bytes():
    return pickle.dumps({"W0": np.ones((2, 2))})


def npy_bytes(array):
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def zip_with_raw_member():
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("format_version", b"1")
    return buffer.getvalue()


def with_changes(**changes):
    arrays = {**valid_arrays(), **changes}
    return npz_bytes(**{key: value for key, value in arrays.items() if value is not None})


BAD_FILES = {
    "random bytes": (lambda: np.random.default_rng(0).bytes(4000), r"not a readable \.npz archive"),
    "truncated": (lambda: case_study_net().to_bytes()[:26000], r"not a readable \.npz archive"),
    "pickle renamed": (pickled_object_bytes, r"not a readable \.npz archive .*pickled"),
    "np.save object array": (
        lambda: npy_bytes(np.array([{"a": 1}, None], dtype=object)),
        r"not a readable \.npz archive .*[Oo]bject arrays",
    ),
    "npz with object member": (
        lambda: with_changes(W0=np.array([None, 1], dtype=object)),
        r"not a readable \.npz archive .*[Oo]bject arrays",
    ),
    "bare npy": (lambda: npy_bytes(np.ones(3)), r"holds a single \.npy array, not an \.npz archive"),
    "raw zip member": (zip_with_raw_member, r"member 'format_version' is not a \.npy array"),
    "empty file": (lambda: b"", r"not a readable \.npz archive"),
    "no version": (lambda: with_changes(format_version=None), r"missing key 'format_version'"),
    "no sizes": (lambda: with_changes(layer_sizes=None), r"missing key 'layer_sizes'"),
    "no activations": (lambda: with_changes(activations=None), r"missing key 'activations'"),
    "future version": (
        lambda: with_changes(format_version=np.array(2)),
        r"unsupported format_version 2, expected 1",
    ),
    "float version": (
        lambda: with_changes(format_version=np.array(1.0)),
        r"format_version must be an integer scalar",
    ),
    "int32 sizes": (
        lambda: with_changes(layer_sizes=np.array([2, 3, 1], dtype=np.int32)),
        r"layer_sizes must be int64",
    ),
    "zero size": (lambda: with_changes(layer_sizes=np.array([2, 0, 1])), r"layer_sizes must be .* >= 1"),
    "one size": (
        lambda: with_changes(layer_sizes=np.array([2])),
        r"layer_sizes must be int64 of length >= 2",
    ),
    "missing layer": (lambda: with_changes(W1=None), r"missing keys \['W1'\] for layer_sizes \[2, 3, 1\]"),
    "extra key": (lambda: with_changes(W2=np.ones((1, 1))), r"unexpected keys \['W2'\]"),
    "sizes mismatch": (
        lambda: with_changes(layer_sizes=np.array([2, 4, 1])),
        r"W0 has shape \(2, 3\), layer_sizes \[2, 4, 1\] requires \(2, 4\)",
    ),
    "bias mismatch": (lambda: with_changes(b1=np.zeros(2)), r"b1 has shape \(2,\), .* requires \(1,\)"),
    "float32 weights": (
        lambda: with_changes(W1=np.ones((3, 1), dtype=np.float32)),
        r"W1 must be float64, got float32",
    ),
    "nan weights": (lambda: with_changes(b0=np.array([0.0, np.nan, 0.0])), r"b0 contains NaN or inf"),
    "wrong activation": (
        lambda: with_changes(activations=np.array(["sigmoid", "linear"])),
        r"activations must be \['relu', 'linear'\], got",
    ),
    "bytes activation": (
        lambda: with_changes(activations=np.array([b"relu", b"linear"])),
        r"activations must be",
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
def test_load_rejects_bad_file_naming_path(tmp_path, kind):
    content, problem = BAD_FILES[kind]
    path = tmp_path / "bad.npz"
    path.write_bytes(content())
    with pytest.raises(ValueError, match=re.escape(f"path={str(path)!r}: ") + problem):
        QNetwork.load(path)
    with pytest.raises(ValueError, match=r"data=<\d+ bytes>: " + problem):
        QNetwork.from_bytes(content())


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_damaged_archive_loads_or_raises_value_error(data):
    content = bytearray(tiny_net().to_bytes())
    if data.draw(st.booleans(), label="truncate"):
        content = content[: data.draw(st.integers(0, len(content) - 1), label="length")]
    else:
        index = data.draw(st.integers(0, len(content) - 1), label="index")
        content[index] ^= data.draw(st.integers(1, 255), label="xor")
    try:
        net = QNetwork.from_bytes(bytes(content))
    except ValueError as exc:
        assert str(exc).startswith(f"data=<{len(content)} bytes>: ")
    else:  # a flipped weight byte gives another valid network
        assert net.layer_sizes == (3, 2)


def test_load_argument_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        QNetwork.load(tmp_path / "missing.npz")
    with pytest.raises(TypeError, match=r"path=3: must be a str or os.PathLike"):
        QNetwork.load(3)
    with pytest.raises(TypeError, match=r"path=None: must be a str or os.PathLike"):
        tiny_net().save(None)
    with pytest.raises(TypeError, match=r"data='abc': must be bytes"):
        QNetwork.from_bytes("abc")
