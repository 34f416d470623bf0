"""The replay page: one self-contained HTML file that draws a mission record step by step.

The record (:meth:`refimpl.records.MissionRecord.to_dict`) and its frames (:func:`replay_frames`) are
written into the page as JSON; the page's script only draws them, so every number it shows is the
record's. Style and script are inlined and the page's content security policy forbids loading anything
else, so it opens from disk with no network.
"""

from __future__ import annotations

import html
import json
import os
import tempfile
from importlib.resources import files
from pathlib import Path
from typing import Any

from .._validation import fail
from ..firesearch import OBSERVATIONS
from ..records import MissionRecord
from .frames import ENDINGS, replay_frames

__all__ = ["replay_page", "write_replay"]


def _asset(name: str) -> str:
    return files(__package__).joinpath(name).read_text(encoding="utf-8")


def _about(record: MissionRecord) -> str:
    options = record.options
    changed = "".join(f", {k} = {v}" for k, v in options.changed_readings().items() if k != "reading")
    return (
        f"{record.n_rooms} rooms, {record.n_agents} agents, Δ_S = {options.pse_rooms}; Eq. (12) with "
        f"l = {options.l}, reading {options.reading} (A-005); consensus {options.consensus} (A-063); "
        f"step cap {options.max_steps} (A-064){changed}."
    )


def replay_page(record: MissionRecord, title: str | None = None) -> str:
    """The HTML page replaying ``record`` (which must keep its beliefs), titled ``title``."""
    frames = replay_frames(record)  # checks the record first
    if title is not None and not isinstance(title, str):
        fail("title", title, "must be a string or None", TypeError)
    title = title or f"A mission in {record.n_rooms} rooms with {record.n_agents} agents"
    options = record.options
    data: dict[str, Any] = {
        "about": _about(record),
        "record": record.to_dict(),
        "frames": frames,
        "observations": list(OBSERVATIONS),
        "endings": ENDINGS,
        "options": {"l": options.l, "reading": options.reading},
    }
    text = json.dumps(data, ensure_ascii=False, allow_nan=False).replace("</", "<\\/")
    page = _asset("page.html")
    for key, value in (
        ("__CSS__", _asset("page.css")),
        ("__JS__", _asset("page.js")),
        ("__TITLE__", html.escape(title)),
    ):
        page = page.replace(key, value)
    return page.replace("__DATA__", text)


def write_replay(record: MissionRecord, path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Write :func:`replay_page` of ``record`` to ``path`` (UTF-8, whole or not at all: through a temporary
    file beside it) and return the path."""
    if not isinstance(path, (str, os.PathLike)):
        fail("path", path, "must be a str or an os.PathLike", TypeError)
    target = Path(path)
    text = replay_page(record, title)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            file.write(text)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target
