"""The catalogue of readings (refimpl.readings.CATALOGUE) is the one table every use is derived from or held
to: the mission options, the model's fields, the trainer's readings, the command line and the docs."""

import dataclasses
import re
from pathlib import Path

from refimpl import learning
from refimpl.cli import build_parser
from refimpl.firesearch import FireSearch
from refimpl.options import CHOICES, MissionOptions
from refimpl.readings import CATALOGUE, PROFILES, READINGS, TRAINING_READINGS

ROOT = Path(__file__).resolve().parent.parent
SCOPES = ("mission", "model", "summary", "training")


def test_one_row_per_reading_each_complete():
    names = [r.name for r in CATALOGUE]
    assert len(names) == len(set(names))
    register = (ROOT / "docs" / "ambiguities.md").read_text(encoding="utf-8")
    for row in CATALOGUE:
        assert row.default == row.paper == row.values[0] and len(set(row.values)) == len(row.values) >= 2
        assert row.companion is None or row.companion in row.values
        assert row.scope in SCOPES and isinstance(row.retrain, bool) and row.summary
        assert f"### {row.register}" in register
        assert len(row.meanings) in (0, len(row.values))
    assert {r.name for r in CATALOGUE if r.companion is None} == {"consensus"}  # no reading of the sources


def test_the_profiles_and_the_mission_options_are_the_catalogues():
    assert {
        "paper": {r.name: r.default for r in READINGS},
        "companion": {r.name: r.companion for r in READINGS},
    } == PROFILES
    assert dict(CHOICES) == {r.name: r.values for r in CATALOGUE if r.scope != "training"}
    defaults = MissionOptions()
    assert all(getattr(defaults, name) == values[0] for name, values in CHOICES.items())


def test_the_models_fields_are_the_model_rows():
    fields = {f.name: f.default for f in dataclasses.fields(FireSearch) if f.name != "n_rooms"}
    assert fields == {r.name: r.default for r in CATALOGUE if r.scope == "model"}


def test_the_trainers_reading_fields_are_catalogue_rows_with_their_defaults():
    fields = {f.name: f.default for f in dataclasses.fields(learning.TrainingConfig)}
    readings = [r.name for r in TRAINING_READINGS] + [*learning.MODEL_READINGS, *learning.CONSENSUS_READINGS]
    rows = {r.name: r for r in CATALOGUE}
    assert {name: fields[name] for name in readings} == {name: rows[name].default for name in readings}
    assert all(r.retrain for r in TRAINING_READINGS)


def test_every_row_a_mission_takes_is_a_flag_of_evaluate():
    flags = {a.dest: a for a in build_parser()._subparsers._group_actions[0].choices["evaluate"]._actions}
    for name, values in CHOICES.items():
        assert tuple(flags[name].choices) == values


def catalogue_table() -> str:
    """The catalogue as the Markdown table of docs/case-study-model.md."""
    lines = [
        "| name | values (default first) | companion | register | scope | retrain | what it selects |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in CATALOGUE:
        companion = "—" if r.companion is None else r.companion
        cells = (
            f"`{r.name}`",
            ", ".join(r.values),
            companion,
            r.register,
            r.scope,
            "yes" if r.retrain else "no",
        )
        lines.append("| " + " | ".join((*cells, r.summary)) + " |")
    return "\n".join(lines)


def test_the_docs_table_is_the_catalogue():
    text = (ROOT / "docs" / "case-study-model.md").read_text(encoding="utf-8")
    found = re.search(r"^\| name \| values \(default first\).*?(?=\n\n)", text, re.M | re.S)
    assert found is not None and found.group(0) == catalogue_table(), "print catalogue_table() into the docs"
