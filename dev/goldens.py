"""Record every result of refimpl a pure move must keep, and compare a checkout with a recording.

Run with the interpreter of the checkout under test (its venv imports that checkout's ``refimpl``)::

    python dev/goldens.py record DIR     # write the goldens into DIR (replaced)
    python dev/goldens.py compare DIR    # record afresh into a temporary folder and compare file by file

The goldens, one file each (text as printed; the vectors and the trained policy sets as files):

- ``refimpl vectors generate``: every vector file and the schema;
- ``refimpl reproduce --json --missions 10``, with and without ``--reference``;
- ``refimpl sensitivity --json --missions 10 --seeds 0,1`` (every reading and the companion profile);
- ``refimpl evaluate --json --missions 10`` for every value of every reading (``--set NAME=VALUE``), and
  under each profile, in four buildings (25 rooms 8 agents and 20 rooms 6 agents; BM and a learned team);
- ``refimpl train --episodes 20`` under each profile: every file of the policy set written;
- the shipped weights, ``refimpl/weights/*``.

Every command runs niced with one BLAS thread. A record takes a few minutes on one quiet core.
"""

from __future__ import annotations

import argparse
import difflib
import filecmp
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# Every reading of the command line and its values, the paper profile's first (the public option names).
READINGS: dict[str, tuple[str, ...]] = {
    "reading": ("equation", "example", "half"),
    "consensus": ("nb", "average", "none"),
    "timing": ("next-step", "same-step"),
    "single": ("coordinated", "uncoordinated"),
    "alignment": ("room", "shifted"),
    "all_on_one": ("mean", "scaled"),
    "success_rule": ("confident", "unanimous", "unanimous-u", "scaled", "by-script"),
    "step_cap": ("retire", "count-out"),
    "fire": ("building", "subenvironment"),
    "spread": ("sample", "population"),
    "drift": ("fraction", "per-room"),
    "rank_ties": ("anchored", "chained"),
    "home_tours": ("spread", "companion"),
    "end_tour": ("none", "added"),
    "bm_ties": ("lowest", "last"),
    "model_20": ("general", "companion"),
    "replay": ("ring", "history"),
    "next_state": ("consensus", "own"),
    "end_target": ("blended", "reward"),
}
BUILDINGS = (("25", "8", "bm"), ("25", "8", "extended"), ("20", "6", "bm"), ("20", "6", "dedicated"))
MISSIONS = "10"

# Runs inside one child: every evaluate of the list in argv[1] (a JSON file) through refimpl.cli.main.
_EVALUATE_ALL = """
import contextlib, io, json, sys
from refimpl.cli import main
out = {}
for name, argv in json.loads(open(sys.argv[1]).read()):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    out[name] = {"rc": code, "stdout": stdout.getvalue(), "stderr": stderr.getvalue() if code else ""}
print(json.dumps(out, indent=1, sort_keys=True))
"""


