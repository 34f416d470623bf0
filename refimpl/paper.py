"""The index of the paper: each equation and section refimpl implements, where, and what tests it.

One table, :data:`INDEX`, maps a place in the paper (``Eq. (5), §III-A``) to the functions that
implement it (fully qualified names), the tests that prove them, the conformance-vector functions that
encode them and the register entries (docs/ambiguities.md) their readings depend on. The vector
generator takes each vector function's ``equation`` header from here, docs/equations.md prints the
table (:func:`markdown_table`), and ``tests/test_paper_index.py`` holds the docs, the register, the
vectors and the code to it.

Numbering: the paper's equations are numbered (1)–(12) as printed; agents, sub-environments, rooms and
actions are 1-based in the paper and 0-based in the code (A-010).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["INDEX", "Entry", "entry_of_vector", "markdown_table", "resolve"]


@dataclass(frozen=True)
class Entry:
    """One place in the paper and everything that depends on it.

    ``place`` is the citation as docstrings and vector headers write it; ``equations`` the paper's
    equation numbers it covers (empty for a section without a numbered equation); ``tests`` pytest node
    ids below ``tests/`` (``file.py::name``; ``*`` matches any run of characters in the name).
    """

    place: str
    equations: tuple[int, ...]
    what: str
    functions: tuple[str, ...]
    tests: tuple[str, ...]
    vectors: tuple[str, ...] = ()
    ambiguities: tuple[str, ...] = ()


INDEX: tuple[Entry, ...] = (
    Entry(
        "Eq. (1), §II-A",
        (1,),
        "the POMDP (S, A, O, T, R, γ)",
        ("refimpl.pomdp.POMDP",),
        ("test_pomdp.py::test_pomdp_*",),
        ambiguities=("A-020", "A-022", "A-024"),
    ),
    Entry(
        "§II-A",
        (),
        "absolute transition model T(s′ | a)",
        ("refimpl.pomdp.absolute_transition_pomdp", "refimpl.pomdp.is_absolute"),
        ("test_pomdp.py::test_absolute_*", "test_pomdp.py::test_relative_grid_move_up_is_not_absolute"),
        ambiguities=("A-021", "A-032"),
    ),
    Entry(
        "§II-A (Bayes filter)",
        (),
        "the Bayes filter",
        ("refimpl.pomdp.predict", "refimpl.pomdp.belief_update"),
        (
            "test_pomdp.py::test_belief_update_matches_brute_force_bayes",
            "test_pomdp.py::test_hundred_thousand_updates_stay_normalised_and_finite",
        ),
        ("belief_update",),
        ("A-020", "A-023"),
    ),
    Entry(
        "Eq. (2), §II-B",
        (2,),
        "the independent learner π_i: the Q-network, its policy and its training",
        ("refimpl.qnet.QNetwork", "refimpl.policies.QPolicy", "refimpl.learning.train"),
        ("test_qnet.py::test_*", "test_learning.py::test_*"),
        ("qnetwork_forward",),
        ("A-050", "A-051", "A-052", "A-053", "A-054", "A-055", "A-056", "A-080", "A-081", "A-082"),
    ),
    Entry(
        "Eq. (3), §II-C",
        (3,),
        "one consensus step with weights α_ij",
        ("refimpl.consensus.consensus_step",),
        ("test_consensus.py::test_step_matches_eq3_with_own_term_and_stays_on_simplex",),
        ("consensus_step",),
        ("A-025", "A-026"),
    ),
    Entry(
        "Eq. (3) iterated, §II-C",
        (3,),
        "average consensus, with lost messages",
        ("refimpl.consensus.average_consensus",),
        (
            "test_consensus.py::test_average_consensus_*",
            "test_consensus.py::test_a_round_with_every_message_lost_does_not_count_as_settled",
        ),
        ("average_consensus",),
        ("A-027", "A-028"),
    ),
    Entry(
        "§II-C (NB rule)",
        (),
        "novelty-biased consensus of the case study",
        ("refimpl.consensus.novelty_biased_consensus",),
        ("test_consensus.py::test_nb_*",),
        ("novelty_biased_consensus",),
        ("A-029",),
    ),
    Entry(
        "Eq. (4), §III-A",
        (4,),
        "the PSE's sizes Δ_S and Δ_A = Δ_S + 1",
        ("refimpl.mission.Mission",),
        ("test_mission.py::test_extended_building_layout",),
        ambiguities=("A-013",),
    ),
    Entry(
        "Eq. (5), §III-A",
        (5,),
        "η = ⌈dim(S_env) / Δ_S⌉ sub-environments of consecutive states",
        ("refimpl.subenvironments.num_subenvironments", "refimpl.subenvironments.partition_states"),
        (
            "test_subenvironments.py::test_partition_covers_every_state_once_in_order",
            "test_subenvironments.py::test_eq5_is_the_ceiling",
            "test_subenvironments.py::test_paper_scenarios",
        ),
        ("num_subenvironments", "partition_states"),
        ("A-013",),
    ),
    Entry(
        "Eqs. (6)–(7), §III-A",
        (6, 7),
        "ASRP: the argmax of the first e outputs",
        ("refimpl.subenvironments.asrp_action", "refimpl.policies.QPolicy"),
        ("test_subenvironments.py::test_asrp_*", "test_mission.py::MissionMachine"),
        ("asrp_action", "qpolicy_action"),
        ("A-007", "A-008", "A-009", "A-012"),
    ),
    Entry(
        "Eq. (8), §III-B",
        (8,),
        "N_w = ⌊r / η⌋ + [w ≤ r mod η] agents per sub-environment",
        ("refimpl.distribution.agent_counts",),
        (
            "test_distribution.py::test_eq8_counts_are_balanced_and_non_increasing",
            "test_distribution.py::test_paper_scenarios",
        ),
        ("agent_counts",),
        ("A-004", "A-010"),
    ),
    Entry(
        "Eq. (9), §III-B",
        (9,),
        "the distribution matrix D",
        ("refimpl.distribution.distribution_matrix",),
        (
            "test_distribution.py::test_eq10_of_eq9_equals_eq8",
            "test_distribution.py::test_distribution_matrix_worked_example",
        ),
        ("distribution_matrix",),
        ("A-002", "A-010"),
    ),
    Entry(
        "Eq. (10), §III-B",
        (10,),
        "N_w = Σ_i d_iw",
        ("refimpl.distribution.counts_from_matrix",),
        (
            "test_distribution.py::test_eq10_of_eq9_equals_eq8",
            "test_distribution.py::test_counts_accept_rows_of_ended_agents",
        ),
        ("counts_from_matrix",),
        ("A-003", "A-011"),
    ),
    Entry(
        "Eq. (11), §III-C",
        (11,),
        "d_iw ← 0 after end",
        ("refimpl.completion.record_end",),
        ("test_completion.py::test_eq11_never_increases_a_count_and_is_idempotent",),
        ("record_end",),
        ("A-011",),
    ),
    Entry(
        "Eq. (12), §III-C",
        (12,),
        "the coordinated end",
        ("refimpl.completion.mission_complete", "refimpl.completion.coordinated_action"),
        (
            "test_completion.py::test_eq12_every_reading_is_monotone",
            "test_completion.py::test_worked_example_of_section_3c",
            "test_completion.py::test_readings_differ_when_a_subenvironment_starts_with_two",
            "test_mission.py::test_coordinated_end_in_18x5",
        ),
        ("mission_complete",),
        ("A-001", "A-005", "A-006", "A-061"),
    ),
    Entry(
        "§IV (fire-search model)",
        (),
        "the fire-search model: belief, drift, sensor, the policy input",
        ("refimpl.firesearch.FireSearch", "refimpl.firesearch.FireSearch.belief_update"),
        (
            "test_firesearch.py::test_belief_update_agrees_with_tabular_pomdp",
            "test_firesearch.py::test_one_update_at_ten_rooms",
        ),
        ("firesearch_belief_update",),
        ("A-030", "A-031", "A-032", "A-033", "A-042", "A-045", "A-046"),
    ),
    Entry(
        "§III-A 2) over §IV",
        (),
        "the policy input of a smaller sub-environment, padded to the PSE",
        ("refimpl.firesearch.FireSearch.input_vector",),
        ("test_firesearch.py::test_input_vector_layout",),
        ("firesearch_input_vector",),
        ("A-008",),
    ),
    Entry(
        "§IV (reward of [1])",
        (),
        "the reward of [1]",
        ("refimpl.firesearch.FireSearch.reward",),
        (
            "test_firesearch.py::test_reward_*",
            "test_firesearch.py::test_case_*",
            "test_firesearch.py::test_tour_*",
        ),
        ("firesearch_reward",),
        ("A-034", "A-035", "A-036", "A-037", "A-038", "A-039", "A-040"),
    ),
    Entry(
        "§IV-A (BM)",
        (),
        "the greedy baseline BM: argmax_a R(b, a)",
        ("refimpl.baselines.Greedy", "refimpl.firesearch.FireSearch.greedy_action"),
        ("test_firesearch.py::test_greedy_*",),
        ("firesearch_greedy_action",),
        ("A-041",),
    ),
    Entry(
        "Eqs. (5)–(12), §III over §IV",
        (5, 6, 7, 8, 9, 10, 11, 12),
        "the mission loop: success and iterations (§IV-A)",
        ("refimpl.mission.Mission", "refimpl.mission.run_mission", "refimpl.mission.replay_mission"),
        ("test_mission.py::MissionMachine", "test_mission.py::test_success_rule"),
        ("replay_mission",),
        ("A-060", "A-061", "A-062", "A-063", "A-064", "A-065", "A-066"),
    ),
    Entry(
        "§IV-A (success)",
        (),
        "the room a finished mission names, under each success rule",
        ("refimpl.success.claim",),
        ("test_success_ties.py::test_*", "test_readings.py::test_success_rules_on_one_environment"),
        ("mission_claim",),
        ("A-043", "A-062", "A-187", "A-300"),
    ),
    Entry(
        "§II-C in a mission",
        (3,),
        "lost consensus messages in a mission",
        ("refimpl.mission.Mission",),
        (
            "test_mission.py::test_missions_survive_lost_messages",
            "test_mission.py::test_a_lost_message_leaves_the_receiver_alone",
        ),
        ambiguities=("A-028", "A-067"),
    ),
    Entry(
        "§IV-A, Table I",
        (),
        "success rate (Wilson 95 %) and iterations mean ± std",
        ("refimpl.evaluation.evaluate", "refimpl.evaluation.summarise", "refimpl.evaluation.wilson_interval"),
        ("test_evaluation.py::test_*",),
        ambiguities=("A-066",),
    ),
    Entry(
        "§IV, Table I, Figs. 2–3",
        (),
        "the experiments",
        ("refimpl.experiments.table_one", "refimpl.experiments.train_scenarios"),
        ("test_experiments.py::test_*",),
    ),
    Entry(
        "§III over §IV and §II-B, batched",
        (),
        "the vectorised twins, bitwise equal to the reference",
        ("refimpl.fast.mission.run_mission_batched", "refimpl.fast.learning.train_batched"),
        (
            "test_fast.py::test_run_mission_batched_records_equal_the_reference_loop",
            "test_fast_model_readings.py::test_mission_twin_equals_the_reference_under_*",
            "test_fast_learning.py::test_twin_equals_reference",
        ),
        ambiguities=("A-090", "A-091", "A-092", "A-093", "A-094"),
    ),
    Entry(
        "§III–§IV as an RL environment",
        (),
        "the PettingZoo ParallelEnv",
        ("refimpl.parallel_env.FireSearchParallelEnv",),
        ("test_parallel_env.py::test_*",),
        ambiguities=("A-110", "A-111", "A-112", "A-113", "A-114"),
    ),
)
"""Every place of the paper refimpl implements, in the paper's order."""


