"""The defaults of the runtime's parameters and gains, for the header's initializers.

``slungload_codegen/params.py`` is the one place the paper's values live (the ``Params`` and
``Gains`` dataclasses).  The emitter reads their defaults from that file's syntax tree, not by
importing the runtime (which reads ``generated/``, the folder being written): each default is an
expression of numbers and ``math`` only, evaluated here.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

PARAMS_FILE = Path(__file__).resolve().parent.parent / "slungload_codegen" / "params.py"

__all__ = ["PARAMS_FILE", "defaults"]


def defaults(class_name: str, names: list[str]) -> list[float]:
    """The defaults of ``class_name``'s fields ``names`` in that order (a ValueError names a field
    without one, or a default that is not an expression of numbers and ``math``)."""
    tree = ast.parse(PARAMS_FILE.read_text(encoding="utf-8"))
    body = next((n.body for n in tree.body if isinstance(n, ast.ClassDef) and n.name == class_name), None)
    if body is None:
        raise ValueError(f"{PARAMS_FILE} has no class {class_name}")
    values = {}
    for node in body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            values[node.target.id] = node.value
    out = []
    for name in names:
        if name not in values:
            raise ValueError(f"{class_name}.{name} has no default in {PARAMS_FILE}")
        expr = ast.Expression(values[name])
        used = {n.id for n in ast.walk(expr) if isinstance(n, ast.Name)}
        if used - {"math"}:
            raise ValueError(f"the default of {class_name}.{name} uses {sorted(used - {'math'})}: only numbers "
                             "and math are read")
        out.append(float(eval(compile(expr, str(PARAMS_FILE), "eval"), {"__builtins__": {}, "math": math})))
    return out
