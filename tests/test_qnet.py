"""Tests for refimpl.qnet: forward pass, backprop, Adam and the .npz file format."""

import io
import pickle
import re
import zipfile
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from refimpl.qnet import FORMAT_VERSION, Adam, QNetwork, train_step

SEEDS = st.integers(0, 2**32 - 1)
SHAPES = st.tuples(
    st.integers(1, 4), st.lists(st.integers(1, 4), max_size=2), st.integers(1, 3), st.integers(1, 3)
)  # (n_inputs, hidden widths, n_outputs, batch size)


def random_layers(rng, sizes):
    """Weights and biases drawn from N(0, 1): non-zero biases keep pre-activations off the ReLU kink."""
    return [
        (rng.standard_normal((n_in, n_out)), rng.standard_normal(n_out)) for n_in, n_out in pairwise(sizes)
    ]


def naive_forward(layers, x):
    """Eq.-by-eq. reference for one input: explicit sums over units, ReLU hidden, linear output."""
    a = list(x)
    for depth, (W, b) in enumerate(layers):
        z = [sum(a[j] * W[j, k] for j in range(len(a))) + b[k] for k in range(len(b))]
        a = z if depth == len(layers) - 1 else [max(v, 0.0) for v in z]
    return np.array(a)


def pre_activations(layers, x):
    zs, a = [], x
    for W, b in layers[:-1]:
        zs.append(a @ W + b)
        a = np.maximum(zs[-1], 0.0)
    return zs


def tiny_net():
    """No hidden layer, zero weights, biases (1, 2): q = (1, 2) whatever the input."""
    return QNetwork([(np.zeros((3, 2)), np.array([1.0, 2.0]))])


def case_study_net(seed=0):
    return QNetwork.init(22, 11, rng=np.random.default_rng(seed))


