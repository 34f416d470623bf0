"""What the mission cases of missions.json must show between them, checked by the generator: every rule
of the loop exercised (:data:`RULES`), every reading's alternative value told from the paper's
(:func:`separated`, but :data:`UNSEEN`) and every claim clear of the tolerance (A-300)."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from ...completion import mission_complete
from ...distribution import agent_counts
from ...firesearch import FireSearch
from ...subenvironments import num_subenvironments, partition_states
from ...success import claim_is_clear, scaled_value
from ..adapter import ReferenceAdapter, network_from_json
from .flags import MISSION_READINGS

__all__ = ["CLAIM_FLAG", "COMPANION", "PAPER", "RULES", "UNSEEN", "check", "exercised", "separated"]

PAPER = {reading.name: reading.paper for reading in MISSION_READINGS}
"""The paper profile's readings (besides Eq. (12)'s), a mission case's inputs unless it says otherwise."""
COMPANION = {reading.name: reading.companion for reading in MISSION_READINGS}
"""The companion profile's readings (besides Eq. (12)'s, ``half`` there)."""
CLAIM_FLAG = "claim-rtol"


RULES = (
    "coordinated-end-equation",
    "coordinated-end-example",
    "coordinated-end-half",
    "step-cap",
    "single-environment",
    "asrp-binds",
    "consensus-nb",
    "consensus-average",
    "lost-messages",
)
"""The rules of the loop the mission cases must exercise between them (checked by the generator)."""


def exercised(case: dict[str, Any]) -> set[str]:
    """The rules of :data:`RULES` a built mission case exercises, read from its inputs and trace alone."""
    inputs, trace = case["inputs"], case["output"]["trace"]
    if any(inputs[name] != value for name, value in PAPER.items()):
        return set()  # the rules below are read under the paper profile's readings
    n_rooms, r, pse = inputs["n_rooms"], inputs["n_agents"], inputs["pse_rooms"]
    eta = num_subenvironments(n_rooms, pse)
    models = [FireSearch(len(block)) for block in partition_states(n_rooms, pse)]
    initial = agent_counts(r, eta)
    counts, steps, active = initial.copy(), np.zeros(r, dtype=int), np.ones(r, dtype=bool)
    rules = {f"consensus-{inputs['consensus']}"} | ({"single-environment"} if eta == 1 else set())
    locations = [models[i % eta].home for i in range(r)]
    beliefs = [models[i % eta].initial_belief() for i in range(r)]
    for step in trace:
        actions = step["actions"]
        if mission_complete(counts, inputs["l"], reading=inputs["reading"], initial_counts=initial):
            rules.add(f"coordinated-end-{inputs['reading']}")  # every active agent was made to end
        else:
            rules |= _asrp_binds(inputs, models, eta, active, locations, beliefs)
        steps[active] += 1
        for i in np.flatnonzero(active):
            if actions[i] == 0 or steps[i] >= inputs["max_steps"]:
                rules |= {"step-cap"} if actions[i] != 0 else set()
                active[i] = False
                counts[i % eta] -= 1
            else:
                locations[i] = actions[i] - 1
        beliefs = [np.asarray(b) for b in step["beliefs"]]
    if inputs["received"] is not None and _lost(inputs["received"], trace, eta):
        rules.add("lost-messages")
    return rules


def _lost(received: list[Any], trace: list[dict[str, Any]], eta: int) -> bool:
    """Whether some agent that observed missed the belief of another that observed in its sub-environment."""
    for step, links in zip(trace, received, strict=False):
        observed = [i for i, o in enumerate(step["observations"]) if o != -1]
        if any(not links[i][j] for i in observed for j in observed if i != j and i % eta == j % eta):
            return True
    return False


