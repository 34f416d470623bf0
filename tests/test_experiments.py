"""refimpl.experiments: training the scenarios, Table I and its text, on a tiny trained policy set."""

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from tiny_policies import TINY

from refimpl.experiments import PAPER_TABLE_I, SCENARIOS, format_table, table_one, train_scenarios
from refimpl.figures import smoothed
from refimpl.policy_store import SHIPPED, load_policies


def test_training_does_not_depend_on_the_executor(tiny_set):
    _, results = tiny_set
    with ThreadPoolExecutor(1) as one:
        serial = train_scenarios(300, 0, scenarios=SCENARIOS[:1], executor=one, **TINY)
    assert [n.to_bytes() for n in serial[0].networks] == [n.to_bytes() for n in results[0].networks]


def test_table_one_has_every_row_of_the_paper(tiny_set):
    rows = table_one(load_policies(tiny_set[0]), missions=2)
    assert [(r.rooms, r.agents, r.policy) for r in rows] == list(PAPER_TABLE_I)
    text = format_table(rows)
    assert text.count("\n") == len(rows) + 1 and "10Lx3A extended" in text


def test_smoothed_is_a_trailing_mean():
    assert smoothed(np.array([1.0, 3.0, 5.0, 7.0]), window=2).tolist() == [1.0, 2.0, 4.0, 6.0]


def test_results_page_shows_what_reproduce_prints():
    """docs/results.md quotes Table I verbatim; regenerate it when the model or the weights change."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "results.md").read_text(encoding="utf-8")
    table = format_table(table_one(load_policies(SHIPPED)))
    assert table in page
