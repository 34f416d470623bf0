"""The network file format: a Q-network as an uncompressed ``.npz`` archive of plain arrays (A-057).

Members: ``format_version`` (int64 scalar), ``layer_sizes`` (int64), ``activations`` (fixed-width
unicode, one per layer) and ``W0, b0, W1, b1, ...`` (float64), all stored little-endian, uncompressed,
with fixed zip timestamps. No object arrays, no pickle; the same network always gives the same bytes.

Reading treats the file as hostile and allocates nothing that a header merely claims (A-150): the file is
at most :data:`MAX_FILE_BYTES`; the archive holds at most :data:`MAX_MEMBERS` stored (never compressed)
members; every ``.npy`` header is read and checked first — a numeric or non-empty unicode dtype, no
objects, a shape whose byte count is exactly the member's stored data — and only then is the data read.
So a file can never grow in memory beyond its own size. :func:`read_npy` applies the same checks to a
single ``.npy`` file (the rewards of a policy set).
"""

from __future__ import annotations

import io
import os
import struct
import zipfile
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._validation import fail, read_bounded
from .files import always, write_file

__all__ = [
    "FORMAT_VERSION",
    "MAX_FILE_BYTES",
    "MAX_MEMBERS",
    "decode_layers",
    "encode_layers",
    "read_network_file",
    "read_npy",
    "read_npz",
    "write_network_file",
]

FORMAT_VERSION = 1
"""Version of the ``.npz`` layout written by :func:`encode_layers` (A-057)."""

MAX_FILE_BYTES = 64 << 20
"""Largest network file read (64 MiB: a network of two 2,000-unit hidden layers is 32 MiB), A-150."""

MAX_MEMBERS = 64
"""Most members an archive may hold (3 + 2 per layer: up to 30 layers), A-150."""

_HIDDEN_ACTIVATION = "relu"
_OUTPUT_ACTIVATION = "linear"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed member timestamp: same network -> same file bytes
_MAX_ACTIVATION_CHARS = 16
_NUMERIC_KINDS = "iuf"

Layers = list[tuple[np.ndarray, np.ndarray]]


def activations(n_layers: int) -> list[str]:
    """The activation names of a network of ``n_layers`` layers: ReLU hidden, linear output (A-050)."""
    return [_HIDDEN_ACTIVATION] * (n_layers - 1) + [_OUTPUT_ACTIVATION]


def encode_layers(layers: Sequence[tuple[np.ndarray, np.ndarray]]) -> bytes:
    """The ``.npz`` file content of a network given as its ``(W, b)`` pairs (A-057)."""
    sizes = [layers[0][0].shape[0], *(W.shape[1] for W, _ in layers)]
    arrays = {
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
        "layer_sizes": np.array(sizes, dtype=np.int64),
        "activations": np.array(activations(len(layers))),
    }
    for index, (W, b) in enumerate(layers):
        arrays[f"W{index}"] = W
        arrays[f"b{index}"] = b
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for name, array in arrays.items():
            member = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            member.create_system = 3  # the Unix value on every platform
            little_endian = array.astype(array.dtype.newbyteorder("<"), copy=False)
            with archive.open(member, "w") as stream:
                np.lib.format.write_array(stream, little_endian, allow_pickle=False)
    return buffer.getvalue()


def check_path(path: Any) -> str:
    """``path`` as a string, exactly as given (no suffix, no expansion); ``TypeError`` if not a path."""
    if not isinstance(path, (str, os.PathLike)):
        fail("path", path, "must be a str or os.PathLike", TypeError)
    return os.fspath(path)


def write_network_file(layers: Sequence[tuple[np.ndarray, np.ndarray]], path: str | os.PathLike[str]) -> None:
    """Write :func:`encode_layers` to ``path`` exactly (no suffix is added)."""
    data = encode_layers(layers)
    write_file(check_path(path), data, replace=always)  # atomically, never through a link


def read_network_file(path: str | os.PathLike[str]) -> Layers:
    """The ``(W, b)`` pairs of the network file at ``path``, read within :data:`MAX_FILE_BYTES`."""
    shown = check_path(path)
    return decode_layers(read_bounded(shown, MAX_FILE_BYTES), f"path={shown!r}")


