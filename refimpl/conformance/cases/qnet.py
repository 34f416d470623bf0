"""qnet.json — the Q-network's forward pass with given weights (Q(s) of §II-B)."""

from __future__ import annotations

from .base import Function, Row, Valid, VectorFile, invalid, network
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

MLP = ("mlp",)
HIDDEN = network(2, (3, 4, 2))
X = [0.5, -0.25, 1.0]

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "qnetwork_forward": (
        Valid("linear", "one layer: q = x W + b", dict(layers=network(1, (3, 2)), x=X), MLP),
        Valid("one-hidden-relu", "ReLU clips the negative hidden units", dict(layers=HIDDEN, x=X), MLP),
        Valid("two-hidden", "two ReLU layers",
              dict(layers=network(3, (4, 3, 3, 2)), x=[1.0, 0.0, 0.25, -0.5]), MLP),
        Valid("batch", "two inputs as the rows of a batch", dict(layers=HIDDEN, x=[X, [0.0, 1.0, 0.0]]), MLP),
        Valid("pse-input", "a policy-sized network on the input of 3 rooms at home",
              dict(layers=network(4, (8, 6, 4)), x=[0.0, 0.0, 0.0, 1.0, 0.5, 0.125, 0.125, 0.25]), MLP),
        *invalid(
            ("input-too-short", "x has n_inputs entries", ve("x", "must have shape (3,) or (B, 3)"),
             dict(layers=HIDDEN, x=[0.5, 1.0])),
            ("input-of-hidden-width", "x has n_inputs = 3 entries, not the 4 of the hidden layer",
             ve("x", "must have shape (3,) or (B, 3)"), dict(layers=HIDDEN, x=[0.5, 1.0, 0.0, 0.25])),
            ("layers-do-not-chain", "layer 1 takes the 4 outputs of layer 0",
             ve("layers", "must have 4 rows to chain with layer 0"),
             dict(layers=[HIDDEN[0], {"W": [[1.0, 0.0]] * 3, "b": [0.0, 0.0]}], x=X)),
            ("bias-wrong-length", "b has one entry per output", ve("layers", "must have shape (2,)"),
             dict(layers=[{"W": [[1.0, 0.0]], "b": [0.0]}], x=[0.5])),
            ("text-input", "x holds numbers", te("x", "must be an array of real numbers"),
             dict(layers=HIDDEN, x="0.5, 1.0, 0.0")),
            ("text-weights", "W holds numbers", te("layers", "must be an array of real numbers"),
             dict(layers=[{"W": [["1.0", "0.0"]], "b": [0.0, 0.0]}], x=[0.5])),
            ("text-bias", "b holds numbers", te("layers", "must be an array of real numbers"),
             dict(layers=[{"W": [[1.0, 0.0]], "b": ["0.0", "0.0"]}], x=[0.5])),
        ),
    ),
}
# fmt: on

FILE = VectorFile(
    name="qnet",
    title="The Q-network's forward pass with given weights",
    notes=("Weights and biases are multiples of 1/8, so most products and sums here are exact in float64.",),
    functions={
        "qnetwork_forward": Function(
            {
                "layers": 'list of {"W": n_in rows of n_out, "b": n_out}, input layer first',
                "x": "one input of n_inputs reals, or a batch of such rows",
            },
            "relu on every hidden layer, linear output: n_outputs reals (a batch gives rows)",
        ),
    },
    table=TABLE,
)
