"""policies.json — Eqs. (6)–(7), §III-A: a PSE network applied with ASRP and padded inputs."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...firesearch import FireSearch
from ..adapter import network_from_json
from .base import Function, Row, Valid, VectorFile, initial_belief, invalid, network
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

FLAGS = ("padded-input", "end-first")
NET = network(14, (8, 6, 4))


def _at(n_rooms: int, location: int, belief: list[float]) -> dict[str, Any]:
    return dict(layers=NET, pse_rooms=3, n_rooms=n_rooms, location=location, belief=belief)


# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "qpolicy_action": (
        Valid("full-size", "3 rooms in a PSE of 3: the plain argmax of 4 outputs",
              _at(3, 3, initial_belief(3)), FLAGS),
        Valid("reduced-at-home", "2 rooms: padded input with home at slot 3, argmax over e = 3 of 4 outputs",
              _at(2, 2, initial_belief(2)), FLAGS),
        Valid("reduced-in-room", "2 rooms, agent in room 1", _at(2, 1, [0.2, 0.3, 0.5]), FLAGS),
        Valid("padded-home-decides",
              "2 rooms at home: home is slot 3 of the padded one-hot (A-008); with home at slot 2 the "
              "network's reduced argmax would be 2, not 1",
              _at(2, 2, [0.125, 0.75, 0.125]), FLAGS),
        Valid("single-room", "1 room: e = 2 (end and scout room 0)", _at(1, 1, initial_belief(1)), FLAGS),
        Valid("single-room-pse", "a PSE of one room: 4 inputs, 2 outputs, the plain argmax",
              dict(layers=network(16, (4, 3, 2)), pse_rooms=1, n_rooms=1, location=1,
                   belief=initial_belief(1)), FLAGS),
        *invalid(
            ("larger-than-pse", "a sub-environment never exceeds the PSE (Eq. (5))",
             ve("n_rooms", "a sub-environment may not exceed the PSE's 3 rooms"),
             _at(4, 4, initial_belief(4))),
            ("pse-rooms-zero", "a PSE has at least one room", ve("pse_rooms", "must be >= 1"),
             dict(_at(1, 1, initial_belief(1)), pse_rooms=0)),
        ),
    ),
}
# fmt: on


def _check_truncation_binds(cases: list[dict[str, Any]]) -> None:
    """Each reduced case must be one where ASRP changes the action (the plain argmax lies beyond e)."""
    for case in cases:
        inputs = case["inputs"]
        if case["verdict"] != "valid" or inputs["n_rooms"] == inputs["pse_rooms"]:
            continue
        model = FireSearch(inputs["n_rooms"])
        x = model.input_vector(inputs["location"], np.asarray(inputs["belief"]), size=inputs["pse_rooms"])
        if int(np.argmax(network_from_json(inputs["layers"]).forward(x))) < model.n_actions:
            raise RuntimeError(f"case {case['id']}: the truncation does not change the action")


FILE = VectorFile(
    name="policies",
    title="Eqs. (6)–(7), §III-A: a PSE network applied with ASRP and padded inputs",
    notes=(
        "The input is firesearch_input_vector(n_rooms, location, belief, size=pse_rooms) (A-008).",
        "The action is asrp_action(qnetwork_forward(layers, input), e = n_rooms + 1) (A-007).",
    ),
    functions={
        "qpolicy_action": Function(
            {
                "layers": "a network with 2 (pse_rooms + 1) inputs and pse_rooms + 1 outputs",
                "pse_rooms": "Δ_S, the PSE's rooms",
                "n_rooms": "the sub-environment's rooms, 1 … pse_rooms",
                "location": "0 … n_rooms (home = n_rooms)",
                "belief": "n_rooms + 1 probabilities",
            },
            "the action index 0 … n_rooms",
        ),
    },
    table=TABLE,
    check=_check_truncation_binds,
)