def decode_layers(data: bytes, source: str) -> Layers:
    """Parse ``.npz`` bytes into checked ``(W, b)`` pairs; every problem is ``ValueError(source: ...)``."""
    _check_bytes(data, source)
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"{source}: larger than the limit of {MAX_FILE_BYTES:,} bytes for a network (A-150)")
    arrays = read_npz(data, source)
    for key in ("format_version", "layer_sizes", "activations"):
        if key not in arrays:
            raise ValueError(f"{source}: missing key {key!r}")
    version = arrays["format_version"]
    if version.shape != () or version.dtype.kind not in "iu":
        raise ValueError(f"{source}: format_version must be an integer scalar, got {version!r}")
    if int(version) != FORMAT_VERSION:
        raise ValueError(f"{source}: unsupported format_version {int(version)}, expected {FORMAT_VERSION}")
    sizes = arrays["layer_sizes"]
    if (
        (sizes.dtype.kind, sizes.dtype.itemsize) != ("i", 8)
        or sizes.ndim != 1
        or sizes.size < 2
        or np.any(sizes < 1)
    ):
        raise ValueError(
            f"{source}: layer_sizes must be int64 of length >= 2 with entries >= 1, got {sizes!r}"
        )
    widths = [int(n) for n in sizes]
    n_layers = len(widths) - 1
    expected = {"format_version", "layer_sizes", "activations"}
    expected |= {f"{kind}{i}" for i in range(n_layers) for kind in "Wb"}
    if missing := sorted(expected - arrays.keys()):
        raise ValueError(f"{source}: missing keys {missing} for layer_sizes {widths}")
    if unexpected := sorted(arrays.keys() - expected):
        raise ValueError(f"{source}: unexpected keys {unexpected}")
    names = arrays["activations"]
    if names.dtype.kind != "U" or names.tolist() != activations(n_layers):
        raise ValueError(f"{source}: activations must be {activations(n_layers)}, got {names!r}")
    layers = []
    for i in range(n_layers):
        shapes = {f"W{i}": (widths[i], widths[i + 1]), f"b{i}": (widths[i + 1],)}
        for key, shape in shapes.items():
            array = arrays[key]
            if (array.dtype.kind, array.dtype.itemsize) != ("f", 8):  # float64, either byte order
                raise ValueError(f"{source}: {key} must be float64, got {array.dtype}")
            if array.shape != shape:
                raise ValueError(
                    f"{source}: {key} has shape {array.shape}, layer_sizes {widths} requires {shape}"
                )
            if not np.all(np.isfinite(array)):
                raise ValueError(f"{source}: {key} contains NaN or inf")
        layers.append((arrays[f"W{i}"], arrays[f"b{i}"]))
    return layers


def read_npy(data: bytes, source: str, *, kinds: str = _NUMERIC_KINDS) -> np.ndarray:
    """One ``.npy`` array from bytes, its header checked before any allocation (A-150): a dtype of one of
    the numpy ``kinds`` (never objects, never zero-width), and exactly as many data bytes as the shape
    claims. Anything else is ``ValueError(source: ...)``; nothing is unpickled."""
    _check_bytes(data, source)
    if not isinstance(kinds, str):
        fail("kinds", kinds, "must be a string of numpy dtype kinds", TypeError)
    if data[:1] == b"\x80":
        raise ValueError(f"{source}: not a readable .npy array (it holds pickled data; nothing is unpickled)")
    stream = io.BytesIO(data)
    dtype, shape, fortran = _read_header(stream, source, kinds)
    body = data[stream.tell() :]
    count = 1
    for n in shape:
        count *= n
    if count * dtype.itemsize != len(body):
        raise ValueError(
            f"{source}: header claims shape {shape} of {dtype} ({count * dtype.itemsize:,} bytes) but "
            f"{len(body):,} bytes of data follow"
        )
    array = np.frombuffer(body, dtype=dtype, count=count).reshape(shape, order="F" if fortran else "C")
    return array.copy()


def _check_bytes(data: Any, source: Any) -> None:
    if not isinstance(data, bytes):
        fail("data", data, "must be bytes", TypeError)
    if not isinstance(source, str):
        fail("source", source, "must be a str naming where the bytes come from", TypeError)


