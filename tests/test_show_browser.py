"""The replay page in a real browser: Debian's headless ``chromium`` renders it with the record's
iteration count and outcome, its keys and buttons step through the mission, nothing is fetched from the
network, and it fits a phone's width. Skips without chromium (``apt-get install chromium``)."""

import json
import struct

import pytest
from browser import Page, chromium, run

from refimpl.baselines import Greedy
from refimpl.evaluation import mission_generators
from refimpl.mission import run_mission
from refimpl.show import replay_frames, write_replay

pytestmark = pytest.mark.optional("browser")


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    """(record, file URL) of a 25-room, 8-agent mission of BM, whose Eq. (12) ends some agents."""
    chromium()
    record = run_mission(25, 8, [Greedy()], rng=mission_generators(3, 1)[0])
    path = write_replay(record, tmp_path_factory.mktemp("page") / "mission.html")
    return record, path.as_uri()


@pytest.fixture
def page(mission, tmp_path):
    page = Page(tmp_path / "profile")
    page.call("Network.enable")
    page.call("Page.enable")
    page.call("Page.navigate", url=mission[1])
    page.wait_for("Page.loadEventFired")
    yield page
    page.close()


def test_the_rendered_page_states_the_records_iterations_and_outcome(mission, tmp_path):
    record, url = mission
    dom = run(tmp_path / "profile", "--dump-dom", url)
    assert 'data-ready="true"' in dom, "the page's script ran"
    assert f"<strong>{record.iterations} iterations</strong>" in dom
    verdict = "✔ success" if record.success else "✘ failure"
    assert f'id="verdict">{verdict}</span>' in dom
    assert f"claims room {record.claimed_room}; the fire is in room {record.fire_room}" in dom
    assert f"step 0 of {record.iterations}" in dom


def png_size(path):
    width, height = struct.unpack(">II", path.read_bytes()[16:24])
    return width, height


@pytest.mark.parametrize("size", [(1280, 800), (390, 844)])
def test_screenshots_at_desktop_and_phone_width(mission, tmp_path, size):
    shot = tmp_path / "shot.png"
    run(tmp_path / "profile", f"--window-size={size[0]},{size[1]}", f"--screenshot={shot}", mission[1])
    assert png_size(shot) == size and shot.stat().st_size > 20_000  # a drawn page, not a blank one


def step_text(page):
    return page.evaluate("document.getElementById('step').textContent")


def test_keys_and_buttons_step_through_the_record(mission, page):
    record, _ = mission
    n = record.iterations
    assert step_text(page) == f"step 0 of {n}"
    page.press("ArrowRight", "ArrowRight", 39)
    page.press("ArrowRight", "ArrowRight", 39)
    assert step_text(page) == f"step 2 of {n}"
    page.press("ArrowLeft", "ArrowLeft", 37)
    assert step_text(page) == f"step 1 of {n}"
    titles = "JSON.stringify([...document.querySelectorAll('.bar.after')].map(b => b.title))"
    shown = json.loads(page.evaluate(titles))
    belief = record.trace[0].beliefs[7]
    assert f"{belief[-1]:.3f} after consensus" in shown[-1], "agent 7's last bar is the record's, step 1"
    grouped = sorted(i for group in replay_frames(record)["steps"][0]["groups"] for i in group)
    marked = "JSON.stringify([...document.querySelectorAll('.agent[style]')].map(c => +c.dataset.agent))"
    assert json.loads(page.evaluate(marked)) == grouped, "the consensus groups' cards are marked"
    page.press("End", "End", 35)
    assert step_text(page) == f"step {n} of {n}"
    page.press("ArrowRight", "ArrowRight", 39)
    assert step_text(page) == f"step {n} of {n}", "no step past the end"
    page.press("Home", "Home", 36)
    page.evaluate("document.getElementById('forward').click()")
    assert step_text(page) == f"step 1 of {n}"
    page.press(" ", "Space", 32)
    assert page.evaluate("document.getElementById('play').textContent") == "pause"
    page.press(" ", "Space", 32)
    assert page.evaluate("document.getElementById('play').textContent") == "play"


def test_nothing_is_fetched_from_the_network(mission, page):
    sent = [e for e in page.events if e.get("method") == "Network.requestWillBeSent"]
    urls = [e["params"]["request"]["url"] for e in sent]
    assert urls == [mission[1]], "only the page itself is loaded"
    assert page.evaluate("performance.getEntriesByType('resource').length") == 0


def test_the_page_fits_a_phone_width(page):
    page.call("Emulation.setDeviceMetricsOverride", width=390, height=844, deviceScaleFactor=2, mobile=True)
    page.evaluate("window.dispatchEvent(new Event('resize'))")
    assert page.evaluate("document.documentElement.scrollWidth") <= 390


def test_the_page_names_lost_consensus_messages(tmp_path):
    record = run_mission(25, 8, [Greedy()], rng=mission_generators(3, 1)[0], message_loss=0.6)
    first = next(
        t for t, step in enumerate(record.trace, start=1)
        if any(not step.received[i][j] for i in range(8) for j in range(8) if i % 3 == j % 3 and i != j
               and step.observations[i] != -1 and step.observations[j] != -1)
    )  # fmt: skip
    page = Page(tmp_path / "profile")
    try:
        page.call("Page.enable")
        page.call("Page.navigate", url=write_replay(record, tmp_path / "lossy.html").as_uri())
        page.wait_for("Page.loadEventFired")
        for _ in range(first):
            page.press("ArrowRight", "ArrowRight", 39)
        text = page.evaluate("document.getElementById('beliefs').textContent")
    finally:
        page.close()
    assert "(lost the messages of " in text
