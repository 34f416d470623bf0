"""The numpy Q-network: the learned decision function behind each agent's policy.

A policy of an independent learner, Eq. (2), §II-B, is read off a Q-network: ``q = Q(s)`` gives one
action value per action and the agent acts greedily on it (Eq. (7), §III-A restricts the argmax to
the first ``e`` outputs). The case study (§IV) trains one network per agent; the input encoding and
the training targets live with the learning code, this module only provides the function
approximator, its gradients, the optimiser and the file format.

The network is a multilayer perceptron (A-050): ``a_0 = x``, ``a_l = relu(a_{l-1} W_l + b_l)`` for the
hidden layers and a linear output layer ``q = a_{L-1} W_L + b_L``. ``W_l`` has shape ``(n_in, n_out)``
(row-vector convention, A-056), so one input is a 1-D array and a batch is a 2-D array of rows.
"""

from __future__ import annotations

import io
import os
import zipfile
from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import Any

import numpy as np

from refimpl._validation import check_int, check_real_array, fail

__all__ = ["FORMAT_VERSION", "Adam", "QNetwork", "train_step"]

FORMAT_VERSION = 1
"""Version of the ``.npz`` layout written by :meth:`QNetwork.save` (A-057)."""

_HIDDEN_ACTIVATION = "relu"
_OUTPUT_ACTIVATION = "linear"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed member timestamp: same network -> same file bytes

Layers = list[tuple[np.ndarray, np.ndarray]]


