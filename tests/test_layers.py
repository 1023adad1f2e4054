"""The package's layers import one way (``DESIGN.md``, "Target layout").

Every module under ``src/apfnav`` is parsed with :mod:`ast` (nothing is imported) and
every import is collected: at module level and inside functions and methods, ``import x``
and ``from x import y``, relative imports resolved. Each module belongs to one layer::

    errors, io  <-  control  <-  baselines  <-  sim  <-  scenarios  <-  experiments
                <-  plots  <-  cli

and may import only its own layer and those to its left. The package surface
(``apfnav/__init__.py``, ``_entry.py``, ``__main__.py``) may reference anything, lazily;
the root package itself may be imported for ``__version__``. The one upward reach
allowed is a result object's convenience method: :data:`ALLOWED_UPWARD`.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "apfnav"

#: Layer of each first-level name under ``apfnav`` (module or sub-package), left to right.
LAYERS: dict[str, int] = {
    "errors": 0,
    "io": 0,
    "control": 1,
    "presets": 1,  # the named parameter sets of apfnav.control, re-exported at the top
    "vehicle_io": 1,  # the vehicle adapters of apfnav.control, re-exported at the top
    "baselines": 2,
    "sim": 3,
    "scenarios": 4,
    "experiments": 5,
    "envs": 5,  # the Gymnasium environments, over scenarios like the experiments
    "plots": 6,
    "cli": 7,
}

#: The package surface: may reference any layer (lazily).
SURFACE = {"apfnav", "apfnav._entry", "apfnav.__main__"}

#: (importing module, function or method, imported module): the upward imports allowed.
ALLOWED_UPWARD = {
    ("apfnav.sim.simulate", "SimResult.plot", "apfnav.plots.paths"),
    ("apfnav.sim.simulate", "SimResult.to_html", "apfnav.plots.html"),
}

#: Third-party packages the controller core must not import at module level.
NOT_IN_CONTROL = ("numba", "matplotlib", "pydantic", "pydantic_core", "scipy")


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    target: str  # the imported module (for ``from m import name``: m.name if a module)
    names: tuple[str, ...]  # names taken by ``from m import ...`` (empty for ``import m``)
    where: str  # dotted function / method path, "" at module level
    line: int

    def __str__(self) -> str:
        what = f"from {self.target} import {', '.join(self.names)}" if self.names else (
            f"import {self.target}")
        inside = f" (in {self.where})" if self.where else ""
        return f"{self.module}:{self.line}{inside}: {what}"


def _module_names() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _module_names()


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _resolve(module: str, level: int, name: str | None) -> str:
    """The absolute name of ``from <level dots><name> import ...`` in ``module``."""
    if level == 0:
        return name or ""
    base = module.split(".")
    if not _is_package(module):
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _imports(module: str) -> Iterator[Import]:
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"), str(MODULES[module]))

    def visit(node: ast.AST, where: str) -> Iterator[Import]:
        for child in ast.iter_child_nodes(node):
            inner = where
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                inner = f"{where}.{child.name}" if where else child.name
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield Import(module, alias.name, (), where, child.lineno)
            elif isinstance(child, ast.ImportFrom):
                base = _resolve(module, child.level, child.module)
                for alias in child.names:
                    sub = f"{base}.{alias.name}"
                    target = sub if sub in MODULES else base
                    yield Import(module, target, (alias.name,), where, child.lineno)
            yield from visit(child, inner)

    return visit(tree, "")


ALL_IMPORTS = [imp for module in MODULES for imp in _imports(module)]
INTERNAL = [imp for imp in ALL_IMPORTS if imp.target.split(".")[0] == "apfnav"]


def _known(target: str) -> str:
    """The module an import runs: ``target`` or the package it names a member of."""
    while target not in MODULES and "." in target:
        target = target.rsplit(".", 1)[0]
    return target


def layer(module: str) -> int | None:
    """The layer of ``module`` (None for the package surface)."""
    if module in SURFACE:
        return None
    first = module.split(".")[1]
    assert first in LAYERS, (f"{module}: not in any layer; add {first!r} to LAYERS in "
                             f"{Path(__file__).name}")
    return LAYERS[first]


def test_every_module_has_a_layer():
    for module in MODULES:
        layer(module)


def test_the_scan_sees_function_level_and_relative_imports():
    assert ("apfnav.sim.simulate", "SimResult.plot", "apfnav.plots.paths") in {
        (i.module, i.where, i.target) for i in INTERNAL
    }
    assert _resolve("apfnav.sim.simulate", 1, "metrics") == "apfnav.sim.metrics"
    assert _resolve("apfnav.sim", 2, "errors") == "apfnav.errors"


def upward_imports() -> list[Import]:
    out = []
    for imp in INTERNAL:
        src = layer(imp.module)
        target = _known(imp.target)
        if src is None:  # the package surface
            continue
        if target == "apfnav":  # the root package: only its version
            if imp.names and imp.names != ("__version__",):
                out.append(imp)
            continue
        dst = layer(target)
        if dst is not None and dst > src and (imp.module, imp.where, target) not in ALLOWED_UPWARD:
            out.append(imp)
    return out


def test_no_module_imports_a_higher_layer():
    bad = upward_imports()
    assert not bad, "imports of a higher layer:\n" + "\n".join(map(str, bad))


def test_the_allowed_upward_reach_is_still_there():
    """The allowlist names a real import (rename it here when the method moves)."""
    seen = {(i.module, i.where, _known(i.target)) for i in INTERNAL}
    assert seen >= ALLOWED_UPWARD


def import_graph() -> dict[str, set[str]]:
    """module → the apfnav modules its imports run (at any level, lazily or not).

    Importing ``a.b.c`` also runs the packages ``a`` and ``a.b``: an import also reaches
    the packages of its target that do not contain the importing module. The allowed
    upward reach is left out: it runs inside a method, after every module is loaded.
    """
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for imp in INTERNAL:
        target = _known(imp.target)
        if (imp.module, imp.where, target) in ALLOWED_UPWARD:
            continue
        parts = target.split(".")
        for k in range(2, len(parts) + 1):  # not the root: the surface is not a layer
            reached = ".".join(parts[:k])
            if reached != imp.module and not imp.module.startswith(reached + "."):
                graph[imp.module].add(reached)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def dfs(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := dfs(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (found := dfs(start)):
            return found
    return None


def test_find_cycle_reports_the_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_the_module_import_graph_has_no_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_no_private_name_is_imported_from_another_module():
    bad = [imp for imp in INTERNAL
           if any(n.startswith("_") and not n.startswith("__") for n in imp.names)
           and _known(imp.target) != imp.module]
    assert not bad, "private names imported across modules:\n" + "\n".join(map(str, bad))


@pytest.mark.parametrize("module", [m for m in MODULES if m.split(".")[1:2] == ["control"]])
def test_the_controller_core_imports_no_heavy_dependency_at_module_level(module):
    bad = [imp for imp in ALL_IMPORTS if imp.module == module and not imp.where
           and imp.target.split(".")[0] in NOT_IN_CONTROL]
    assert not bad, "\n".join(map(str, bad))