def _asrp_binds(
    inputs: dict[str, Any], models: list[FireSearch], eta: int, active: Any, locations: Any, beliefs: Any
) -> set[str]:
    """{"asrp-binds"} when an active Q-network agent of a smaller sub-environment would, without ASRP's
    truncation (Eq. (7)), pick an output beyond its e actions."""
    team = inputs["team"]
    for i in np.flatnonzero(active):
        member, model = team[(i // eta) % len(team)], models[i % eta]
        if member["rule"] != "qnetwork" or model.n_rooms == inputs["pse_rooms"]:
            continue
        x = model.input_vector(locations[i], beliefs[i], size=inputs["pse_rooms"])
        if int(np.argmax(network_from_json(member["layers"]).forward(x))) >= model.n_actions:
            return {"asrp-binds"}
    return set()


UNSEEN = {
    ("end_tour", "added"): "it only lowers end's reward while u leads (by 1,000 at home, 10 elsewhere), "
    "where BM's end already lies below some room's reward in every mission searched (BM teams of 2-6 agents "
    "in 4-10 rooms, 80 seeds each); a Q-network team never reads the reward (it matters to training, A-182); "
    "firesearch_reward/end-tour-added-home and -in-a-room pin it (input end_tour)",
    ("rank_ties", "chained"): "it differs from anchored only on rooms whose beliefs chain within 1e-4 (three "
    "or more) or lie exactly 1e-4 apart, which no small mission meets; firesearch_reward/rank-ties-chained "
    "and -chained-boundary pin it (input rank_ties)",
}
"""Readings no mission replay can tell from the paper's value, with why (docs/conformance.md)."""


def separated(case: dict[str, Any]) -> set[tuple[str, str]]:
    """The ``(reading, value)`` pairs the valid mission ``case`` tells from the paper profile: it plays one
    or two readings (Eq. (12)'s aside) off the paper's value, and its outcome changes when that reading
    alone is set back to the paper's."""
    inputs = case["inputs"]
    off = [name for name, value in PAPER.items() if inputs[name] != value]
    if not off or len(off) > 2:
        return set()  # a profile's missions are not read for separations (one replay per reading)
    told = set()
    for name in off:
        try:
            other = ReferenceAdapter().replay_mission(**copy.deepcopy(inputs | {name: PAPER[name]}))
        except (ValueError, TypeError):
            continue  # the paper's reading cannot even replay these inputs: no clean separation
        if other != case["output"]:
            told.add((name, inputs[name]))
    return told


def claim_values(case: dict[str, Any]) -> tuple[list[float], list[int]] | None:
    """The values the claimant is chosen by at the end of a valid mission ``case`` (confidences, or the
    ``scaled`` rule's ratios, A-187) and the agents in the order ties go by; None under a unanimity rule."""
    inputs = case["inputs"]
    blocks = partition_states(inputs["n_rooms"], inputs["pse_rooms"])
    eta, rule = len(blocks), inputs["success_rule"]
    if rule == "by-script":
        rule = "scaled" if eta > 1 else "unanimous"
    beliefs = [np.asarray(b) for b in case["output"]["trace"][-1]["beliefs"]]
    agents = list(range(inputs["n_agents"]))
    if rule == "confident":
        return [FireSearch(len(blocks[i % eta])).confidence(beliefs[i]) for i in agents], agents
    if rule == "scaled":
        order = sorted(agents, key=lambda i: (i % eta, i // eta))
        return [scaled_value(beliefs[i]) for i in order], order
    return None


def _claim_problems(case: dict[str, Any]) -> list[str]:
    """A mission's claim must be clear of the tolerance's boundary (A-300), and the case carries
    ``claim-rtol`` exactly when an exact float comparison would name another claimant."""
    chosen = claim_values(case)
    if chosen is None:
        return []
    values, order = chosen
    problems = []
    if not claim_is_clear(values):
        problems.append(f"case {case['id']}: a confidence lies near the claim's tolerance (A-300): {values}")
    top = max(values)
    exact = None if top == 0.0 else order[values.index(top)]
    if (exact != case["output"]["claimant"]) != (CLAIM_FLAG in case["flags"]):
        depends = "depends" if exact != case["output"]["claimant"] else "does not depend"
        problems.append(
            f"case {case['id']}: its claimant {depends} on the tolerance: flag {CLAIM_FLAG!r} or not"
        )
    return problems


def check(cases: list[dict[str, Any]]) -> None:
    """The mission cases exercise every rule of :data:`RULES`, separate every reading's alternative value
    from the default (:func:`separated`), and keep their claims clear of the tolerance (A-300)."""
    valid = [case for case in cases if case["verdict"] == "valid"]
    covered = set().union(*(exercised(case) for case in valid))
    missing = [rule for rule in RULES if rule not in covered]
    if missing:
        raise RuntimeError(f"missions.json: no mission case exercises {missing}")
    told = set().union(*(separated(case) for case in valid))
    untold = [
        f"{r.name}={value}"
        for r in MISSION_READINGS
        for value in r.values[1:]
        if (r.name, value) not in told and (r.name, value) not in UNSEEN
    ]
    if untold:
        raise RuntimeError(f"missions.json: no mission case separates {untold} from the paper profile")
    problems = [problem for case in valid for problem in _claim_problems(case)]
    if problems:
        raise RuntimeError("missions.json: " + "; ".join(problems))