# --- forward ---------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(SHAPES, SEEDS)
def test_forward_matches_naive_reference(shape, seed):
    n_in, hidden, n_out, _ = shape
    rng = np.random.default_rng(seed)
    layers = random_layers(rng, [n_in, *hidden, n_out])
    x = rng.standard_normal(n_in)
    np.testing.assert_allclose(QNetwork(layers).forward(x), naive_forward(layers, x), rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(SHAPES, SEEDS)
def test_forward_batch_equals_stacked_single_forwards(shape, seed):
    n_in, hidden, n_out, batch = shape
    rng = np.random.default_rng(seed)
    net = QNetwork(random_layers(rng, [n_in, *hidden, n_out]))
    x = rng.standard_normal((batch, n_in))
    q = net.forward(x)
    assert q.shape == (batch, n_out)
    np.testing.assert_allclose(q, np.stack([net.forward(row) for row in x]), rtol=1e-12, atol=1e-12)


def test_forward_shapes_and_call_is_forward():
    net = case_study_net()
    x = np.linspace(0.0, 1.0, 22)
    assert net.forward(x).shape == (11,)
    assert net.forward(np.zeros((0, 22))).shape == (0, 11)
    np.testing.assert_array_equal(net(x), net.forward(x))
    np.testing.assert_array_equal(net._forward_unchecked(x), net.forward(x))
    assert net.forward([0] * 22).dtype == np.float64  # integer lists are read as float64


def test_forward_does_not_modify_input():
    net = QNetwork([(np.eye(2), np.array([-5.0, 0.0])), (np.eye(2), np.zeros(2))])
    x = np.array([1.0, 2.0])
    np.testing.assert_array_equal(net.forward(x), [0.0, 2.0])  # ReLU cuts the first unit
    np.testing.assert_array_equal(x, [1.0, 2.0])


@pytest.mark.parametrize(
    ("x", "error", "message"),
    [
        (np.zeros(21), ValueError, r"x=.*must have shape \(22,\) or \(B, 22\), got \(21,\)"),
        (np.zeros((2, 23)), ValueError, r"x=.*got \(2, 23\)"),
        (np.zeros((1, 2, 22)), ValueError, r"x=.*got \(1, 2, 22\)"),
        (np.float64(1.0), ValueError, r"x=.*got \(\)"),
        (np.r_[np.nan, np.zeros(21)], ValueError, r"x=.*finite"),
        (np.r_[np.inf, np.zeros(21)], ValueError, r"x=.*finite"),
        ("abc", TypeError, r"x='abc': must be an array of real numbers"),
        (np.zeros(22, dtype=bool), TypeError, r"x=.*dtype bool"),
        ([[0.0] * 22, [0.0]], TypeError, r"x=.*real numbers"),
    ],
)
def test_forward_rejects_bad_input(x, error, message):
    with pytest.raises(error, match="(?s)" + message):
        case_study_net().forward(x)


# --- construction and initialisation ---------------------------------------------------------


def test_init_shapes_bounds_and_zero_biases():
    net = QNetwork.init(22, 11, hidden=(64, 32), rng=np.random.default_rng(3))
    assert net.layer_sizes == (22, 64, 32, 11)
    assert (net.n_inputs, net.n_outputs) == (22, 11)
    limits = [np.sqrt(6 / 22), np.sqrt(6 / 64), np.sqrt(6 / (32 + 11))]  # He, He, Glorot
    for (W, b), limit in zip(net.layers, limits, strict=True):
        assert W.dtype == np.float64 and b.dtype == np.float64
        assert np.abs(W).max() <= limit
        assert np.abs(W).max() > 0.9 * limit  # the whole range is used, not a narrower one
        np.testing.assert_array_equal(b, 0.0)


def test_init_without_hidden_layers_is_linear():
    net = QNetwork.init(3, 2, hidden=(), rng=np.random.default_rng(0))
    assert net.layer_sizes == (3, 2)
    W, b = net.layers[0]
    x = np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(net(x), x @ W + b)


@settings(max_examples=20, deadline=None)
@given(SEEDS)
def test_init_is_deterministic_per_seed(seed):
    first = QNetwork.init(22, 11, rng=np.random.default_rng(seed)).to_bytes()
    assert QNetwork.init(22, 11, rng=np.random.default_rng(seed)).to_bytes() == first
    assert QNetwork.init(22, 11, rng=np.random.default_rng(seed + 1)).to_bytes() != first


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"n_inputs": 0}, ValueError, r"n_inputs=0: must be >= 1"),
        ({"n_inputs": 1.5}, TypeError, r"n_inputs=1.5: must be an integer"),
        ({"n_outputs": True}, TypeError, r"n_outputs=True: must be an integer"),
        ({"n_outputs": -1}, ValueError, r"n_outputs=-1: must be >= 1"),
        ({"hidden": 64}, TypeError, r"hidden=64: must be a sequence of layer widths"),
        ({"hidden": "64"}, TypeError, r"hidden='64': must be a sequence"),
        ({"hidden": (64, 0)}, ValueError, r"hidden\[1\]=0: must be >= 1"),
        ({"hidden": (64.0,)}, TypeError, r"hidden\[0\]=64.0: must be an integer"),
        ({"rng": 0}, TypeError, r"rng=0: must be a numpy.random.Generator"),
        ({"rng": np.random.RandomState(0)}, TypeError, r"rng=.*must be a numpy.random.Generator"),
    ],
)
def test_init_rejects_bad_arguments(kwargs, error, message):
    arguments = {"n_inputs": 22, "n_outputs": 11, "hidden": (8,), "rng": np.random.default_rng(0)}
    with pytest.raises(error, match=message):
        QNetwork.init(**{**arguments, **kwargs})


@pytest.mark.parametrize(
    ("layers", "error", "message"),
    [
        ([], ValueError, r"layers=\[\]: must contain at least one \(W, b\) pair"),
        (np.eye(2), TypeError, r"layers=.*must be a sequence of \(W, b\) pairs"),
        ([np.eye(2)], TypeError, r"layers\[0\]=.*must be a \(W, b\) pair"),
        ([(np.eye(2),)], TypeError, r"layers\[0\]=.*must be a \(W, b\) pair"),
        ([(np.ones(2), np.ones(2))], ValueError, r"layers\[0\]\[0\]=.*must be 2-dimensional"),
        ([(np.eye(2), np.ones((1, 2)))], ValueError, r"layers\[0\]\[1\]=.*must be 1-dimensional"),
        ([(np.eye(2), np.ones(3))], ValueError, r"layers\[0\]\[1\]=.*must have shape \(2,\), got \(3,\)"),
        ([(np.ones((2, 0)), np.ones(0))], ValueError, r"layers\[0\]\[0\]=.*non-zero sizes"),
        (
            [(np.ones((2, 3)), np.ones(3)), (np.ones((2, 1)), np.ones(1))],
            ValueError,
            r"layers\[1\]\[0\]=.*must have 3 rows to chain with layer 0, got shape \(2, 1\)",
        ),
        ([(np.array([[np.nan]]), np.ones(1))], ValueError, r"layers\[0\]\[0\]=.*finite"),
        ([(np.eye(2), ["a", "b"])], TypeError, r"layers\[0\]\[1\]=.*real numbers"),
    ],
)
def test_constructor_rejects_bad_layers(layers, error, message):
    with pytest.raises(error, match="(?s)" + message):
        QNetwork(layers)