class QNetwork:
    """A ReLU multilayer perceptron with a linear output layer mapping an input to action values: the
    q_i behind π_i of Eq. (2), §II-B, and of Eq. (7), §III-A (A-050).

    ``QNetwork(layers)`` takes a non-empty sequence of ``(W, b)`` pairs, ``W`` of shape
    ``(n_in, n_out)`` and ``b`` of shape ``(n_out,)``, chaining layer to layer; the arrays are copied
    to private float64 storage. The network is mutable only through :meth:`Adam.step`.
    """

    def __init__(self, layers: Sequence[tuple[Any, Any]]) -> None:
        checked = _check_layers("layers", layers)
        self._layers: Layers = checked
        self._hidden = tuple(checked[:-1])
        self._output = checked[-1]
        self._views = tuple((_read_only(W), _read_only(b)) for W, b in checked)
        self._single = (checked[0][0].shape[0],)  # the shape of one input

    @classmethod
    def init(
        cls,
        n_inputs: int,
        n_outputs: int,
        hidden: Sequence[int] = (64, 64),
        *,
        rng: np.random.Generator,
    ) -> QNetwork:
        """Return a freshly initialised network; A-050, A-051.

        Hidden layers get He-uniform weights, ``U(-sqrt(6/n_in), +sqrt(6/n_in))``; the linear
        output layer gets Glorot-uniform weights, ``U(±sqrt(6/(n_in+n_out)))``; all biases are 0.
        Weights are drawn layer by layer, row-major, from ``rng`` only.
        """
        sizes = _layer_sizes(n_inputs, n_outputs, hidden)
        if not isinstance(rng, np.random.Generator):
            fail("rng", rng, "must be a numpy.random.Generator", TypeError)
        layers = []
        for index, (n_in, n_out) in enumerate(pairwise(sizes)):
            is_output = index == len(sizes) - 2
            limit = np.sqrt(6.0 / (n_in + n_out)) if is_output else np.sqrt(6.0 / n_in)
            W = rng.uniform(-limit, limit, size=(n_in, n_out))
            layers.append((W, np.zeros(n_out)))
        return cls(layers)

    @property
    def layers(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """The ``(W, b)`` pairs, input layer first, as read-only views of the live parameters."""
        return self._views

    @property
    def layer_sizes(self) -> tuple[int, ...]:
        """``(n_inputs, hidden..., n_outputs)``."""
        return (self._layers[0][0].shape[0], *(W.shape[1] for W, _ in self._layers))

    @property
    def n_inputs(self) -> int:
        """Length of one input vector."""
        return self._layers[0][0].shape[0]

    @property
    def n_outputs(self) -> int:
        """Number of action values produced (one per action)."""
        return self._output[0].shape[1]

    def forward(self, x: Any) -> np.ndarray:
        """Return the action values ``q``: shape ``(n_outputs,)`` for one input of shape
        ``(n_inputs,)``, shape ``(B, n_outputs)`` for a batch of shape ``(B, n_inputs)``; A-050.

        The input must be finite. A batch row equals the single-input result up to the rounding of
        the BLAS kernel (matrix-matrix versus matrix-vector products sum in different orders).
        """
        single = type(x) is np.ndarray and x.dtype == np.float64 and x.shape == self._single
        if single and np.isfinite(x).all():  # one float64 input: only the finiteness is left to check
            return self._forward_unchecked(x)
        x = check_real_array("x", x)
        if x.ndim not in (1, 2) or x.shape[-1] != self.n_inputs:
            fail("x", x, f"must have shape ({self.n_inputs},) or (B, {self.n_inputs}), got {x.shape}")
        return self._forward_unchecked(x)

    __call__ = forward

    def _adopt(self, layers: Layers) -> None:
        """Use ``layers`` (arrays of this network's shapes, already holding its values) as the live
        parameters: the training twin stacks a team's parameters and rebinds each network to its rows."""
        self._layers = list(layers)
        self._hidden = tuple(self._layers[:-1])
        self._output = self._layers[-1]
        self._views = tuple((_read_only(W), _read_only(b)) for W, b in self._layers)

    def _forward_unchecked(self, x: np.ndarray) -> np.ndarray:
        """:meth:`forward` without validation, for float64 input of the right shape."""
        h = x
        for W, b in self._hidden:
            h = np.dot(h, W)  # np.dot: less call overhead than @ for one input
            h += b
            np.maximum(h, 0.0, out=h)
        W, b = self._output
        q = np.dot(h, W)
        q += b
        return q

    def loss_and_gradients(self, x: Any, targets: Any, mask: Any = None) -> tuple[float, Layers]:
        """Return the masked mean-squared error on a batch and its gradient per ``(W, b)``; A-052,
        A-054.

        ``x`` is ``(B, n_inputs)``, ``targets`` and ``mask`` are ``(B, n_outputs)``; ``mask`` holds
        0/1 (or bools) and defaults to all ones. The loss is ``sum(mask * (q - targets)**2) /
        sum(mask)``: the mean over the selected entries, so a one-hot mask of taken actions gives
        the mean squared error per sample, and no mask gives the plain mean over all ``B *
        n_outputs`` entries. ``targets`` must be finite everywhere, also where ``mask`` is 0.
        """
        x, targets, mask = self._check_batch(x, targets, mask)
        activations = [x]
        for W, b in self._hidden:
            activations.append(np.maximum(activations[-1] @ W + b, 0.0))
        W_out, b_out = self._output
        error = mask * (activations[-1] @ W_out + b_out - targets)
        count = float(mask.sum())
        loss = float(np.sum(error * error)) / count
        delta = (2.0 / count) * error  # dloss/dq
        gradients: Layers = []
        for depth in range(len(self._layers) - 1, -1, -1):
            a_prev = activations[depth]
            gradients.append((a_prev.T @ delta, delta.sum(axis=0)))
            if depth > 0:
                delta = (delta @ self._layers[depth][0].T) * (a_prev > 0.0)
        gradients.reverse()
        return loss, gradients

    def _check_batch(self, x: Any, targets: Any, mask: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = check_real_array("x", x, ndim=2)
        if x.shape[0] < 1 or x.shape[1] != self.n_inputs:
            fail("x", x, f"must have shape (B, {self.n_inputs}) with B >= 1, got {x.shape}")
        expected = (x.shape[0], self.n_outputs)
        targets = check_real_array("targets", targets, ndim=2)
        if targets.shape != expected:
            fail("targets", targets, f"must have shape {expected} (B, n_outputs), got {targets.shape}")
        if mask is None:
            return x, targets, np.ones(expected)
        if isinstance(mask, np.ndarray) and mask.dtype == bool:
            mask = mask.astype(np.float64)
        mask = check_real_array("mask", mask, ndim=2)
        if mask.shape != expected:
            fail("mask", mask, f"must have shape {expected} (B, n_outputs), got {mask.shape}")
        if not np.all((mask == 0.0) | (mask == 1.0)):
            fail("mask", mask, "entries must be 0 or 1")
        if not mask.any():
            fail("mask", mask, "must select at least one entry (contain a 1)")
        return x, targets, mask

    def _parameters(self) -> list[np.ndarray]:
        """The live parameter arrays in the order ``W0, b0, W1, b1, ...`` (for :class:`Adam`)."""
        return [array for pair in self._layers for array in pair]

    def to_bytes(self) -> bytes:
        """Return the ``.npz`` file content that :meth:`save` writes; A-057."""
        arrays = {
            "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
            "layer_sizes": np.array(self.layer_sizes, dtype=np.int64),
            "activations": np.array(_activations(len(self._layers))),
        }
        for index, (W, b) in enumerate(self._layers):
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

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the network to ``path`` exactly (no suffix is added) as an ``.npz`` archive; A-057.

        Members: ``format_version`` (int64 scalar), ``layer_sizes`` (int64), ``activations``
        (fixed-width unicode, one per layer) and ``W0, b0, W1, b1, ...`` (float64), all stored
        little-endian, uncompressed, with fixed zip timestamps. No object arrays, no pickle; the same
        network always gives the same bytes.
        """
        with open(_check_path(path), "wb") as handle:
            handle.write(self.to_bytes())

    @classmethod
    def from_bytes(cls, data: bytes) -> QNetwork:
        """Rebuild a network from :meth:`to_bytes` output; reject anything else with ``ValueError``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            fail("data", data, "must be bytes", TypeError)
        data = bytes(data)
        return _decode(data, f"data=<{len(data)} bytes>")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> QNetwork:
        """Read a network written by :meth:`save`; A-057.

        Checks the format version, the exact key set, that shapes chain and match ``layer_sizes``,
        float64 dtypes and finite values. A corrupted, truncated, pickled or mismatched file raises
        ``ValueError`` naming the path and the problem; a missing file raises ``FileNotFoundError``.
        """
        path = _check_path(path)
        with open(path, "rb") as handle:
            data = handle.read()
        return _decode(data, f"path={path!r}")


def _check_path(path: Any) -> str:
    if not isinstance(path, (str, os.PathLike)):
        fail("path", path, "must be a str or os.PathLike", TypeError)
    return os.fspath(path)


def _read_only(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


def _activations(n_layers: int) -> list[str]:
    return [_HIDDEN_ACTIVATION] * (n_layers - 1) + [_OUTPUT_ACTIVATION]


def _layer_sizes(n_inputs: Any, n_outputs: Any, hidden: Any) -> list[int]:
    sizes = [check_int("n_inputs", n_inputs, minimum=1)]
    if isinstance(hidden, (str, bytes)) or not isinstance(hidden, Sequence):
        fail("hidden", hidden, "must be a sequence of layer widths", TypeError)
    sizes += [check_int(f"hidden[{i}]", width, minimum=1) for i, width in enumerate(hidden)]
    sizes.append(check_int("n_outputs", n_outputs, minimum=1))
    return sizes


def _check_layers(name: str, layers: Any) -> Layers:
    """Validate ``(W, b)`` pairs that chain layer to layer; return contiguous float64 copies."""
    if isinstance(layers, (str, bytes)) or not isinstance(layers, Sequence):
        fail(name, layers, "must be a sequence of (W, b) pairs", TypeError)
    if len(layers) == 0:
        fail(name, layers, "must contain at least one (W, b) pair")
    checked: Layers = []
    for index, pair in enumerate(layers):
        if isinstance(pair, (str, bytes)) or not isinstance(pair, Sequence) or len(pair) != 2:
            fail(f"{name}[{index}]", pair, "must be a (W, b) pair", TypeError)
        W = check_real_array(f"{name}[{index}][0]", pair[0], ndim=2)
        b = check_real_array(f"{name}[{index}][1]", pair[1], ndim=1)
        if min(W.shape) < 1:
            fail(f"{name}[{index}][0]", W, f"must have non-zero sizes, got shape {W.shape}")
        if checked and W.shape[0] != checked[-1][0].shape[1]:
            rule = f"must have {checked[-1][0].shape[1]} rows to chain with layer {index - 1}"
            fail(f"{name}[{index}][0]", W, f"{rule}, got shape {W.shape}")
        if b.shape != (W.shape[1],):
            fail(f"{name}[{index}][1]", b, f"must have shape ({W.shape[1]},), got {b.shape}")
        checked.append((np.array(W, dtype=np.float64, order="C"), np.array(b, dtype=np.float64)))
    return checked


def _decode(data: bytes, source: str) -> QNetwork:
    """Parse ``.npz`` bytes into a network; every problem becomes ``ValueError(source: ...)``."""
    arrays = _read_npz(data, source)
    for key in ("format_version", "layer_sizes", "activations"):
        if key not in arrays:
            raise ValueError(f"{source}: missing key {key!r}")
    version = arrays["format_version"]
    if version.shape != () or version.dtype.kind not in "iu":
        raise ValueError(f"{source}: format_version must be an integer scalar, got {version!r}")
    if int(version) != FORMAT_VERSION:
        raise ValueError(f"{source}: unsupported format_version {int(version)}, expected {FORMAT_VERSION}")
    sizes: np.ndarray | list[int]  # checked as an array, then read as ints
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
    sizes = [int(n) for n in sizes]
    n_layers = len(sizes) - 1
    expected = {"format_version", "layer_sizes", "activations"}
    expected |= {f"{kind}{i}" for i in range(n_layers) for kind in "Wb"}
    if missing := sorted(expected - arrays.keys()):
        raise ValueError(f"{source}: missing keys {missing} for layer_sizes {sizes}")
    if unexpected := sorted(arrays.keys() - expected):
        raise ValueError(f"{source}: unexpected keys {unexpected}")
    activations = arrays["activations"]
    if activations.dtype.kind != "U" or activations.tolist() != _activations(n_layers):
        raise ValueError(f"{source}: activations must be {_activations(n_layers)}, got {activations!r}")
    layers = []
    for i in range(n_layers):
        shapes = {f"W{i}": (sizes[i], sizes[i + 1]), f"b{i}": (sizes[i + 1],)}
        for key, shape in shapes.items():
            array = arrays[key]
            if (array.dtype.kind, array.dtype.itemsize) != ("f", 8):  # float64, either byte order
                raise ValueError(f"{source}: {key} must be float64, got {array.dtype}")
            if array.shape != shape:
                raise ValueError(
                    f"{source}: {key} has shape {array.shape}, layer_sizes {sizes} requires {shape}"
                )
            if not np.all(np.isfinite(array)):
                raise ValueError(f"{source}: {key} contains NaN or inf")
        layers.append((arrays[f"W{i}"], arrays[f"b{i}"]))
    return QNetwork(layers)


def _read_npz(data: bytes, source: str) -> dict[str, np.ndarray]:
    """Read every member of an ``.npz`` archive held in memory, without pickle."""
    # The bytes are already in memory, so any failure here is a malformed archive: zipfile, zlib,
    # struct and the .npy parser each raise their own exception types, all reported alike.
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
        packed = [info.filename for info in infos if info.compress_type != zipfile.ZIP_STORED]
    except Exception:
        packed = []  # not a zip archive at all: np.load below says what it is
    if packed:
        raise ValueError(
            f"{source}: member {packed[0]!r} is compressed; refimpl writes uncompressed .npz files and "
            "refuses compressed members, which could inflate far beyond the file (A-057)"
        )
    try:
        loaded = np.load(io.BytesIO(data), allow_pickle=False)
        if isinstance(loaded, np.ndarray):
            arrays = None
        else:
            with loaded:
                arrays = {key: loaded[key] for key in loaded.files}
    except Exception as exc:
        raise ValueError(f"{source}: not a readable .npz archive ({type(exc).__name__}: {exc})") from None
    if arrays is None:
        raise ValueError(f"{source}: holds a single .npy array, not an .npz archive")
    for key, value in arrays.items():
        if not isinstance(value, np.ndarray):
            raise ValueError(f"{source}: member {key!r} is not a .npy array")
    return arrays


class Adam:
    """The Adam optimiser of Kingma & Ba (Algorithm 1), updating a :class:`QNetwork` in place;
    A-053, A-055.

    ``m <- b1 m + (1-b1) g``, ``v <- b2 v + (1-b2) g**2``, ``theta <- theta - lr m_hat / (sqrt(v_hat)
    + eps)`` with ``m_hat = m / (1 - b1**t)``, ``v_hat = v / (1 - b2**t)``. The moment estimates
    belong to the first network passed to :meth:`step`; stepping another network is an error.
    """

    def __init__(self, lr: float = 1e-3, beta1: float = 0.9, beta2: float = 0.999, eps: float = 1e-8) -> None:
        self.lr = _check_scalar("lr", lr, "must be > 0", lambda v: v > 0.0)
        self.beta1 = _check_scalar("beta1", beta1, "must be in [0, 1)", lambda v: 0.0 <= v < 1.0)
        self.beta2 = _check_scalar("beta2", beta2, "must be in [0, 1)", lambda v: 0.0 <= v < 1.0)
        self.eps = _check_scalar("eps", eps, "must be > 0", lambda v: v > 0.0)
        self._network: QNetwork | None = None
        self._m: list[np.ndarray] = []
        self._v: list[np.ndarray] = []
        self._steps = 0

    @property
    def steps(self) -> int:
        """Number of updates applied so far (``t`` of the bias correction)."""
        return self._steps

    def step(self, network: QNetwork, grads: Sequence[tuple[Any, Any]]) -> None:
        """Apply one Adam update to ``network``'s parameters in place, given ``grads`` shaped like
        ``network.layers`` (as returned by :meth:`QNetwork.loss_and_gradients`)."""
        if not isinstance(network, QNetwork):
            fail("network", network, "must be a QNetwork", TypeError)
        if self._network is not None and network is not self._network:
            fail("network", network, "must be the network this optimiser has been stepping")
        flat = [array for pair in _check_gradients(network, grads) for array in pair]
        if self._network is None:
            self._network = network
            self._m = [np.zeros_like(g) for g in flat]
            self._v = [np.zeros_like(g) for g in flat]
        self._steps += 1
        correction1 = 1.0 - self.beta1**self._steps
        correction2 = 1.0 - self.beta2**self._steps
        for theta, g, m, v in zip(network._parameters(), flat, self._m, self._v, strict=True):
            m *= self.beta1
            m += (1.0 - self.beta1) * g
            v *= self.beta2
            v += (1.0 - self.beta2) * (g * g)
            theta -= self.lr * (m / correction1) / (np.sqrt(v / correction2) + self.eps)


def _check_scalar(name: str, value: Any, rule: str, holds: Callable[[float], bool]) -> float:
    number = float(check_real_array(name, value, ndim=0))
    if not holds(number):
        fail(name, value, rule)
    return number


def _check_gradients(network: QNetwork, grads: Any) -> Layers:
    checked = _check_layers("grads", grads)
    if len(checked) != len(network.layers):
        fail("grads", grads, f"must hold {len(network.layers)} (dW, db) pairs, one per layer")
    for index, ((dW, db), (W, b)) in enumerate(zip(checked, network.layers, strict=True)):
        if dW.shape != W.shape or db.shape != b.shape:
            rule = f"must have shapes {W.shape} and {b.shape}, got {dW.shape} and {db.shape}"
            fail(f"grads[{index}]", (dW, db), rule)
    return checked


def train_step(network: QNetwork, optimizer: Adam, x: Any, targets: Any, mask: Any = None) -> float:
    """One gradient step on the masked MSE of :meth:`QNetwork.loss_and_gradients`; returns the loss
    before the update; A-052, A-053."""
    if not isinstance(network, QNetwork):
        fail("network", network, "must be a QNetwork", TypeError)
    if not isinstance(optimizer, Adam):
        fail("optimizer", optimizer, "must be an Adam optimiser", TypeError)
    loss, grads = network.loss_and_gradients(x, targets, mask)
    optimizer.step(network, grads)
    return loss
