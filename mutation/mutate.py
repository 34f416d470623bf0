"""Mutation testing of the modules the conformance vectors cover, with the vectors as the only tests.

    python mutation/mutate.py refimpl/subenvironments.py [more modules ...] [--out DIR] [--scratch DIR]

For each module: copy the committed tree (``git archive HEAD``) into a scratch folder
(``SCRATCH/refimpl-mutation-<module>``; ``--scratch`` or ``$REFIMPL_MUTATION_SCRATCH``, by default the
system's temporary folder), record which of
its lines the vectors execute (coverage of ``mutation/run_vectors.py``), and let mutmut mutate those
lines only, running ``mutation/run_vectors.py`` against every mutant. Each module runs in its own copy,
so modules may run in parallel (one per core). The summary (killed / survived / timeout per module) and
the diff of every surviving mutant are written to ``DIR/<module>.txt`` (default ``mutation/results``).
Which survivors count as equivalent or out of the vectors' reach: A-142.
Needs the ``mutation`` extra: ``pip install -e .[mutation]`` (mutmut 2.x and coverage).
"""

from __future__ import annotations

import argparse
import io
import os
import shutil
import sqlite3
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUNNER = "python mutation/run_vectors.py"


def _run(command: list[str], cwd: Path, check: bool = True) -> str:
    env = {"PYTHONPATH": str(cwd), "PATH": _path(), "HOME": str(Path.home())}
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    if check and done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed in {cwd}:\n{done.stdout}\n{done.stderr}")
    return done.stdout


def _path() -> str:
    return os.environ.get("PATH", "/usr/bin:/bin")


def scratch_root(given: Path | None = None) -> Path:
    """Where the scratch copies go: ``given``, else ``$REFIMPL_MUTATION_SCRATCH``, else the temp folder."""
    if given is not None:
        return given
    return Path(os.environ.get("REFIMPL_MUTATION_SCRATCH") or tempfile.gettempdir())


def _scratch(module: str, root: Path) -> Path:
    folder = root / f"refimpl-mutation-{Path(module).stem}"
    if folder.exists():
        shutil.rmtree(folder)  # only a folder of this name, made by an earlier run
    folder.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def mutate(module: str, out: Path, scratch: Path | None = None) -> str:
    """Run mutmut on ``module`` (a path like ``refimpl/pomdp.py``) in a copy under ``scratch`` (see
    :func:`scratch_root`); return its summary line."""
    folder = _scratch(module, scratch_root(scratch))
    py = sys.executable
    _run([py, "-m", "coverage", "run", f"--include={module}", "mutation/run_vectors.py"], folder)
    _run(
        [py, "-m", "mutmut", "run", "--paths-to-mutate", module, "--runner", RUNNER,
         "--tests-dir", "mutation", "--use-coverage", "--no-progress"],
        folder,
        check=False,
    )  # fmt: skip
    statuses = _statuses(folder)
    survivors = [ident for ident, status in statuses if status in ("bad_survived", "bad_timeout")]
    shows = [_run([py, "-m", "mutmut", "show", ident], folder, check=False) for ident in survivors]
    counts = {status: sum(1 for _, s in statuses if s == status) for status in {s for _, s in statuses}}
    summary = (
        f"{module}: {len(statuses)} mutants, {counts.get('ok_killed', 0)} killed, "
        f"{counts.get('bad_survived', 0)} survived, {counts.get('bad_timeout', 0)} timed out, "
        f"{counts.get('ok_suspicious', 0)} suspicious"
    )
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{Path(module).stem}.txt").write_text(summary + "\n\n" + "\n".join(shows), encoding="utf-8")
    return summary


def _statuses(folder: Path) -> list[tuple[str, str]]:
    """(mutant id, status) of every mutant of the run, from mutmut's cache."""
    with sqlite3.connect(folder / ".mutmut-cache") as cache:
        rows = cache.execute("SELECT id, status FROM Mutant ORDER BY id").fetchall()
    return [(str(ident), status) for ident, status in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="+", help="paths such as refimpl/pomdp.py")
    parser.add_argument("--out", type=Path, default=ROOT / "mutation" / "results")
    parser.add_argument(
        "--scratch",
        type=Path,
        help="folder for the scratch copies (default $REFIMPL_MUTATION_SCRATCH, else the temp folder)",
    )
    args = parser.parse_args()
    for module in args.modules:
        print(mutate(module, args.out, args.scratch), flush=True)


if __name__ == "__main__":
    main()