def entry_of_vector(function: str) -> Entry:
    """The entry whose vectors include the vector function ``function``."""
    matches = [entry for entry in INDEX if function in entry.vectors]
    if len(matches) != 1:
        raise ValueError(f"function={function!r}: must be the vector function of exactly one index entry")
    return matches[0]


def resolve(name: str) -> object:
    """The object a fully qualified name (``refimpl.distribution.agent_counts``) names."""
    parts = name.split(".")
    for split in range(len(parts), 0, -1):
        try:
            target: object = importlib.import_module(".".join(parts[:split]))
        except ModuleNotFoundError:
            continue
        for attribute in parts[split:]:
            target = getattr(target, attribute)
        return target
    raise ValueError(f"name={name!r}: names no importable module")


def markdown_table() -> str:
    """The index as the table of docs/equations.md."""
    rows = ["| place | what | functions | tests | vectors | register |", "|---|---|---|---|---|---|"]
    for entry in INDEX:
        cells = (
            entry.place,
            entry.what.replace("|", "\\|"),
            ", ".join(f"`{name}`" for name in entry.functions),
            ", ".join(f"`{test}`" for test in entry.tests),
            ", ".join(f"`{name}`" for name in entry.vectors) or "—",
            ", ".join(entry.ambiguities) or "—",
        )
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"
