"""Loading an adapter by name: ``"module:factory"`` or ``"path/to/file.py:factory"`` (A-134).

The one place the harness runs code the user names (docs/security.md); :mod:`.adapter` re-exports
:func:`adapter_factory` and :func:`load_adapter`.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from .._validation import fail

__all__ = ["adapter_factory", "load_adapter"]


def adapter_factory(spec: str) -> Callable[[], object]:
    """The factory named ``"module:factory"`` or ``"path/to/file.py:factory"``, without calling it.

    ``module`` must be importable (installed, or on ``PYTHONPATH``): a console script does not put the
    current folder on ``sys.path``. A file path (ending in ``.py``) is loaded as Python runs a script,
    with the file's folder first on ``sys.path``. ``factory`` may be a dotted attribute path.
    """
    if not isinstance(spec, str):
        fail("adapter", spec, 'must be a string "module:factory"', TypeError)
    module_name, _, attribute = spec.rpartition(":")
    if not module_name or not attribute:
        fail("adapter", spec, 'must have the form "module:factory" or "path/to/file.py:factory"')
    try:
        target: Any = _import(module_name)
    except (OSError, ImportError) as exc:
        raise ValueError(f"adapter={spec!r}: cannot import module {module_name!r} ({exc})") from None
    except Exception as exc:  # the module's own code failed: SyntaxError, NameError, ...
        problem = f"{type(exc).__name__}: {exc}"
        raise ValueError(f"adapter={spec!r}: importing {module_name!r} raised {problem}") from None
    for part in attribute.split("."):
        if not hasattr(target, part):
            fail("adapter", spec, f"module {module_name!r} has no attribute {attribute!r}")
        target = getattr(target, part)
    if not callable(target):
        fail("adapter", spec, f"{attribute!r} must be callable (a class or a factory function)", TypeError)
    return target


def _import(module_name: str) -> ModuleType:
    """Import a module by name, or a ``.py`` file by path (registered as ``refimpl_adapter_<stem>``)."""
    if not module_name.endswith(".py"):
        return importlib.import_module(module_name)
    path = Path(module_name).resolve()
    if not path.is_file():
        raise ImportError(f"no such file: {module_name}")
    name = "refimpl_adapter_" + "".join(c if c.isalnum() else "_" for c in path.stem)
    if (loaded := sys.modules.get(name)) is not None and getattr(loaded, "__file__", None) == str(path):
        return loaded
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {module_name} as a Python file")
    module = importlib.util.module_from_spec(spec)
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load_adapter(spec: str) -> object:
    """Build the adapter named ``spec`` (see :func:`adapter_factory`): find its factory and call it."""
    return adapter_factory(spec)()
