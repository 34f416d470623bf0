"""Modules are split by concern, not grown: no module of refimpl/ over 450 lines and no test file over 600
(issue 19). A module that would pass the bound is split where its concerns part, and the architecture's
table (docs/architecture.md) names the new module's wing."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LIMITS = {"refimpl": 450, "tests": 600}


@pytest.mark.parametrize("folder", sorted(LIMITS))
def test_no_file_passes_its_folders_bound(folder):
    files = (ROOT / folder).rglob("*.py")
    lines = {path: len(path.read_text(encoding="utf-8").splitlines()) for path in files}
    assert len(lines) > 10  # the measure reaches the files
    over = sorted(f"{path.relative_to(ROOT)}: {n}" for path, n in lines.items() if n > LIMITS[folder])
    assert over == [], f"over {LIMITS[folder]} lines: {over}"
