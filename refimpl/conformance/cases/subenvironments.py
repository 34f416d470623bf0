"""subenvironments.json — §III-A: sub-environments (Eq. (5)) and the Action-Space Reduced Policy."""

from __future__ import annotations

from .base import Acceptable, Function, Row, Valid, VectorFile, invalid
from .base import type_error as te
from .base import value_error as ve

__all__ = ["FILE", "TABLE"]

ROOMS = ("rooms-as-states",)
NOT_INT = "must be an integer"

# fmt: off
TABLE: dict[str, tuple[Row, ...]] = {
    "num_subenvironments": (
        Valid("25-rooms", "25L of §IV: ceil(25 / 10) = 3", dict(dim_s_env=25, delta_s=10), ROOMS),
        Valid("18-rooms", "18L of §IV: 10 + 8 rooms", dict(dim_s_env=18, delta_s=10), ROOMS),
        Valid("20-rooms", "20L of §IV: an exact fit, 10 + 10", dict(dim_s_env=20, delta_s=10), ROOMS),
        Valid("pse-itself", "the PSE is one sub-environment", dict(dim_s_env=10, delta_s=10)),
        Valid("smaller-than-pse", "no larger than the PSE: eta = 1", dict(dim_s_env=7, delta_s=10)),
        Valid("unit-blocks", "Δ_S = 1: one state each", dict(dim_s_env=5, delta_s=1)),
        Valid("integral-floats", "18.0 and 10.0 are the integers 18 and 10: accepted (A-140)",
              dict(dim_s_env=18.0, delta_s=10.0), ROOMS),
        *invalid(
            ("delta-zero", "Δ_S >= 1", ve("delta_s", "must be >= 1"), dict(dim_s_env=10, delta_s=0)),
            ("dim-zero", "dim(S_env) >= 1", ve("dim_s_env", "must be >= 1"), dict(dim_s_env=0, delta_s=10)),
            ("float-dim", "a dimension is an integer", te("dim_s_env", NOT_INT),
             dict(dim_s_env=2.5, delta_s=1)),
            ("bool-delta", "a boolean is no integer", te("delta_s", NOT_INT),
             dict(dim_s_env=10, delta_s=True)),
            ("text-dim", "a string is no integer", te("dim_s_env", NOT_INT), dict(dim_s_env="10", delta_s=3)),
            ("negative-dim", "dim(S_env) >= 1", ve("dim_s_env", "must be >= 1"),
             dict(dim_s_env=-5, delta_s=3)),
        ),
    ),
    "partition_states": (
        Valid("25-rooms", "rooms 0-9, 10-19 and 20-24: the last block is smaller",
              dict(dim_s_env=25, delta_s=10), ROOMS),
        Valid("18-rooms", "rooms 0-9 and 10-17", dict(dim_s_env=18, delta_s=10), ROOMS),
        Valid("smaller-than-pse", "one block of all 7 states", dict(dim_s_env=7, delta_s=10)),
        *invalid(
            ("delta-zero", "Δ_S >= 1", ve("delta_s", "must be >= 1"), dict(dim_s_env=4, delta_s=0)),
        ),
    ),
    "asrp_action": (
        Valid("first-e-outputs-only",
              "q[3] = 0.9 is the largest value but output 3 is not among the first e = 3: ASRP returns 1",
              dict(q=[0.1, 0.3, 0.2, 0.9, 0.4], e=3)),
        Valid("end-is-kept", "action 0 is end and survives the truncation to e = 2",
              dict(q=[0.8, 0.5, 0.2, 0.9], e=2), ("end-first",)),
        Valid("single-action", "e = 1 leaves only end", dict(q=[-3.5, 2.0], e=1), ("end-first",)),
        Valid("negative-values", "the argmax of negative values", dict(q=[-1.5, -0.25, -4.0, 0.0], e=3)),
        Valid("last-kept-output-wins",
              "the largest of q[0 … e - 1] is the last output kept, q[2]; q[3] is larger but cut (Eq. (7))",
              dict(q=[0.1, 0.2, 0.9, 0.95], e=3)),
        Valid("integral-float-e", "e = 2.0 is the integer 2: accepted (A-140)",
              dict(q=[0.1, 0.5, 0.7], e=2.0)),
        Acceptable("tie", "outputs 1 and 2 tie: refimpl returns the lowest index", (2,),
                   dict(q=[0.2, 0.7, 0.7, 0.1, 0.9], e=4), ("argmax-lowest",)),
        Acceptable("e-equals-delta-a", "e = len(q) = Δ_A: the unrestricted argmax; Eq. (6) asks e < Δ_A",
                   (ve("e", ""),), dict(q=[0.1, 0.2, 0.6, 0.3], e=4), ("e-equals-delta-a",)),
        *invalid(
            ("e-zero", "e >= 1", ve("e", "must be >= 1"), dict(q=[0.1, 0.2], e=0)),
            ("e-beyond-q", "e <= len(q)", ve("e", "must be <= len(q) = 3"), dict(q=[0.1, 0.2, 0.3], e=4)),
            ("empty-q", "q holds a value", ve("q", "must hold at least one action value"), dict(q=[], e=1)),
            ("q-two-dimensional", "q is one vector", ve("q", "must be 1-dimensional"),
             dict(q=[[0.1, 0.2]], e=1)),
            ("q-text", "q holds numbers", te("q", "must be an array of real numbers"),
             dict(q="0.1, 0.2", e=1)),
            ("float-e", "e is an integer", te("e", NOT_INT), dict(q=[0.1, 0.2], e=1.5)),
            ("q-text-entries", "q holds numbers, not strings", te("q", "must be an array of real numbers"),
             dict(q=["a", "b"], e=1)),
        ),
    ),
}
# fmt: on

SIZES = {"dim_s_env": "dim(S_env), an integer >= 1", "delta_s": "Δ_S, an integer >= 1"}
FILE = VectorFile(
    name="subenvironments",
    title="§III-A: sub-environments and the Action-Space Reduced Policy",
    notes=("States, sub-environments and actions are 0-based: paper index = index + 1 (A-010).",),
    functions={
        "num_subenvironments": Function(SIZES, "eta = ceil(dim_s_env / delta_s), an integer"),
        "partition_states": Function(
            SIZES,
            "eta lists of consecutive state indices 0 … dim_s_env - 1, delta_s each; the last may be shorter",
        ),
        "asrp_action": Function(
            {
                "q": "the policy's action values, a non-empty list of finite reals",
                "e": "an integer, 1 <= e <= len(q)",
            },
            "the index (0-based) of the largest of q[0 … e - 1]",
        ),
    },
    table=TABLE,
)
