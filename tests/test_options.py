"""The mission options: one checked value with the defaults (refimpl.options)."""

import dataclasses

import numpy as np
import pytest

from refimpl.completion import EQ12_READINGS
from refimpl.options import CHOICES, CONSENSUS_RULES, MissionOptions
from refimpl.readings import READINGS as SOURCE_READINGS


def test_defaults_are_the_papers_table_one_settings():
    options = MissionOptions()
    assert (options.pse_rooms, options.l, options.max_steps) == (10, 2, 30)
    assert (options.reading, options.consensus, options.message_loss, options.keep_beliefs) == (
        "equation",
        "nb",
        0.0,
        True,
    )


def test_every_reading_is_a_field_with_its_default_first():
    names = MissionOptions.names()
    assert {"reading": EQ12_READINGS, "consensus": CONSENSUS_RULES}.items() <= CHOICES.items()
    assert set(CHOICES) == {"consensus", *(r.name for r in SOURCE_READINGS)}  # the readings
    for name, allowed in CHOICES.items():
        assert name in names
        assert getattr(MissionOptions(), name) == allowed[0]
        for value in allowed:  # a study can enumerate them
            assert getattr(MissionOptions.of(**{name: value}), name) == value


@pytest.mark.parametrize(
    ("keywords", "kind", "pattern"),
    [
        ({"pse_rooms": 0}, ValueError, r"pse_rooms=0: must be >= 1"),
        ({"l": 1.5}, TypeError, r"l=1.5: must be an integer"),
        ({"max_steps": True}, TypeError, r"max_steps=True: must be an integer"),
        ({"reading": "majority"}, ValueError, r"reading='majority': must be one of \('equation', "),
        ({"consensus": "vote"}, ValueError, r"consensus='vote': must be one of \('nb', 'average', 'none'\)"),
        ({"message_loss": 1.0}, ValueError, r"message_loss=1.0: must lie in \[0, 1\)"),
        ({"message_loss": "0.1"}, TypeError, r"message_loss='0.1': must be a real number in \[0, 1\)"),
        ({"keep_beliefs": 1}, TypeError, r"keep_beliefs=1: must be True or False"),
        ({"speed": 2}, TypeError, r"speed=2: is not a mission option \(they are pse_rooms, l, reading, "),
    ],
)
def test_bad_options_are_refused_once_naming_the_option(keywords, kind, pattern):
    with pytest.raises(kind, match=pattern):
        MissionOptions.of(**keywords)


def test_of_takes_an_object_keywords_or_both():
    base = MissionOptions(l=3)
    assert MissionOptions.of(base) is base
    assert MissionOptions.of(base, max_steps=5) == MissionOptions(l=3, max_steps=5)
    assert MissionOptions.of(l=np.int64(3)).l == 3 and type(MissionOptions.of(l=np.int64(3)).l) is int
    with pytest.raises(TypeError, match=r"options=\{'l': 3\}: must be a refimpl.options.MissionOptions"):
        MissionOptions.of({"l": 3})


def test_options_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        MissionOptions().l = 3


def test_the_vectors_state_every_option_a_replay_depends_on():
    left_out = ("keep_beliefs", "fire", "spread", "allow_fixed_outcome")
    assert MissionOptions.vector_fields() == tuple(n for n in MissionOptions.names() if n not in left_out)
    assert {"timing", "step_cap", "success_rule", "model_20"} <= set(MissionOptions.vector_fields())
    assert list(MissionOptions().as_dict()) == list(MissionOptions.names())