def test_constructor_copies_and_exposes_read_only_views():
    W, b = np.eye(2), np.zeros(2)
    net = QNetwork([(W, b)])
    W[0, 0] = 5.0
    np.testing.assert_array_equal(net.layers[0][0], np.eye(2))
    with pytest.raises(ValueError, match="read-only"):
        net.layers[0][0][0, 0] = 1.0


# --- loss and gradients ----------------------------------------------------------------------


def random_mask(rng, shape):
    mask = (rng.random(shape) < 0.5).astype(float)
    mask.flat[rng.integers(mask.size)] = 1.0
    return mask


@settings(max_examples=60, deadline=None)
@given(SHAPES, SEEDS, st.booleans())
def test_gradients_match_central_finite_differences(shape, seed, masked):
    n_in, hidden, n_out, batch = shape
    rng = np.random.default_rng(seed)
    layers = random_layers(rng, [n_in, *hidden, n_out])
    x, targets = rng.standard_normal((batch, n_in)), rng.standard_normal((batch, n_out))
    mask = random_mask(rng, targets.shape) if masked else None
    # Between ReLU kinks the loss is quadratic in each parameter, so central differences are exact
    # up to rounding once no pre-activation is within reach of the step.
    assume(all(np.abs(z).min() > 1e-3 for z in pre_activations(layers, x)))
    loss, gradients = QNetwork(layers).loss_and_gradients(x, targets, mask)
    step = 1e-6
    # The numeric error is the rounding of the two losses (a sum over the batch: about 1e-14 * loss
    # each) divided by 2 * step; a wrong gradient is off by a fraction of the gradient, far above this.
    atol = 1e-7 * max(1.0, loss)
    for layer, pair in enumerate(layers):
        for part, array in enumerate(pair):
            numeric = np.empty_like(array)
            for index in np.ndindex(array.shape):
                losses = []
                for sign in (1.0, -1.0):
                    shifted = [[W.copy(), b.copy()] for W, b in layers]
                    shifted[layer][part][index] += sign * step
                    losses.append(QNetwork(shifted).loss_and_gradients(x, targets, mask)[0])
                numeric[index] = (losses[0] - losses[1]) / (2 * step)
            np.testing.assert_allclose(gradients[layer][part], numeric, rtol=1e-6, atol=atol)


@settings(max_examples=40, deadline=None)
@given(SHAPES, SEEDS)
def test_loss_is_mean_over_selected_entries(shape, seed):
    n_in, hidden, n_out, batch = shape
    rng = np.random.default_rng(seed)
    layers = random_layers(rng, [n_in, *hidden, n_out])
    x, targets = rng.standard_normal((batch, n_in)), rng.standard_normal((batch, n_out))
    mask = random_mask(rng, targets.shape)
    q = np.stack([naive_forward(layers, row) for row in x])
    net = QNetwork(layers)
    loss, _ = net.loss_and_gradients(x, targets, mask)
    assert loss == pytest.approx(((q - targets) ** 2)[mask == 1].mean(), rel=1e-12)
    assert net.loss_and_gradients(x, targets)[0] == pytest.approx(((q - targets) ** 2).mean(), rel=1e-12)


