"""docs/security.md, "No pickle", "No eval or exec", "Nothing fetched": the package's syntax trees hold no
pickle-like, network, process or code-running machinery (and the scan finds each in a sample)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "refimpl"

# --- 4. security (docs/security.md) ---------------------------------------------------------------------

FORBIDDEN_MODULES = {
    "pickle",
    "_pickle",
    "cPickle",
    "dill",
    "cloudpickle",
    "joblib",
    "marshal",
    "shelve",
    "subprocess",
    "socket",
    "ssl",
    "urllib",
    "http",
    "ftplib",
    "requests",
    "ctypes",
}
FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "system", "popen", "execv", "execve", "spawnv"}
ALLOWED = {"refimpl/conformance/processes.py": {"subprocess"}, "refimpl/portability.py": {"subprocess"}}
"""The named exceptions (docs/security.md): the harness starts the adapter command the user names, and
the portability check runs refimpl itself in child processes."""


def findings(source, filename="<source>"):
    """Every use of pickle-like, network, process or code-running machinery in ``source``, as text."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            names = []
        allowed = ALLOWED.get(filename, set())
        found += [
            f"{filename}:{node.lineno}: imports {n}"
            for n in names
            if n.split(".")[0] in FORBIDDEN_MODULES and n.split(".")[0] not in allowed
        ]
        if isinstance(node, ast.Call):
            called = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "")
            if called in FORBIDDEN_CALLS:
                found.append(f"{filename}:{node.lineno}: calls {called}")
            for keyword in node.keywords:
                if keyword.arg == "allow_pickle" and not (
                    isinstance(keyword.value, ast.Constant) and keyword.value.value is False
                ):
                    found.append(f"{filename}:{node.lineno}: allow_pickle is not the literal False")
            on_numpy = any(isinstance(n, ast.Name) and n.id == "np" for n in ast.walk(node.func))
            if (
                on_numpy
                and called in ("load", "save")
                and not any(k.arg == "allow_pickle" for k in node.keywords)
            ):
                found.append(f"{filename}:{node.lineno}: np.{called} without allow_pickle=False")
    return found


def test_the_package_has_no_pickle_eval_exec_or_network_code():
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        problems += findings(path.read_text(encoding="utf-8"), str(path.relative_to(PACKAGE.parent)))
    assert problems == []


@pytest.mark.parametrize(
    ("source", "problem"),
    [
        ("import pickle\n", "imports pickle"),
        ("from urllib.request import urlopen\n", "imports urllib.request"),
        ("import subprocess as sp\n", "imports subprocess"),
        ("eval('1')\n", "calls eval"),
        ("exec(text)\n", "calls exec"),
        ("os.system('ls')\n", "calls system"),
        ("np.load(path)\n", "np.load without allow_pickle=False"),
        ("np.save(path, a)\n", "np.save without allow_pickle=False"),
        ("np.load(path, allow_pickle=True)\n", "allow_pickle is not the literal False"),
        ("np.save(path, a, allow_pickle=flag)\n", "allow_pickle is not the literal False"),
    ],
)
def test_the_scan_finds_what_it_looks_for(source, problem):
    assert findings(source) == [f"<source>:1: {problem}"]


def test_the_scan_accepts_the_safe_forms():
    assert findings("np.load(f, allow_pickle=False)\nnp.save(f, a, allow_pickle=False)\nimport json\n") == []
