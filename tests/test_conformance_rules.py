"""Every documented rule is pinned by a case (issue 20 §2): for each of the five rules named there, an
implementation that changes the rule fails a named case, and refimpl's own adapter passes it."""

import numpy as np
import pytest

from refimpl import subenvironments
from refimpl.conformance.adapter import ReferenceAdapter, network_from_json
from refimpl.conformance.harness import run_case
from refimpl.conformance.vectors import load_vectors
from refimpl.firesearch import FireSearch

BY_ID = {case.id: case for case in load_vectors()}


class AsrpUpToEMinusOne(ReferenceAdapter):
    """Eq. (7) without its last kept output: the argmax over q[0 … e - 2]."""

    def asrp_action(self, q, e):
        super().asrp_action(q, e)
        return int(np.argmax(np.asarray(q, dtype=float)[: max(int(e) - 1, 1)]))


class _RoomsOnlyRatio(FireSearch):
    @staticmethod
    def _ratio(b):
        top, second = np.sort(b[1:])[-1:-3:-1]
        return float("inf") if second == 0.0 else float(top / second)


class RatioOverRoomsOnly(ReferenceAdapter):
    """The ratio c of the reward over the rooms alone, leaving u out (A-035 says the whole belief)."""

    def firesearch_reward(self, n_rooms, belief, location, agent, n_agents):
        return _RoomsOnlyRatio(n_rooms).reward(belief, location, agent, n_agents).tolist()


class ChainedRanks(ReferenceAdapter):
    """The reward's rank ties chained (the companion code, A-184), not anchored (A-034)."""

    def firesearch_reward(self, n_rooms, belief, location, agent, n_agents):
        model = FireSearch(n_rooms, rank_ties="chained")
        return model.reward(belief, location, agent, n_agents).tolist()


class HomeAtRoomCount(ReferenceAdapter):
    """A padded input whose home one-hot sits at slot n_rooms, not at the PSE's slot Δ_S (A-008)."""

    def qpolicy_action(self, layers, pse_rooms, n_rooms, location, belief):
        super().qpolicy_action(layers, pse_rooms, n_rooms, location, belief)
        x = FireSearch(n_rooms).input_vector(location, np.asarray(belief, dtype=float), size=pse_rooms)
        if location == n_rooms:
            x[: pse_rooms + 1] = 0.0
            x[n_rooms] = 1.0
        q = network_from_json(layers).forward(x)
        return subenvironments.asrp_action(q, n_rooms + 1)


class IntegersByKind(ReferenceAdapter):
    """Rejects 2.0 where an integer is due (Python's reading, not A-140's)."""

    def num_subenvironments(self, dim_s_env, delta_s):
        return subenvironments.num_subenvironments(dim_s_env, delta_s)

    def asrp_action(self, q, e):
        return subenvironments.asrp_action(q, e)


@pytest.mark.parametrize(
    ("adapter", "case_id"),
    [
        (AsrpUpToEMinusOne, "asrp_action/last-kept-output-wins"),
        (RatioOverRoomsOnly, "firesearch_reward/u-second-sets-c"),
        (ChainedRanks, "firesearch_reward/rank-ties-anchored"),
        (HomeAtRoomCount, "qpolicy_action/padded-home-decides"),
        (IntegersByKind, "num_subenvironments/integral-floats"),
        (IntegersByKind, "asrp_action/integral-float-e"),
    ],
)
def test_changing_the_rule_fails_its_case(adapter, case_id):
    case = BY_ID[case_id]
    assert run_case(ReferenceAdapter(), case, strict_messages=True).status == "pass"
    assert run_case(adapter(), case).status == "fail"


@pytest.mark.parametrize(
    ("adapter", "old_case"),
    [
        (AsrpUpToEMinusOne, "asrp_action/first-e-outputs-only"),
        (RatioOverRoomsOnly, "firesearch_reward/search"),
        (ChainedRanks, "firesearch_reward/rank-tolerance"),
        (HomeAtRoomCount, "qpolicy_action/reduced-at-home"),
    ],
)
def test_the_cases_before_them_let_the_changed_rule_pass(adapter, old_case):
    """Why the new cases are needed: the closest earlier case cannot tell the changed rule apart."""
    assert run_case(adapter(), BY_ID[old_case]).status == "pass"
