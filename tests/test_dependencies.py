"""Dependencies point one way: measured on the package's own import statements.

Every ``import`` of a module counts, at its top and inside functions alike (a function-level import is an
edge all the same, only a later one). The graph has one node per module of ``refimpl/``; the closure of a
module adds the packages its imports pass through (``refimpl.fast`` for ``refimpl.fast.kernels``), but not
the root ``refimpl``, the public face, which imports the public API of every part by design.
"""

import ast
import re
from functools import cache
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "refimpl"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def graph() -> dict[str, set[str]]:
    """Module name → the refimpl modules its import statements name (anywhere in the file)."""
    modules = {_module_name(path): path for path in PACKAGE.rglob("*.py")}
    edges: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                targets.add(base)
                targets.update(f"{base}.{alias.name}" for alias in node.names)
        edges[name] = {t for t in targets if t in modules and t != name}
    return edges


def closure(start: str) -> set[str]:
    """Every module that importing ``start`` loads, apart from the root package (see the docstring)."""
    edges, seen, todo = graph(), set(), [start]
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        parents = [module.rsplit(".", k)[0] for k in range(1, module.count("."))]
        todo.extend([*edges.get(module, ()), *(p for p in parents if p != "refimpl")])
    return seen - {start}


def _cycles() -> list[list[str]]:
    """The import circles: strongly connected components of more than one module (Tarjan)."""
    edges, index, low, stack, on_stack, found = graph(), {}, {}, [], set(), []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for target in sorted(edges[module]):
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in on_stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in sorted(edges):
        if module not in index:
            visit(module)
    return found


def test_the_graph_sees_function_level_imports():
    """The measure itself: a function-level import is an edge (refimpl.plotting imports matplotlib only
    inside functions, and refimpl.records imports the layout only for its types)."""
    assert "refimpl.layout" in graph()["refimpl.records"]
    assert "refimpl.mission" in graph()["refimpl.evaluation"]


def test_no_import_cycle():
    assert _cycles() == []


def test_the_command_line_is_imported_by_nothing():
    importers = {m for m, targets in graph().items() if "refimpl.cli" in targets}
    assert importers == {"refimpl.__main__"}


LOOP = ["refimpl.mission", "refimpl.options", "refimpl.readings", "refimpl.parallel_env"]
TRAINER = {"refimpl.learning", "refimpl.fast.learning", "refimpl.qnet", "refimpl.network_file"}


@pytest.mark.parametrize(
    "module", ["refimpl.mission", "refimpl.options", "refimpl.readings", "refimpl.layout"]
)
def test_the_mission_loop_does_not_load_the_trainer(module):
    """The reference loop and what it is built from reach neither the trainer nor its network file."""
    assert closure(module).isdisjoint(TRAINER | {"refimpl.cli"})
    assert not [m for m in closure(module) if m.startswith("refimpl.fast")]  # nor the twin
    assert "refimpl.options" in closure("refimpl.mission")  # the measure reaches the loop's options


ARCHITECTURE = PACKAGE.parent / "docs" / "architecture.md"


def wings() -> list[tuple[str, list[str]]]:
    """The wings of docs/architecture.md's table, bottom to top: (wing, its modules as dotted names; a
    name ending in ``.`` stands for a folder's every module)."""
    rows = re.findall(r"^\| ([^|]+?) \| ([^|]+?) \|", ARCHITECTURE.read_text(encoding="utf-8"), re.M)
    found = []
    for wing, cell in rows[1:]:  # the header apart (its rule has no cells)
        names = re.findall(r"`([\w/]+)`", cell)
        found.append((wing, [f"refimpl.{n.rstrip('/').replace('/', '.')}" + ("." if n.endswith("/") else "")
                             for n in names]))  # fmt: skip
    return found


def wing_of(module: str) -> int | None:
    """The rank of the row that names ``module`` alone, else of the row that names its folder."""
    for named in (lambda m: module == m, lambda m: m.endswith(".") and f"{module}.".startswith(m)):
        for rank, (_, members) in enumerate(wings()):
            if any(named(m) for m in members):
                return rank
    return None


def test_every_module_has_a_wing_in_the_architecture_table():
    left_out = sorted(m for m in graph() if m not in ("refimpl", "refimpl.__main__") and wing_of(m) is None)
    assert wing_of("refimpl.fast") == wing_of("refimpl.fast.mission") != wing_of("refimpl.cli")
    assert (
        wing_of("refimpl.sensitivity.command")
        == wing_of("refimpl.cli")
        > wing_of("refimpl.sensitivity.study")
    )
    assert left_out == [], f"docs/architecture.md names no wing for {left_out}"


def test_each_wing_imports_only_the_wings_below_it_or_itself():
    upward = [
        f"{module} ({wings()[wing_of(module)][0]}) imports {target} ({wings()[wing_of(target)][0]})"
        for module, targets in graph().items()
        if wing_of(module) is not None
        for target in targets
        if wing_of(target) is not None and wing_of(target) > wing_of(module)
    ]
    assert upward == []