def _env() -> dict[str, str]:
    return os.environ | {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _run(args: list[str], cwd: Path) -> str:
    """The stdout of ``refimpl ARGS`` (niced); a failure stops the record with its stderr."""
    done = subprocess.run(
        ["nice", "-n", "10", sys.executable, "-m", "refimpl", *args],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise SystemExit(f"goldens: refimpl {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


def _evaluations() -> list[tuple[str, list[str]]]:
    runs = []
    for rooms, agents, policy in BUILDINGS:
        base = ["evaluate", "--rooms", rooms, "--agents", agents, "--policy", policy]
        base += ["--missions", MISSIONS, "--json"]
        stem = f"{rooms}x{agents}-{policy}"
        for profile in ("paper", "companion"):
            runs.append((f"{stem} profile={profile}", [*base, "--profile", profile]))
        for name, values in READINGS.items():
            for value in values:
                runs.append((f"{stem} {name}={value}", [*base, "--set", f"{name}={value}"]))
    return runs


def _sha256_tree(folder: Path) -> str:
    return "".join(
        f"{hashlib.sha256(path.read_bytes()).hexdigest()}  {path.relative_to(folder)}\n"
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    )


def record(out: Path) -> None:
    """Write every golden into ``out`` (emptied first)."""
    import refimpl

    package = Path(refimpl.__file__).resolve().parent
    work = package.parent
    print(f"goldens: recording refimpl at {package}", flush=True)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    with tempfile.TemporaryDirectory() as scratch_name:
        scratch = Path(scratch_name)
        _run(["vectors", "generate", str(out / "vectors")], work)
        print("goldens: vectors", flush=True)
        common = ["reproduce", "--json", "--missions", MISSIONS, "--out", str(scratch / "figures")]
        (out / "reproduce.json").write_text(_run(common, work))
        (out / "reproduce-reference.json").write_text(_run([*common, "--reference"], work))
        print("goldens: reproduce", flush=True)
        study = ["sensitivity", "--json", "--missions", MISSIONS, "--seeds", "0,1"]
        (out / "sensitivity.json").write_text(_run([*study, "--out", str(scratch / "study")], work))
        print("goldens: sensitivity", flush=True)
        listing = scratch / "evaluations.json"
        listing.write_text(json.dumps(_evaluations()))
        done = subprocess.run(
            ["nice", "-n", "10", sys.executable, "-c", _EVALUATE_ALL, str(listing)],
            cwd=work,
            env=_env(),
            capture_output=True,
            text=True,
            check=True,
        )
        (out / "evaluate.json").write_text(done.stdout)
        print("goldens: evaluate", flush=True)
        for profile in ("paper", "companion"):
            policies = scratch / f"train-{profile}"
            _run(["train", "--episodes", "20", "--profile", profile, "--out", str(policies)], work)
            (out / f"train-{profile}.sha256").write_text(_sha256_tree(policies))
        print("goldens: train", flush=True)
    (out / "weights.sha256").write_text(_sha256_tree(package / "weights"))


def compare(golden: Path) -> int:
    """Record afresh and compare with ``golden`` file by file; 0 when every file is the same bytes."""
    if not golden.is_dir():
        raise SystemExit(f"goldens: {golden} is not a folder of goldens")
    with tempfile.TemporaryDirectory() as fresh_name:
        fresh = Path(fresh_name) / "goldens"
        record(fresh)
        names = sorted({p.relative_to(golden) for p in golden.rglob("*") if p.is_file()})
        names_now = sorted({p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file()})
        differ = [n for n in sorted(set(names) | set(names_now)) if not _same(golden / n, fresh / n)]
        for name in differ:
            print(f"DIFFERS  {name}")
            _show_difference(golden / name, fresh / name)
        same = len(names) - len(differ)
        print(f"goldens: {same} of {len(names)} files the same bytes; {len(differ)} differ")
        return 1 if differ else 0


def _same(a: Path, b: Path) -> bool:
    return a.is_file() and b.is_file() and filecmp.cmp(a, b, shallow=False)


def _show_difference(a: Path, b: Path) -> None:
    if not (a.is_file() and b.is_file()):
        print(f"  only in {'the golden' if a.is_file() else 'this checkout'}")
        return
    if a.suffix == ".json" and a.name == "evaluate.json":
        old, new = json.loads(a.read_text()), json.loads(b.read_text())
        for key in sorted(set(old) | set(new)):
            if old.get(key) != new.get(key):
                print(f"  {key}: {old.get(key)} -> {new.get(key)}")
        return
    old, new = (path.read_text(errors="replace").splitlines() for path in (a, b))
    diff = difflib.unified_diff(old, new, lineterm="", n=0)
    for line in list(diff)[:20]:
        print(f"  {line[:200]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("record", "compare"))
    parser.add_argument("folder", type=Path)
    args = parser.parse_args(argv)
    if args.action == "record":
        record(args.folder)
        return 0
    return compare(args.folder)


if __name__ == "__main__":
    sys.exit(main())
