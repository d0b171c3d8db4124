"""The package's import graph, read from the source (every import, function-local ones included).

:func:`graph` maps each module to the package modules it imports; :func:`cycles` lists its
strongly connected components of more than one module (and self-imports); :func:`private_imports`
lists every private name (``_x``) one module takes from another; :func:`layers` orders the modules
so that each imports only modules of lower layers.  ``tests/test_architecture.py`` holds the
package to no cycle and no private import, and shows that a planted cycle is found.
"""

from __future__ import annotations

import ast
from pathlib import Path


def module_names(root: Path, package: str) -> dict[str, Path]:
    """Every module of the package under ``root`` (the folder of ``package``), by dotted name."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = [package, *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute name of a relative import ``from .{level} name import ...`` in ``module``."""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def imports(root: Path, package: str) -> dict[str, list[tuple[str, str | None, int]]]:
    """``module -> [(imported module, imported name or None, line)]`` for imports of the package."""
    mods = module_names(root, package)
    out = {}
    for mod, path in mods.items():
        tree = ast.parse(path.read_text(), str(path))
        is_package = path.name == "__init__.py"
        found = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name == package or alias.name.startswith(package + "."):
                        found.append((alias.name, None, node.lineno))
            elif isinstance(node, ast.ImportFrom):
                target = (_resolve(mod, is_package, node.level, node.module) if node.level else node.module or "")
                if not (target == package or target.startswith(package + ".")):
                    continue
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    if sub in mods:  # `from . import clib`: the module itself
                        found.append((sub, None, node.lineno))
                    else:
                        found.append((target, alias.name, node.lineno))
        out[mod] = found
    return out


def graph(root: Path, package: str) -> dict[str, set[str]]:
    """``module -> modules of the package it imports``.  Importing ``a.b.c`` also runs the
    packages ``a`` and ``a.b`` (their ``__init__``), so those count as imported too, except where
    the importer is inside that package itself (its own ``__init__`` has already run)."""
    mods = module_names(root, package)
    out = {}
    for mod, found in imports(root, package).items():
        edges = set()
        for target, _, _ in found:
            parts = target.split(".")
            for i in range(1, len(parts) + 1):
                name = ".".join(parts[:i])
                if name in mods and name != mod and not mod.startswith(name + "."):
                    edges.add(name)
        out[mod] = edges
    return out


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles: Tarjan's strongly connected components of two or more modules."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def private_imports(root: Path, package: str) -> list[str]:
    """``"module:line imports target.name"`` for every private name taken from another module."""
    mods = module_names(root, package)
    out = []
    for mod, found in imports(root, package).items():
        for target, name, line in found:
            leaf = name if name is not None else target.rsplit(".", 1)[-1]
            if leaf.startswith("_") and not leaf.startswith("__") and target != mod and (name or target in mods):
                out.append(f"{mod}:{line} imports {target}{'.' + name if name else ''}")
    return out


def layers(g: dict[str, set[str]]) -> list[list[str]]:
    """The modules by layer: layer 0 imports nothing of the package, layer n only layers < n."""
    depth: dict[str, int] = {}

    def d(v, seen=()):
        if v not in depth:
            depth[v] = 1 + max((d(w, seen + (v,)) for w in g.get(v, ()) if w not in seen), default=-1)
        return depth[v]

    for v in g:
        d(v)
    out = [[] for _ in range(max(depth.values(), default=-1) + 1)]
    for v, k in sorted(depth.items()):
        out[k].append(v)
    return out
