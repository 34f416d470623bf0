"""docs/tutorial.md never rots: its ```python snippets run in order and print their **Output** blocks.

A snippet whose first line is ``# requires: <module>`` needs an optional extra: the first test skips it,
the second runs the whole page when every such module is importable. The snippets are the project's own
documentation, executed here on purpose; the package itself never executes text (docs/security.md).
"""

import contextlib
import io
import re
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.MULTILINE | re.DOTALL)
REQUIRES = re.compile(r"# requires: (\w+)\n")


def snippets():
    """(line, code, expected output or None, required module or None) for each python block, in order."""
    text = TUTORIAL.read_text(encoding="utf-8")
    blocks = list(FENCE.finditer(text))
    found = []
    for k, block in enumerate(blocks):
        if block.group(1) != "python":
            continue
        code = block.group(2)
        expected = None
        if k + 1 < len(blocks) and blocks[k + 1].group(1) == "text":
            between = text[block.end() : blocks[k + 1].start()].strip()
            if between in ("", "**Output**"):
                expected = blocks[k + 1].group(2)
        required = REQUIRES.match(code)
        line = text.count("\n", 0, block.start()) + 2
        found.append((line, code, expected, required.group(1) if required else None))
    return found


def run(with_extras):
    namespace = {"__name__": "tutorial"}
    for line, code, expected, required in snippets():
        if required and not with_extras:
            continue
        output = io.StringIO()
        with contextlib.redirect_stdout(output):
            exec(compile(code, f"{TUTORIAL}:{line}", "exec"), namespace)
        if expected is not None:
            assert output.getvalue() == expected, f"{TUTORIAL.name}, snippet at line {line}"


def test_the_page_is_well_formed():
    text = TUTORIAL.read_text(encoding="utf-8")
    assert {match.group(1) for match in FENCE.finditer(text)} == {"python", "text"}
    assert text.count("```") == 2 * len(FENCE.findall(text)), "an unbalanced code fence"
    found = snippets()
    assert len(found) >= 15
    assert sum(expected is not None for _, _, expected, _ in found) >= 14
    assert {required for *_, required in found} == {None, "matplotlib", "pettingzoo"}


def test_core_snippets_run_and_print_their_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run(with_extras=False)


def test_every_snippet_runs_with_the_extras(tmp_path, monkeypatch):
    for _, _, _, required in snippets():
        if required:
            pytest.importorskip(required)
    monkeypatch.chdir(tmp_path)
    run(with_extras=True)
    for picture in ("mission.png", "reward.png"):
        assert (tmp_path / picture).read_bytes().startswith(b"\x89PNG")
