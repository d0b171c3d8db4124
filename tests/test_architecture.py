"""The runtime's shape: no import cycle, no private name taken from another module, layers that
only import downwards, modules of at most 350 lines, and one place that reads a controller."""

from __future__ import annotations

import ast
from pathlib import Path

import import_graph as ig
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "slungload_codegen"
MAX_LINES = 350

# the layers of docs/ARCHITECTURE.md, lowest first: a module imports from its own layer or lower ones
LAYERS = [
    ("foundation", ["version", "errors", "arrays", "artifacts", "layout", "params", "process", "strict_json"]),
    ("kernels", ["kernels"]),
    ("sim", ["sim"]),
    ("studies", ["studies"]),
    ("outputs", ["outputs"]),
    ("interop", ["interop"]),
    ("cli", ["cli", ""]),  # the command line and the package's own __init__ (the public API)
]


def _layer(module: str) -> int:
    rest = module[len("slungload_codegen"):].lstrip(".")
    head = rest.split(".")[0]
    for i, (_, names) in enumerate(LAYERS):
        if head in names:
            return i
    raise AssertionError(f"{module} is in no layer of LAYERS: add it to docs/ARCHITECTURE.md and here")


GRAPH = ig.graph(PKG, "slungload_codegen")


def test_the_package_has_no_import_cycle():
    assert ig.cycles(GRAPH) == []


def test_no_module_imports_a_private_name_of_another():
    assert ig.private_imports(PKG, "slungload_codegen") == []


# the two upward imports, each function-local, into outputs that never import them back: a result
# draws itself (res.plot(), as python-control's TimeResponseData.plot does) and a sweep draws its maps
UPWARD = {"slungload_codegen.sim.results": "slungload_codegen.outputs", "slungload_codegen.studies.sweeps":
          "slungload_codegen.outputs"}


def test_modules_import_only_their_own_or_lower_layers():
    up = sorted((a, b) for a, targets in GRAPH.items() for b in targets
                if _layer(b) > _layer(a) and not (a in UPWARD and b.startswith(UPWARD[a])))
    assert up == []


def test_every_module_stays_within_its_size():
    """The runtime and the derivation: a module over 350 lines is two modules."""
    files = [*PKG.rglob("*.py"), *(ROOT / "derive").glob("*.py")]
    big = {str(p.relative_to(ROOT)): n for p in files if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert big == {}


def test_only_the_controller_module_reads_a_controller_by_name():
    """hasattr/getattr on a controller happen in describe() only: everything else reads ControllerSpec."""
    found = []
    for path in PKG.rglob("*.py"):
        if path.name == "control.py" and path.parent.name == "sim":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("hasattr", "getattr")
                    and node.args and isinstance(node.args[0], ast.Name) and node.args[0].id in ("ctrl", "controller")):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == []


@pytest.fixture
def planted(tmp_path):
    """A package whose modules a -> b -> c -> a import each other, c inside a function, and d takes
    c's private helper."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .c import helper\n")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .sub.c import helper\n")
    (pkg / "sub" / "c.py").write_text("def helper():\n    from ..a import b\n    return b\n\ndef _private():\n    pass\n")
    (pkg / "d.py").write_text("from .sub.c import _private\n")
    return pkg


def test_a_planted_cycle_and_a_private_import_are_found(planted):
    g = ig.graph(planted, "pkg")
    assert g["pkg.b"] == {"pkg.sub", "pkg.sub.c"} and "pkg.a" in g["pkg.sub.c"]
    assert ig.cycles(g) == [["pkg.a", "pkg.b", "pkg.sub", "pkg.sub.c"]]
    assert ig.private_imports(planted, "pkg") == ["pkg.d:1 imports pkg.sub.c._private"]


def test_the_layers_of_a_graph_without_cycles():
    g = {"a": set(), "b": {"a"}, "c": {"a", "b"}, "d": set()}
    assert ig.layers(g) == [["a", "d"], ["b"], ["c"]]