def test_loss_and_gradients_worked_example():
    # q = (1, 2) for both rows; targets (1, 0) and (0, 0).
    net, x, targets = tiny_net(), np.zeros((2, 3)), np.array([[1.0, 0.0], [0.0, 0.0]])
    loss, ((dW, db),) = net.loss_and_gradients(x, targets, np.array([[1, 0], [0, 1]]))
    assert loss == 2.0  # ((1-1)^2 + (2-0)^2) / 2 selected entries
    np.testing.assert_array_equal(db, [0.0, 2.0])  # 2 * (q - t) / 2, selected entries only
    np.testing.assert_array_equal(dW, 0.0)  # the inputs are 0
    loss, ((_, db),) = net.loss_and_gradients(x, targets)
    assert loss == 2.25  # (0 + 4 + 1 + 4) / 4
    np.testing.assert_array_equal(db, [0.5, 2.0])  # 2 * column sums of (q - t) / 4


@settings(max_examples=30, deadline=None)
@given(SEEDS)
def test_masked_out_targets_do_not_matter(seed):
    rng = np.random.default_rng(seed)
    net = QNetwork(random_layers(rng, [3, 4, 2]))
    x, targets, mask = rng.standard_normal((3, 3)), rng.standard_normal((3, 2)), random_mask(rng, (3, 2))
    changed = np.where(mask == 1, targets, rng.standard_normal((3, 2)) * 100)
    loss, grads = net.loss_and_gradients(x, targets, mask)
    loss_changed, grads_changed = net.loss_and_gradients(x, changed, mask)
    assert loss == loss_changed
    for pair, pair_changed in zip(grads, grads_changed, strict=True):
        for g, g_changed in zip(pair, pair_changed, strict=True):
            np.testing.assert_array_equal(g, g_changed)


def test_boolean_mask_equals_float_mask():
    net, x, targets = case_study_net(), np.ones((2, 22)), np.zeros((2, 11))
    mask = np.eye(11)[[3, 10]]
    assert net.loss_and_gradients(x, targets, mask == 1)[0] == net.loss_and_gradients(x, targets, mask)[0]


@pytest.mark.parametrize(
    ("x", "targets", "mask", "error", "message"),
    [
        (np.zeros(3), np.zeros((1, 2)), None, ValueError, r"x=.*must be 2-dimensional"),
        (np.zeros((0, 3)), np.zeros((0, 2)), None, ValueError, r"x=.*with B >= 1, got \(0, 3\)"),
        (np.zeros((1, 4)), np.zeros((1, 2)), None, ValueError, r"x=.*must have shape \(B, 3\)"),
        (np.full((1, 3), np.nan), np.zeros((1, 2)), None, ValueError, r"x=.*finite"),
        (np.zeros((2, 3)), np.zeros((1, 2)), None, ValueError, r"targets=.*must have shape \(2, 2\)"),
        (np.zeros((1, 3)), np.zeros(2), None, ValueError, r"targets=.*must be 2-dimensional"),
        (np.zeros((1, 3)), [[np.nan, 0.0]], None, ValueError, r"targets=.*finite"),
        (np.zeros((1, 3)), np.zeros((1, 2)), np.ones((1, 3)), ValueError, r"mask=.*must have shape \(1, 2\)"),
        (np.zeros((1, 3)), np.zeros((1, 2)), [[0.5, 1.0]], ValueError, r"mask=.*entries must be 0 or 1"),
        (np.zeros((1, 3)), np.zeros((1, 2)), [[0, 0]], ValueError, r"mask=.*must select at least one"),
        (np.zeros((1, 3)), np.zeros((1, 2)), [[np.nan, 1]], ValueError, r"mask=.*finite"),
        (np.zeros((1, 3)), np.zeros((1, 2)), "ab", TypeError, r"mask='ab': must be an array"),
    ],
)
def test_loss_and_gradients_rejects_bad_input(x, targets, mask, error, message):
    with pytest.raises(error, match="(?s)" + message):
        tiny_net().loss_and_gradients(x, targets, mask)


# --- Adam ------------------------------------------------------------------------------------


