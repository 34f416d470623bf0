"""The README's Python example runs and prints what it says, docs/index.md gives the same commands, and
.ci/run uses only commands the README gives: its set-up and test commands, then every extra and the
browser, and the tests of the opt-in features."""

import re
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib", reason="reading pyproject.toml needs Python >= 3.11")

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def blocks(language):
    return re.findall(rf"^```{language}\n(.*?)^```$", README, re.MULTILINE | re.DOTALL)


def test_the_python_example_runs_as_its_comments_say():
    (example,) = blocks("python")
    namespace = {}
    exec(compile(example, "README.md", "exec"), namespace)
    record = namespace["record"]
    assert "(False, 4)" in example and (record.success, record.iterations) == (False, 4)
    assert f"claiming room {record.claimed_room} while the fire is in room {record.fire_room}" in " ".join(
        README.split()
    )
    assert repr(record) == (  # a short repr: the outcome, the options changed, the trace's length
        f"MissionRecord(n_rooms=25, n_agents=8, fire_room={record.fire_room}, "
        f"claimed_room={record.claimed_room}, claimant={record.claimant}, success=False, iterations=4, "
        "options=MissionOptions(pse_rooms=25), trace=<4 steps>)"
    )


def readme_commands():
    """(set-up, main job, tests) from the README's sh block, and every inline command it mentions."""
    (shell,) = blocks("sh")
    commands = [line.split("#")[0].strip() for line in shell.splitlines() if line.strip()]
    prose = re.sub(r"^```.*?^```$", "", README, flags=re.MULTILINE | re.DOTALL)
    inline = {" ".join(span.split()) for span in re.findall(r"`([^`]+)`", prose)}
    return commands, inline


def test_ci_runs_only_the_readme_commands_and_every_extra():
    (setup, _main, tests), inline = readme_commands()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    lines = [line for line in ci.splitlines() if line and not line.startswith(("#", "set ", "cd "))]
    assert lines[:2] == [setup, tests], "CI first runs the README's set-up and tests as they stand"
    every_extra = 'python -m pip install -e ".[all]"'
    browser = "apt-get update && apt-get install -y chromium"  # the replay page's browser tests
    optional = f"{tests} -m optional"  # then the tests of the opt-in features, which skipped before
    assert every_extra in inline and browser in inline and optional in inline
    assert lines[2:] == [every_extra, browser, optional]


def test_all_installs_every_extra():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    extras = extras["optional-dependencies"]
    (combined,) = extras.pop("all")
    assert combined == f"refimpl[{','.join(extras)}]"
    (setup, _main, _tests), _ = readme_commands()
    chosen = re.search(r"\.\[([\w,]+)\]", setup).group(1).split(",")
    assert set(chosen) < set(extras), "the set-up installs some extras, not all"
    for opt_in in set(extras) - set(chosen):
        assert f"`{opt_in}`" in README, f"the README names the opt-in extra {opt_in!r}"


def test_the_site_home_gives_the_readme_commands():
    home = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    (shell,) = blocks("sh")
    assert f"```sh\n{shell}```" in home


def test_the_training_time_is_measured_once_and_said_alike():
    results = " ".join((ROOT / "docs" / "results.md").read_text(encoding="utf-8").split())
    measured = re.search(r"`refimpl reproduce --train` took (\d+) s wall and (\d+) CPU-s", results).groups()
    assert "({} s wall and {} CPU-s on two cores, as measured in docs/results.md)".format(*measured) in (
        " ".join(README.split())
    )
    tutorial = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    assert "minute" not in tutorial, "the tutorial points to the README's figure rather than its own"