def _read_header(stream: io.BytesIO, source: str, kinds: str) -> tuple[np.dtype[Any], tuple[int, ...], bool]:
    try:
        version = np.lib.format.read_magic(stream)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
        else:
            raise ValueError(f"unsupported .npy version {version}")
    except Exception as exc:  # numpy's header parser raises ValueError, SyntaxError, struct errors …
        raise ValueError(f"{source}: not a readable .npy array ({type(exc).__name__}: {exc})") from None
    if dtype.hasobject:
        raise ValueError(f"{source}: holds object arrays, which are refused (nothing is unpickled)")
    if dtype.kind not in kinds or dtype.itemsize == 0 or dtype.fields is not None or dtype.subdtype:
        raise ValueError(
            f"{source}: dtype {dtype} is refused here (allowed: numpy kinds {kinds!r}, non-empty)"
        )
    if any(n < 0 for n in shape):
        raise ValueError(f"{source}: shape {shape} has a negative size")
    return dtype, shape, fortran


def _check_directory(data: bytes, source: str) -> None:
    """Refuse, from the end-of-archive record alone, an archive whose member table is large or zip64."""
    end = data.rfind(b"PK\x05\x06", max(0, len(data) - (1 << 16) - 22))
    if end < 0 or len(data) < end + 22:
        return  # not a zip archive: the caller says what it is
    entries, directory_size = struct.unpack("<xxxxxxxxxxHI", data[end : end + 16])
    zip64 = end >= 20 and data[end - 20 : end - 16] == b"PK\x06\x07"
    if entries > MAX_MEMBERS or directory_size > MAX_MEMBERS * 1024 or zip64:
        raise ValueError(
            f"{source}: not a readable .npz archive (its member table claims {entries} members, "
            f"{directory_size:,} bytes or zip64 records; at most {MAX_MEMBERS} plain members are read, A-150)"
        )


def read_npz(data: bytes, source: str, *, kinds: str = _NUMERIC_KINDS) -> dict[str, np.ndarray]:
    """Every member of an ``.npz`` archive held in memory, each header checked before its data is read
    (A-150): plain (uncompressed) ``.npy`` members of the numpy ``kinds`` (a network file's
    ``activations`` are strings), nothing unpickled; every problem is ``ValueError(source: ...)``."""
    _check_bytes(data, source)
    if not isinstance(kinds, str):
        fail("kinds", kinds, "must be a string of numpy dtype kinds", TypeError)
    if not data.startswith(b"PK"):
        if data.startswith(b"\x93NUMPY"):
            try:
                read_npy(data, "a single .npy array", kinds=_NUMERIC_KINDS + "bcSU")
            except ValueError as exc:  # object arrays are named as such
                raise ValueError(f"{source}: not a readable .npz archive ({exc})") from None
            raise ValueError(f"{source}: holds a single .npy array, not an .npz archive")
        kind = "it holds pickled data; nothing is unpickled" if data[:1] == b"\x80" else "not a zip archive"
        raise ValueError(f"{source}: not a readable .npz archive ({kind})")
    _check_directory(data, source)
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except Exception as exc:  # zipfile, zlib and struct each raise their own types on a damaged archive
        raise ValueError(f"{source}: not a readable .npz archive ({type(exc).__name__}: {exc})") from None
    arrays: dict[str, np.ndarray] = {}
    with archive:
        for info in archive.infolist():
            if info.compress_type != zipfile.ZIP_STORED:
                raise ValueError(
                    f"{source}: member {info.filename!r} is compressed; refimpl writes uncompressed .npz "
                    "files and refuses compressed members, which could inflate far beyond the file (A-057)"
                )
            if not info.filename.endswith(".npy"):
                raise ValueError(f"{source}: member {info.filename!r} is not a .npy array")
            key = info.filename[: -len(".npy")]
            if key in arrays:
                raise ValueError(f"{source}: member {info.filename!r} appears twice")
            if info.file_size != info.compress_size or info.file_size > len(data):
                raise ValueError(f"{source}: member {info.filename!r} claims more bytes than the file holds")
            try:
                content = archive.read(info)
            except Exception as exc:
                raise ValueError(
                    f"{source}: not a readable .npz archive ({type(exc).__name__}: {exc})"
                ) from None
            try:
                member = f"member {info.filename!r}"
                arrays[key] = read_npy(content, member, kinds="SU" if key == "activations" else kinds)
            except ValueError as exc:
                raise ValueError(f"{source}: not a readable .npz archive ({exc})") from None
    if (
        arrays.get("activations") is not None
        and arrays["activations"].dtype.itemsize > 4 * _MAX_ACTIVATION_CHARS
    ):
        raise ValueError(f"{source}: activations are longer than {_MAX_ACTIVATION_CHARS} characters")
    return arrays
