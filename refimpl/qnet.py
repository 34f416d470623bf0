"""The numpy Q-network: the learned decision function behind each agent's policy.

A policy of an independent learner, Eq. (2), §II-B, is read off a Q-network: ``q = Q(s)`` gives one
action value per action and the agent acts greedily on it (Eq. (7), §III-A restricts the argmax to
the first ``e`` outputs). The case study (§IV) trains one network per agent; the input encoding and
the training targets live with the learning code, this module only provides the function
approximator, its gradients and the optimiser; the file format is :mod:`refimpl.network_file`.

The network is a multilayer perceptron (A-050): ``a_0 = x``, ``a_l = relu(a_{l-1} W_l + b_l)`` for the
hidden layers and a linear output layer ``q = a_{L-1} W_L + b_L``. ``W_l`` has shape ``(n_in, n_out)``
(row-vector convention, A-056), so one input is a 1-D array and a batch is a 2-D array of rows. Every
matrix product, forward and backward, is :func:`refimpl.products.matmul` (A-263): its bytes do not depend
on the BLAS kernel, so a network trains and acts the same on every machine, and a batch row equals the
single-input result.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import Any

import numpy as np

from refimpl._validation import check_int, check_real_array, fail
from refimpl.network_file import (
    decode_layers,
    encode_layers,
    read_network_file,
    write_network_file,
)
from refimpl.products import Factor, matmul, split_columns

__all__ = ["Adam", "QNetwork", "train_step"]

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
        self._single = (checked[0][0].shape[0],)  # the shape of one input
        self._bind(checked)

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
        return self._layers[-1][0].shape[1]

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

    def adopt(self, layers: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
        """Use ``layers`` — float64 arrays of this network's shapes, already holding its values — as the
        live parameters, without copying: the training twin (:mod:`refimpl.fast.learning`) stacks a
        team's parameters and rebinds each network to its rows. Another shape or dtype is a ValueError."""
        shapes = [(W.shape, b.shape) for W, b in self._layers]
        given = [(np.shape(W), np.shape(b)) for W, b in layers]
        if given != shapes or any(np.asarray(a).dtype != np.float64 for pair in layers for a in pair):
            fail("layers", given, f"must be float64 arrays of this network's shapes {shapes}")
        self._bind(list(layers))

    def _bind(self, layers: Layers) -> None:
        self._layers = list(layers)
        self._views = tuple((_read_only(W), _read_only(b)) for W, b in self._layers)
        self._changed()

    def _changed(self) -> None:
        """Forget the split weights: the parameters were updated in place (:class:`Adam`, the twin)."""
        self._factors: list[Factor] | None = None

    def _split_weights(self) -> list[Factor]:
        """Each ``W_l`` split for :func:`refimpl.products.matmul`, once per parameter update (A-263)."""
        if self._factors is None:
            self._factors = [split_columns(W) for W, _ in self._layers]
        return self._factors

    def _forward_unchecked(self, x: np.ndarray) -> np.ndarray:
        """:meth:`forward` without validation, for float64 input of the right shape."""
        factors, last = self._factors or self._split_weights(), len(self._layers) - 1
        h = x
        for depth, (_, b) in enumerate(self._layers):
            h = matmul(h, factors[depth])
            h += b
            if depth < last:
                np.maximum(h, 0.0, out=h)
        return h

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
        factors = self._split_weights()
        activations = [x]
        for factor, (_, b) in zip(factors[:-1], self._layers[:-1], strict=True):
            activations.append(np.maximum(matmul(activations[-1], factor) + b, 0.0))
        error = mask * (matmul(activations[-1], factors[-1]) + self._layers[-1][1] - targets)
        count = float(mask.sum())
        loss = float(np.sum(error * error)) / count
        delta = (2.0 / count) * error  # dloss/dq
        gradients: Layers = []
        for depth in range(len(self._layers) - 1, -1, -1):
            a_prev = activations[depth]
            gradients.append((matmul(a_prev.T, delta), delta.sum(axis=0)))
            if depth > 0:
                delta = matmul(delta, self._layers[depth][0].T) * (a_prev > 0.0)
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
        """Return the ``.npz`` file content that :meth:`save` writes (:mod:`refimpl.network_file`, A-057)."""
        return encode_layers(self._layers)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the network to ``path`` exactly (no suffix is added) in the format of
        :mod:`refimpl.network_file` (A-057): the same network always gives the same bytes."""
        write_network_file(self._layers, path)

    @classmethod
    def from_bytes(cls, data: bytes) -> QNetwork:
        """Rebuild a network from :meth:`to_bytes` output; reject anything else with ``ValueError``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            fail("data", data, "must be bytes", TypeError)
        data = bytes(data)
        return cls(decode_layers(data, f"data=<{len(data)} bytes>"))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> QNetwork:
        """Read a network written by :meth:`save` (A-057, bounded reading A-150).

        Checks the format version, the exact key set, that shapes chain and match ``layer_sizes``,
        float64 dtypes and finite values. A corrupted, truncated, pickled or mismatched file raises
        ``ValueError`` naming the path and the problem; a missing file raises ``FileNotFoundError``.
        """
        return cls(read_network_file(path))


def _read_only(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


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
        network._changed()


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
