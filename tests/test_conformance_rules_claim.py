"""The success rules and the reward's readings, each pinned by a case (issue 20 §2): an implementation that
changes one rule fails the named case of success.json or firesearch.json, and refimpl's adapter passes it."""

from unittest import mock

import numpy as np
import pytest

from refimpl import firesearch_reward, success
from refimpl.conformance.adapter import ReferenceAdapter
from refimpl.conformance.harness import run_case
from refimpl.conformance.vectors import load_vectors
from refimpl.layout import Layout

BY_ID = {case.id: case for case in load_vectors()}


class Patched(ReferenceAdapter):
    """refimpl's adapter with one module constant or function of refimpl replaced while it answers."""

    target: object = success
    name = ""
    value: object = None

    def mission_claim(self, **inputs):
        with mock.patch.object(self.target, self.name, self.value):
            return super().mission_claim(**inputs)

    def firesearch_reward(self, **inputs):
        with mock.patch.object(self.target, self.name, self.value):
            return super().firesearch_reward(**inputs)


class ScaledUndivided(Patched):
    """A u-led agent's ratio not divided by 10 under the scaled rule (A-187)."""

    name, value = "U_SCALE", 1.0


class NoClaimTolerance(Patched):
    """Confidences compared exactly, without A-300's relative 1e-6."""

    name, value = "CLAIM_RTOL", 0.0


def _strictly_within(values):
    array = np.asarray(values, dtype=np.float64)
    return int(np.argmax(array > array.max() * (1.0 - success.CLAIM_RTOL)))


class InfinityNeverTies(Patched):
    """A claimant picked by a strict comparison, under which +inf ties with nothing, not even itself."""

    name, value = "first_of_largest", staticmethod(_strictly_within)


class ChainedInclusive(Patched):
    """Chained ranks that join a room exactly 1e-4 below its neighbour (A-184 says less than 1e-4)."""

    target, name, value = firesearch_reward, "RANK_TOLERANCE", float(np.nextafter(1e-4, 1.0))


class UnanimousUAsUnanimous(ReferenceAdapter):
    """unanimous-u played as unanimous: an agent led by u does not agree."""

    def mission_claim(self, **inputs):
        if inputs["success_rule"] == "unanimous-u":
            inputs = dict(inputs, success_rule="unanimous")
        return super().mission_claim(**inputs)


class ByScriptIgnoresTwentyRooms(ReferenceAdapter):
    """by-script choosing unanimous in one environment whatever its size (the 20×6 script is unanimous-u)."""

    def mission_claim(self, **inputs):
        if inputs["success_rule"] == "by-script" and inputs["n_rooms"] <= inputs["pse_rooms"]:
            inputs = dict(inputs, success_rule="unanimous")
        return super().mission_claim(**inputs)


class ScaledTiesToLowestIndex(ReferenceAdapter):
    """The scaled rule's ties to the lowest agent index, not to the first sub-environment."""

    def mission_claim(self, n_rooms, n_agents, pse_rooms, success_rule, beliefs, fire_room):
        if success_rule != "scaled":
            return super().mission_claim(n_rooms, n_agents, pse_rooms, success_rule, beliefs, fire_room)
        layout = Layout.of(n_rooms, n_agents, pse_rooms)
        best = success.first_of_largest([success.scaled_value(np.asarray(b)) for b in beliefs])
        top = int(np.argmax(beliefs[best]))
        room = None if top == 0 else int(layout.starts[layout.subenv[best]]) + top - 1
        return {"claimant": best, "claimed_room": room, "success": room == fire_room}


class ReadingIgnored(ReferenceAdapter):
    """firesearch_reward under the paper's readings whatever the case states."""

    def firesearch_reward(self, n_rooms, belief, location, agent, n_agents, **readings):
        return super().firesearch_reward(n_rooms, belief, location, agent, n_agents)


@pytest.mark.parametrize(
    ("adapter", "case_id"),
    [
        (ScaledUndivided, "mission_claim/scaled-room-claims"),
        (NoClaimTolerance, "mission_claim/confident-within-tolerance"),
        (InfinityNeverTies, "mission_claim/confident-certain-room"),
        (InfinityNeverTies, "mission_claim/scaled-certain-room"),
        (UnanimousUAsUnanimous, "mission_claim/unanimous-u-one-silent"),
        (ByScriptIgnoresTwentyRooms, "mission_claim/by-script-20-rooms"),
        (ScaledTiesToLowestIndex, "mission_claim/scaled-tie-first-subenvironment"),
        (ChainedInclusive, "firesearch_reward/rank-ties-chained-boundary"),
        (ReadingIgnored, "firesearch_reward/rank-ties-chained"),
        (ReadingIgnored, "firesearch_reward/end-tour-added-home"),
        (ReadingIgnored, "firesearch_reward/end-tour-added-in-a-room"),
        (ReadingIgnored, "firesearch_reward/home-tours-companion-agent-1"),
        (ReadingIgnored, "firesearch_reward/model-20-companion-u-leads"),
    ],
)
def test_changing_the_rule_fails_its_case(adapter, case_id):
    case = BY_ID[case_id]
    assert run_case(ReferenceAdapter(), case, strict_messages=True).status == "pass"
    assert run_case(adapter(), case).status == "fail"


def test_the_chained_boundary_leaves_anchored_ranks_alone():
    """ChainedInclusive moves only the chained reading: the anchored boundary case still passes."""
    assert run_case(ChainedInclusive(), BY_ID["firesearch_reward/rank-tolerance-boundary"]).status == "pass"
