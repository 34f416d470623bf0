"""docs/tutorial.md never rots: its ```python snippets print their **Output** blocks, and every chapter
(a ``## N.`` heading) runs on its own, in a fresh namespace, its snippets in order.

A snippet whose first line is ``# requires: <module>`` needs an optional extra: the first test skips it,
the second runs the whole page when every such module is importable. The snippets are the project's own
documentation, executed here on purpose; the package itself never executes text (docs/security.md).
"""

import contextlib
import importlib.util
import io
import re
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.MULTILINE | re.DOTALL)
REQUIRES = re.compile(r"# requires: (\w+)\n")


def snippets():
    """(chapter, line, code, expected output or None, required module or None) for each python block."""
    text = TUTORIAL.read_text(encoding="utf-8")
    blocks = list(FENCE.finditer(text))
    chapters = [(m.start(), m.group(1)) for m in re.finditer(r"^## (\d+)\. ", text, re.MULTILINE)]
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
        chapter = max(int(n) for start, n in chapters if start < block.start())
        found.append((chapter, line, code, expected, required.group(1) if required else None))
    return found


def run(with_extras):
    """Run each chapter in a namespace of its own; {chapter: its namespace}."""
    namespaces = {}
    for chapter, line, code, expected, required in snippets():
        if required and not with_extras:
            continue
        namespace = namespaces.setdefault(chapter, {"__name__": f"tutorial_chapter_{chapter}"})
        output = io.StringIO()
        with contextlib.redirect_stdout(output):
            exec(compile(code, f"{TUTORIAL}:{line}", "exec"), namespace)
        if expected is not None:
            assert output.getvalue() == expected, f"{TUTORIAL.name}, snippet at line {line}"
    return namespaces


def test_the_page_is_well_formed():
    text = TUTORIAL.read_text(encoding="utf-8")
    assert {match.group(1) for match in FENCE.finditer(text)} == {"python", "text"}
    assert text.count("```") == 2 * len(FENCE.findall(text)), "an unbalanced code fence"
    found = snippets()
    assert len(found) >= 15
    assert sum(expected is not None for *_, expected, _ in found) >= 14
    assert {required for *_, required in found} == {None, "matplotlib", "pettingzoo"}
    assert sorted({chapter for chapter, *_ in found}) == list(range(1, 13)), "every chapter has a snippet"


def test_core_snippets_run_and_print_their_output_chapter_by_chapter(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespaces = run(with_extras=False)
    assert (tmp_path / "mission.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    spec = importlib.util.spec_from_file_location("replay_hook", TUTORIAL.parent / "api" / "replay.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    assert hook.tutorial_record() == namespaces[10]["record"] == namespaces[8]["record"], (
        "the site's embedded replay (docs/api/replay.py) is the tutorial's mission"
    )


@pytest.mark.optional("pettingzoo")
def test_every_snippet_runs_with_the_extras(tmp_path, monkeypatch):
    for *_, required in snippets():
        if required:
            pytest.importorskip(required)
    monkeypatch.chdir(tmp_path)
    run(with_extras=True)
    for picture in ("mission.png", "reward.png"):  # written by chapters 10 and 12
        assert (tmp_path / picture).read_bytes().startswith(b"\x89PNG")
