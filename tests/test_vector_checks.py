"""The generator's checks of the vectors beyond their outcomes: ties are flagged (refimpl.conformance.ties),
the missions cover every rule of the loop (cases.missions), and a failing mission names the first step
and agent where its trace departs (refimpl.conformance.trace)."""

import copy
import re

import pytest

from refimpl.conformance.adapter import ReferenceAdapter
from refimpl.conformance.cases import missions
from refimpl.conformance.ties import TIE_FLAG, check_ties, highest_index_ties
from refimpl.conformance.trace import departure
from refimpl.conformance.vectors import load_vectors
from refimpl.firesearch import FireSearch
from refimpl.subenvironments import asrp_action

CASES = load_vectors()
BY_ID = {case.id: case for case in CASES}
MISSIONS = [case for case in CASES if case.function == "replay_mission" and case.verdict == "valid"]


def _raw(case):
    raw = {"id": case.id, "function": case.function, "flags": list(case.flags), "verdict": case.verdict}
    return raw | {"inputs": case.inputs, **case.expected}


# --- ties ----------------------------------------------------------------------------------------------


def test_the_opposite_tie_rule_applies_inside_the_block_only():
    q, belief = [0.2, 0.7, 0.7, 0.1], [0.1, 0.4, 0.4, 0.1]
    assert asrp_action(q, 4) == 1 and FireSearch(3).greedy_action(belief, 3, 0, 1) == 1
    with highest_index_ties():
        assert ReferenceAdapter().asrp_action(q=q, e=4) == 2
        assert FireSearch(3).greedy_action(belief, 3, 0, 1) == 2
        with pytest.raises(ValueError, match="e=0"):
            ReferenceAdapter().asrp_action(q=q, e=0)
    assert asrp_action(q, 4) == 1 and FireSearch(3).greedy_action(belief, 3, 0, 1) == 1


def test_every_shipped_case_passes_the_tie_check():
    check_ties("all", [_raw(case) for case in CASES])


@pytest.mark.parametrize("case_id", ["asrp_action/tie", "firesearch_greedy_action/tie"])
def test_an_unflagged_tie_is_refused(case_id):
    raw = _raw(BY_ID[case_id]) | {"verdict": "valid"}
    raw["flags"] = [flag for flag in raw["flags"] if flag != TIE_FLAG]
    with pytest.raises(RuntimeError, match=f"case {case_id} changes when ties go to the highest index"):
        check_ties("f.json", [raw])
    check_ties("f.json", [raw | {"flags": [TIE_FLAG]}])


def test_a_tie_inside_a_mission_is_named_by_step_and_agent():
    # bm-4x2-nb with seed 0 ties BM at step 2 (the generator now uses a tie-free seed).
    row = next(r for r in missions.TABLE["replay_mission"] if r.slug == "bm-4x2-nb")
    cases = missions.Cases("replay_mission")
    missions.MissionRun(row.slug, row.comment, row.team, 0, row.flags, row.config).declare(cases)
    with pytest.raises(
        RuntimeError, match=r"bm-4x2-nb changes .*\(step 2 \(trace\[1\]\), agent 1: expected action"
    ):
        check_ties("missions.json", cases.built)


# --- the missions cover the loop -----------------------------------------------------------------------


def test_the_missions_exercise_every_rule_of_the_loop():
    covered = set().union(*(missions.exercised(_raw(case)) for case in MISSIONS))
    assert set(missions.RULES) <= covered


def test_a_missing_rule_is_refused():
    without = [_raw(case) for case in MISSIONS if "step-cap" not in missions.exercised(_raw(case))]
    with pytest.raises(RuntimeError, match=r"no mission case exercises \['step-cap'\]"):
        missions.FILE.check(without)


# --- where a trace departs -----------------------------------------------------------------------------

EXPECTED = BY_ID["replay_mission/bm-7x5-nb"].expected["output"]


def _changed(change):
    actual = copy.deepcopy(EXPECTED)
    change(actual)
    return actual


def test_identical_outcomes_have_no_departure():
    assert departure(EXPECTED, copy.deepcopy(EXPECTED)) is None


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (
            lambda a: a["trace"][1]["actions"].__setitem__(3, 9),
            r"^step 2 \(trace\[1\]\), agent 3: expected action",
        ),
        (
            lambda a: a["trace"][0]["observations"].__setitem__(0, 3),
            r"^step 1 \(trace\[0\]\), agent 0: expected obs",
        ),
        (
            lambda a: a["trace"][2]["beliefs"][4].__setitem__(0, 0.5),
            r"^step 3 \(trace\[2\]\), agent 4: expected bel",
        ),
        (lambda a: a["trace"].pop(), r"^the trace has 4 steps, expected 5"),
        (lambda a: a.__setitem__("claimed_room", 6), r"^the traces agree but claimed_room is 6"),
        (lambda a: a["trace"][0].pop("actions"), r"^step 1 \(trace\[0\]\): expected 5 actions, got None"),
    ],
)
def test_the_first_difference_is_named_by_step_and_agent(change, match):
    assert EXPECTED["iterations"] == 5
    message = departure(EXPECTED, _changed(change))
    assert message is not None
    assert re.search(match, message), message


def test_a_belief_within_tolerance_does_not_depart():
    actual = _changed(
        lambda a: a["trace"][0]["beliefs"][0].__setitem__(
            0, EXPECTED["trace"][0]["beliefs"][0][0] * (1 + 1e-12)
        )
    )
    assert departure(EXPECTED, actual) is None
    assert departure(EXPECTED, "nothing") == "expected a mission outcome (a mapping), got 'nothing'"
