"""The README's Python example runs, and .ci/run uses exactly the README's set-up and test commands."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def blocks(language):
    return re.findall(rf"^```{language}\n(.*?)^```$", README, re.MULTILINE | re.DOTALL)


def test_the_python_example_runs():
    (example,) = blocks("python")
    namespace = {}
    exec(compile(example, "README.md", "exec"), namespace)
    assert namespace["record"].iterations >= 1


def test_ci_runs_the_readme_commands():
    (shell,) = blocks("sh")
    commands = [line.split("#")[0].strip() for line in shell.splitlines() if line.strip()]
    setup, _main, tests = commands
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert [line for line in ci.splitlines() if line and not line.startswith(("#", "set ", "cd "))] == [
        setup,
        tests,
    ]
