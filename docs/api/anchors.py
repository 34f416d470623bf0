"""MkDocs hook: anchors for the API reference's links (see ``docs/api/griffe_links.py``).

docs/equations.md gets ``eq-N`` on the first table row of each equation N (rows start ``| Eq. (N)`` or
``| Eqs. (N)–(M)``) and docs/ambiguities.md gets ``a-NNN`` on the heading of each entry ``### A-NNN``, as
autorefs anchors, so the pages themselves stay plain Markdown.
"""

from __future__ import annotations

import re
from typing import Any

ROW = re.compile(r"^\| (?:Eqs?\. )?(\(\d+\)(?:–\(\d+\))?)")
ENTRY = re.compile(r"^#{2,4} A-(\d{3})\b")


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    if page.file.src_uri == "equations.md":
        return _equation_anchors(markdown)
    if page.file.src_uri == "ambiguities.md":
        return "\n".join(
            f"[](){{#a-{m.group(1)}}}\n{line}" if (m := ENTRY.match(line)) else line
            for line in markdown.split("\n")
        )
    return markdown


def _equation_anchors(markdown: str) -> str:
    seen: set[str] = set()
    lines = []
    for line in markdown.split("\n"):
        match = ROW.match(line)
        if match:
            numbers = [n for n in re.findall(r"\d+", match.group(1)) if n not in seen]
            seen.update(numbers)
            marks = "".join(f"[](){{#eq-{n}}}" for n in numbers)
            line = f"| {marks}{line[2:]}"
        lines.append(line)
    return "\n".join(lines)
