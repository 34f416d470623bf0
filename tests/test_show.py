"""refimpl.show and ``refimpl show``: the replay page holds the record ``evaluate`` evaluates, and its
frames follow from the record (tests/test_show_browser.py renders it in a real browser)."""

import json
import re

import numpy as np
import pytest

from refimpl.baselines import Greedy
from refimpl.cli import main
from refimpl.evaluation import mission_generators
from refimpl.firesearch import END
from refimpl.mission import run_mission
from refimpl.records import MissionRecord
from refimpl.show import ENDINGS, replay_frames, replay_page

DATA = re.compile(r'<script type="application/json" id="replay-data">(.*?)</script>', re.DOTALL)


def page_data(text):
    return json.loads(DATA.search(text).group(1))


def show(tmp_path, *argv):
    out = tmp_path / "mission.html"
    assert main(["show", *argv, "--out", str(out)]) == 0
    return page_data(out.read_text(encoding="utf-8"))


@pytest.mark.parametrize(
    "argv",
    [
        ["--rooms", "25", "--agents", "8", "--policy", "extended", "--seed", "3"],
        [
            "--rooms",
            "18",
            "--agents",
            "5",
            "--policy",
            "bm",
            "--seed",
            "1",
            "--reading",
            "example",
            "--set",
            "timing=same-step",
        ],
    ],
)
def test_show_pages_the_missions_evaluate_evaluates(tmp_path, capsys, argv):
    pages = [show(tmp_path, *argv, "--mission", str(k)) for k in range(3)]
    assert main(["evaluate", *argv, "--missions", "3", "--json"]) == 0
    evaluated = json.loads(capsys.readouterr().out.splitlines()[-1])
    iterations = [page["record"]["iterations"] for page in pages]
    assert evaluated["iterations_mean"] == pytest.approx(np.mean(iterations), abs=0)
    assert evaluated["successes"] == sum(page["record"]["success"] for page in pages)
    assert all(page["frames"]["end"]["iterations"] == page["record"]["iterations"] for page in pages)


def test_show_pages_mission_k_of_the_seed(tmp_path):
    page = show(tmp_path, "--rooms", "25", "--agents", "8", "--policy", "bm", "--seed", "3", "--mission", "4")
    # BM plans over the whole building (pse_rooms = rooms), as evaluate runs it
    record = run_mission(25, 8, [Greedy()], rng=mission_generators(3, 10)[4], pse_rooms=25)
    assert page["record"] == json.loads(json.dumps(record.to_dict()))


def test_show_checks_its_out_before_any_work(tmp_path, capsys):
    for out in (tmp_path, tmp_path / "missing" / "m.html"):
        assert main(["show", "--rooms", "10", "--agents", "3", "--out", str(out)]) == 2
        assert "must name a file in an existing folder" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_show_refuses_a_negative_mission_in_one_line(tmp_path, capsys):
    assert (
        main(["show", "--rooms", "10", "--agents", "3", "--mission", "-1", "--out", str(tmp_path / "x")]) == 2
    )
    assert "--mission=-1: must be >= 0" in capsys.readouterr().err


def record_under(**options):
    return run_mission(25, 8, [Greedy()], rng=mission_generators(5, 1)[0], **options)


@pytest.mark.parametrize(
    "options",
    [{}, {"message_loss": 0.3}, {"timing": "same-step", "step_cap": "count-out"}, {"consensus": "none"}],
)
def test_frames_follow_from_the_record(options):
    record = record_under(**options)
    frames = replay_frames(record)
    steps = frames["steps"]
    assert len(steps) == record.iterations == frames["end"]["iterations"]
    ended = [e["agent"] for step in steps for e in step["ended"]]
    assert sorted(ended) == list(range(8)), "every agent leaves the mission once"
    for t, (step, recorded) in enumerate(zip(steps, record.trace, strict=True)):
        grouped = {i for group in step["groups"] for i in group}
        for i in range(8):
            if i not in grouped:  # no consensus: the belief after the own update is the recorded one
                assert step["before"][i] == list(recorded.beliefs[i])
        for e in step["ended"]:
            assert e["reason"] in ENDINGS
            assert (recorded.actions[e["agent"]] == END) == (e["reason"] != "cap")
        assert step["state"]["counts"] == [sum(step["state"]["active"][w::3]) for w in range(3)]
        if t and any(steps[t - 1]["state"]["eq12"]) and options.get("timing") != "same-step":
            assert {e["reason"] for e in step["ended"]} == {"eq12"}
    assert frames["end"]["success"] == record.success and frames["end"]["claimant"] == record.claimant


def test_frames_refuse_what_is_not_a_replayable_record():
    record = record_under()
    with pytest.raises(TypeError, match=r"record=.*must be a MissionRecord"):
        replay_frames(record.to_dict())
    with pytest.raises(ValueError, match="keep its beliefs"):
        replay_frames(record_under(keep_beliefs=False))
    step = record.trace[0]
    beliefs = (tuple(0.5 * b for b in step.beliefs[0]), *step.beliefs[1:])
    first = type(step)(step.actions, step.observations, beliefs)
    tampered = MissionRecord(**{**record.__dict__, "trace": (first, *record.trace[1:])})
    with pytest.raises(ValueError, match="must replay to itself"):
        replay_frames(tampered)
    longer = MissionRecord(**{**record.__dict__, "trace": (*record.trace, record.trace[-1])})
    with pytest.raises(ValueError, match="must replay to itself"):
        replay_frames(longer)


def test_the_page_is_self_contained_and_holds_the_record():
    record = record_under()
    text = replay_page(record, title="a <test> mission")
    assert page_data(text)["record"] == json.loads(json.dumps(record.to_dict()))
    assert "<title>a &lt;test&gt; mission</title>" in text
    assert "default-src 'none'" in text, "the content security policy forbids loading anything"
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert not re.search(r"@import|url\(\s*['\"]?(https?:)?//", text)


def test_the_page_colours_are_okabe_ito():
    text = replay_page(record_under())
    okabe_ito = {"#e69f00", "#56b4e9", "#009e73", "#f0e442", "#0072b2", "#d55e00", "#cc79a7"}
    roles = dict(re.findall(r"--(before|after|fire|claim): (#[0-9a-f]{6})", text))
    assert set(roles) == {"before", "after", "fire", "claim"} and set(roles.values()) <= okabe_ito
