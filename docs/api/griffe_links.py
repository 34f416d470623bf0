"""A Griffe extension for the API reference: docstrings written for readers of the code become links.

- Sphinx roles (``:func:`train```, ``:class:`~refimpl.mission.MissionRecord```) become code spans that link
  to the object's entry when the object is in the reference (its module's ``__all__``), else plain code.
- Constants bound together (``U_STAY, U_SPREAD = 0.7, 0.3``), which Griffe skips, get an entry each.
- "Eq. (5)", "eqs. (8)–(10)" link to the equation's row in docs/equations.md, and register ids
  (A-010, "A-050 – A-057") to their entry in docs/ambiguities.md; ``docs/api/anchors.py`` puts the anchors
  (``eq-5``, ``a-010``) there. A citation with no anchor fails the strict build, so a docstring cannot cite
  an equation or an entry that the pages do not have.
"""

from __future__ import annotations

import ast
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|data|attr|mod|obj|exc):`~?\.?([^`]+)`")
CODE = re.compile(r"(``?)[^`]+?\1")  # code spans: left as they are
EQUATIONS = re.compile(r"\b([Ee]qs?\.\s*)(\(\d+\)(?:\s*(?:–|-|,|and|or|to)\s*\(\d+\))*)")
NUMBER = re.compile(r"\((\d+)\)")
REGISTER = re.compile(r"\bA-(\d{3})\b")


class DocstringLinks(griffe.Extension):
    """Rewrites every docstring once the object tree is loaded (so names resolve across modules)."""

    def on_module_members(self, *, node: Any, mod: griffe.Module, **kwargs: Any) -> None:
        for statement in getattr(node, "body", []):
            if not (isinstance(statement, ast.Assign) and len(statement.targets) == 1):
                continue
            names, values = statement.targets[0], statement.value
            if not (isinstance(names, ast.Tuple) and isinstance(values, ast.Tuple)):
                continue
            for name, value in zip(names.elts, values.elts, strict=True):
                if isinstance(name, ast.Name) and name.id not in mod.members:
                    attribute = griffe.Attribute(
                        name.id,
                        lineno=statement.lineno,
                        endlineno=statement.end_lineno,
                        value=ast.unparse(value),
                    )
                    attribute.labels.add("module-attribute")
                    mod.set_member(name.id, attribute)

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if obj.docstring is None:
            return
        package = loader.modules_collection.get_member("refimpl")
        obj.docstring.value = _outside_code(
            ROLE.sub(lambda m: _role(m.group(1), obj, package), obj.docstring.value), _cite
        )


def _outside_code(text: str, rewrite: Any) -> str:
    """Apply ``rewrite`` to the text outside code spans and indented code blocks."""
    out, start = [], 0
    for span in CODE.finditer(text):
        out += [rewrite(text[start : span.start()]), span.group(0)]
        start = span.end()
    return "".join([*out, rewrite(text[start:])])


def _cite(text: str) -> str:
    lines = []
    for line in text.split("\n"):
        if line.startswith("    "):  # an indented code block
            lines.append(line)
            continue
        line = EQUATIONS.sub(_equations, line)
        lines.append(REGISTER.sub(r"[A-\1][a-\1]", line))
    return "\n".join(lines)


def _equations(match: re.Match[str]) -> str:
    """One equation links as a whole ("[Eq. (5)]"), several link number by number."""
    words, numbers = match.groups()
    found = NUMBER.findall(numbers)
    if len(found) == 1:
        return f"[{words}{numbers}][eq-{found[0]}]"
    return words + NUMBER.sub(r"[(\1)][eq-\1]", numbers)


def _role(target: str, obj: griffe.Object, package: griffe.Module) -> str:
    path = _documented(target, obj, package)
    shown = target if target.startswith("refimpl") else target.lstrip(".")
    return f"[`{shown}`][{path}]" if path else f"`{shown}`"


def _documented(target: str, obj: griffe.Object, package: griffe.Module) -> str | None:
    """The path of the reference entry for ``target`` (an object, or the class or module holding it)."""
    head, _, _ = target.partition(".")
    candidates = []
    if target.startswith("refimpl"):
        candidates.append(target)
    scope = obj if obj.is_module else obj.module
    for where in (scope, scope.parent):
        if where is not None and head in where.members:
            member = where.members[head]
            base = member.target_path if member.is_alias else member.path
            candidates.append(base + target[len(head) :])
    candidates += [f"{module.path}.{target}" for module in _modules(package) if head in module.members]
    for candidate in candidates:
        path = _entry(candidate, package)
        if path:
            return path
    return None


def _entry(path: str, package: griffe.Module) -> str | None:
    """The longest prefix of ``path`` that the reference renders: a module, or a name in its ``__all__``."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        try:
            found = package.modules_collection.get_member(prefix)
        except (KeyError, ValueError):
            continue
        if found.is_alias:
            continue
        if found.is_module:
            return prefix if not prefix.split(".")[-1].startswith("_") else None
        module = found.module
        name = prefix[len(module.path) + 1 :].split(".")[0]
        exports = [str(e) for e in (module.exports or [])]
        if name in exports:
            return f"{module.path}.{name}"
    return None


def _modules(package: griffe.Module) -> list[griffe.Module]:
    found = [package]
    for member in package.members.values():
        if not member.is_alias and member.is_module:
            found += _modules(member)
    return found
