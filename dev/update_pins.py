"""Move the exactly pinned test tools of pyproject.toml to the newest releases the package index serves.

Run from the repository root: ``python dev/update_pins.py``, then reinstall
(``python -m pip install -e ".[test,plot,progress]"``) and run ``python -m pytest``; commit the new pins
only when the suite is green. Only lines of the form ``"name==version"`` in the ``test`` extra change.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"
PIN = re.compile(r'^(\s*)"([A-Za-z0-9_.-]+)==([^"]+)"', re.MULTILINE)


def newest(name: str) -> str:
    """The newest release of ``name`` that ``pip index versions`` reports."""
    done = subprocess.run(
        [sys.executable, "-m", "pip", "index", "versions", name], capture_output=True, text=True, check=True
    )
    match = re.match(rf"{re.escape(name)} \(([^)]+)\)", done.stdout.strip(), re.IGNORECASE)
    if match is None:
        raise SystemExit(f"update_pins: cannot read the newest version of {name} from: {done.stdout!r}")
    return match.group(1)


def main() -> int:
    text = PYPROJECT.read_text()
    start = text.index("\ntest = [")
    end = text.index("]", start)
    block = text[start:end]

    def bump(match: re.Match[str]) -> str:
        indent, name, old = match.groups()
        new = newest(name)
        print(f"{name}: {old} -> {new}" if new != old else f"{name}: {old} (newest)")
        return f'{indent}"{name}=={new}"'

    PYPROJECT.write_text(text[:start] + PIN.sub(bump, block) + text[end:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