def test_adam_constant_gradient_moves_each_parameter_by_lr():
    # With g constant the bias-corrected moments are exactly g and g^2, so every step is
    # -lr * g / (|g| + eps): about lr against the sign of g, and 0 where g is 0.
    net = QNetwork([(np.zeros((2, 3)), np.zeros(3))])
    grads = [(np.array([[0.5, -2.0, 0.0], [1e-3, 3.0, -1e-4]]), np.array([1.0, 0.0, -7.0]))]
    adam = Adam(lr=0.01)
    for steps in (1, 2, 3):
        adam.step(net, grads)
        for value, g in zip(net.layers[0], grads[0], strict=True):
            np.testing.assert_allclose(value, -steps * 0.01 * g / (np.abs(g) + 1e-8), rtol=1e-9, atol=1e-15)
    assert adam.steps == 3


def test_adam_reduces_loss_on_tiny_regression():
    rng = np.random.default_rng(7)
    x = rng.uniform(-1, 1, (64, 2))
    targets = (x @ np.array([1.0, -2.0]) + 0.5)[:, None]
    net = QNetwork.init(2, 1, hidden=(16,), rng=rng)
    adam = Adam(lr=1e-2)
    losses = [train_step(net, adam, x, targets) for _ in range(300)]
    assert losses[-1] < 0.02 * losses[0]
    assert net.loss_and_gradients(x, targets)[0] < losses[-1]


def test_train_step_equals_loss_gradients_then_step():
    rng = np.random.default_rng(1)
    x, targets, mask = rng.standard_normal((4, 22)), rng.standard_normal((4, 11)), np.eye(11)[[0, 3, 3, 10]]
    first, second = case_study_net(5), case_study_net(5)
    loss = train_step(first, Adam(), x, targets, mask)
    expected_loss, grads = second.loss_and_gradients(x, targets, mask)
    Adam().step(second, grads)
    assert loss == expected_loss
    assert first.to_bytes() == second.to_bytes()
    assert first.to_bytes() != case_study_net(5).to_bytes()


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"lr": 0.0}, ValueError, r"lr=0.0: must be > 0"),
        ({"lr": -1e-3}, ValueError, r"lr=-0.001: must be > 0"),
        ({"lr": float("nan")}, ValueError, r"lr=nan: must contain only finite"),
        ({"lr": "fast"}, TypeError, r"lr='fast': must be an array of real numbers"),
        ({"lr": [1e-3]}, ValueError, r"lr=\[0.001\]: must be 0-dimensional"),
        ({"beta1": 1.0}, ValueError, r"beta1=1.0: must be in \[0, 1\)"),
        ({"beta2": -0.1}, ValueError, r"beta2=-0.1: must be in \[0, 1\)"),
        ({"eps": 0}, ValueError, r"eps=0: must be > 0"),
        ({"eps": True}, TypeError, r"eps=True: must be an array of real numbers"),
    ],
)
def test_adam_rejects_bad_hyperparameters(kwargs, error, message):
    with pytest.raises(error, match=message):
        Adam(**kwargs)


def test_adam_rejects_bad_step_arguments():
    net = tiny_net()
    good = [(np.zeros((3, 2)), np.zeros(2))]
    with pytest.raises(TypeError, match=r"network=.*must be a QNetwork"):
        Adam().step("net", good)
    with pytest.raises(ValueError, match=r"(?s)grads\[0\]=.*must have shapes \(3, 2\) and \(2,\)"):
        Adam().step(net, [(np.zeros((3, 1)), np.zeros(1))])
    with pytest.raises(ValueError, match=r"(?s)grads=.*must hold 1 \(dW, db\) pairs"):
        Adam().step(net, [*good, (np.zeros((2, 1)), np.zeros(1))])
    with pytest.raises(ValueError, match=r"(?s)grads\[0\]\[0\]=.*finite"):
        Adam().step(net, [(np.full((3, 2), np.inf), np.zeros(2))])
    with pytest.raises(TypeError, match=r"grads=None: must be a sequence"):
        Adam().step(net, None)
    adam = Adam()
    adam.step(net, good)
    with pytest.raises(ValueError, match=r"network=.*must be the network this optimiser"):
        adam.step(tiny_net(), good)


def test_adam_rejected_step_leaves_state_unbound():
    adam = Adam()
    with pytest.raises(ValueError, match="grads"):
        adam.step(tiny_net(), [(np.zeros((3, 1)), np.zeros(1))])
    adam.step(tiny_net(), [(np.zeros((3, 2)), np.zeros(2))])  # a new network is still accepted
    assert adam.steps == 1


# --- save / load -----------------------------------------------------------------------------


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
