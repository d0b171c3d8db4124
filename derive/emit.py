"""Emit the kernels of :mod:`derive.kernels` as a NumPy module and as C, plus a manifest.

One pipeline: :func:`derive.cse.kernel_cse` once per kernel, :mod:`derive.printing` prints that
CSE'd form for each backend, the templates lay it out, and the hand-written runtime
(``runtime/c/*.c``, ``runtime/numpy/*.py``) is copied in verbatim with a banner naming its file.
The layout constants come from :mod:`derive.layout`.  Output is deterministic; :mod:`derive.files`
replaces ``generated/`` all at once.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import jinja2

from . import layout
from .cse import kernel_cse, printed
from .files import write  # noqa: F401  (python -m derive writes through emit)
from .kernels import all_kernels
from .printing import CPrinter, LaneCPrinter, NumpyPrinter

ROOT = Path(__file__).resolve().parent.parent
TEMPLATES = ROOT / "templates"
DERIVE = ROOT / "derive"
RUNTIME = ROOT / "runtime"

# the hand-written C, in the order it is copied into slungload_runtime.c (each file compiles on
# its own against the generated header), and the header part copied into slungload_kernels.h
RUNTIME_C = ("c/linalg.c", "c/domain.c", "c/composites.c", "c/stepper.c", "c/hybrid.c")
RUNTIME_C_FIRST = ("c/lanes.c",)  # before the kernels of every part: the helpers their lanes call
# the kernels' C is split into this many translation units of about equal size, compiled side by
# side (slungload_codegen/kernels/build.py): one 950 KB file took 14 s on one core
C_PARTS = 4
RUNTIME_H = "c/slungload_runtime.h"
RUNTIME_NUMPY = "numpy/slungload_runtime.py"
RUNTIME_CASADI = "casadi/slungload_runtime.py"
PREAMBLE_END = "# --- end of the standalone preamble"


@dataclass(frozen=True)
class Source:
    """A hand-written runtime file: its path from the repository root and the text copied."""

    path: str
    text: str


def runtime_source(rel: str) -> Source:
    """``runtime/<rel>`` as copied into a generated file: C verbatim; Python from the line after
    its standalone preamble (the imports that let it be linted on its own)."""
    text = (RUNTIME / rel).read_text(encoding="utf-8")
    if rel.endswith(".py"):
        at = text.index(PREAMBLE_END)
        text = text[text.index("\n", at) + 1 :].lstrip("\n")
    return Source(f"runtime/{rel}", text)

# (template, output file) for every generated file
FILES = (
    ("numpy/__init__.py.jinja", "__init__.py"),
    ("numpy/slungload_kernels.py.jinja", "slungload_kernels.py"),
    ("c/slungload_kernels.h.jinja", "slungload_kernels.h"),
    ("casadi/slungload_casadi.py.jinja", "slungload_casadi.py"),
)


def source_hash() -> str:
    """SHA-256 over derive/*.py, templates/**, runtime/** and slungload_codegen/params.py (the defaults
    in the header), the sources of generated/."""
    h = hashlib.sha256()
    from .defaults import PARAMS_FILE  # the header's default parameters and gains come from it

    files = sorted(DERIVE.glob("*.py")) + sorted(
        p for d in (TEMPLATES, RUNTIME) for p in d.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    files.append(PARAMS_FILE)
    for f in files:
        h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def c_comment(text: str) -> str:
    """Text made safe inside a C comment: no ``*/``."""
    return text.replace("*/", "* /")


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["c_comment"] = c_comment
    return env


def render() -> dict[str, str]:
    """Derive, CSE, print and render every generated file; returns {file name: text}."""
    specs = all_kernels()
    by_name = {s.name: s for s in specs}
    done = {}
    for s in specs:  # primal kernels come before their forward-mode kernels
        done[s.name] = ([], [], 0) if s.composite else kernel_cse(s, by_name, done)
    _check_layout(by_name)
    cses = [done[s.name] for s in specs]
    cprinter, nprinter = CPrinter(), NumpyPrinter()
    c_kernels = [printed(s, c, cprinter) for s, c in zip(specs, cses)]
    np_kernels = [printed(s, c, nprinter) for s, c in zip(specs, cses)]
    # the same CSE'd forms printed over SLUNGLOAD_LANES states at once (the batches; composites have none)
    lanes = {s.name: printed(s, c, LaneCPrinter()) for s, c in zip(specs, cses) if s.has_lanes and not s.composite}
    env = _environment()
    context = {
        "defines": layout.c_defines(),
        "constants": layout.python_constants(),
        "runtime": [runtime_source(r) for r in RUNTIME_C],
        "runtime_header": runtime_source(RUNTIME_H),
        "lanes": lanes,
        "runtime_first": [runtime_source(r) for r in RUNTIME_C_FIRST],
    }
    files = {}
    python_runtime = {"numpy/": runtime_source(RUNTIME_NUMPY), "casadi/": runtime_source(RUNTIME_CASADI)}
    for template, name in FILES:
        lang = template.split("/")[0] + "/"
        kernels = c_kernels if lang == "c/" else np_kernels  # CasADi prints as NumPy does, on SX scalars
        extra = dict(context, runtime=python_runtime[lang]) if lang in python_runtime else context
        text = env.get_template(template).render(kernels=kernels, template=template, file_name=name, **extra)
        files[name] = _c_text(text) if template.startswith("c/") else text
    c_sources = _c_sources(env, c_kernels, context)
    files.update(c_sources)
    files["manifest.json"] = json.dumps(manifest(specs, cses, list(c_sources)), indent=1, sort_keys=False) + "\n"
    return files


def c_parts(kernels, n: int = C_PARTS) -> list[list]:
    """The kernels in ``n`` parts of about equal compile time (largest first, each to the lightest
    part), each part in the kernels' order.  A kernel weighs its operations, three times over with
    lanes (measured: gcc -O2 spends about twice as long on a kernel's lanes as on its one-point body);
    composites, whose bodies are in the runtime, weigh one."""
    weight = {k.spec.name: max(k.ops * (3 if k.spec.has_lanes else 1), 1) for k in kernels}
    parts = [[] for _ in range(n)]
    load = [0] * n
    for k in sorted(kernels, key=lambda k: (-weight[k.spec.name], k.spec.name)):
        i = min(range(n), key=lambda j: (load[j], j))
        parts[i].append(k.spec.name)
        load[i] += weight[k.spec.name]
    order = {k.spec.name: i for i, k in enumerate(kernels)}
    by_name = {k.spec.name: k for k in kernels}
    return [[by_name[name] for name in sorted(part, key=order.get)] for part in parts]


def _c_sources(env, c_kernels, context) -> dict[str, str]:
    """slungload_runtime.c (the hand-written C) and slungload_kernels_1.c .. _N.c (the kernels)."""
    template = "c/slungload_kernels.c.jinja"
    parts = c_parts(c_kernels)
    names = ["slungload_runtime.c"] + [f"slungload_kernels_{i + 1}.c" for i in range(len(parts))]
    out = {}
    for i, name in enumerate(names):
        if i == 0:
            what = "The hand-written runtime: the checks, the composite kernels and the steppers."
            extra = dict(context, runtime_first=[])
            kernels = []
        else:
            what = f"Kernels, part {i} of {len(parts)} (the parts take about as long to compile)."
            extra = dict(context, runtime=[])
            kernels = parts[i - 1]
        listed = ", ".join(k.spec.name for k in kernels)
        text = env.get_template(template).render(kernels=kernels, template=template, file_name=name, what=what,
                                                 sources=names, listed=listed, **extra)
        out[name] = _c_text(text)
    return out


def _c_text(text: str) -> str:
    """Generated C is ASCII: SPEC's section sign spelled out, anything else replaced."""
    return text.replace("§", "sec. ").encode("ascii", "replace").decode("ascii")


def manifest(specs, cses, c_sources: list) -> dict:
    """Kernel names, layouts and op counts, the C files, with the hash of the sources they came from."""
    kernels = []
    for spec, (_, _, ops) in zip(specs, cses):
        kernels.append(
            {
                "name": spec.name,
                "summary": spec.summary,
                "equation": spec.equation,
                "composite": spec.composite,
                "lanes": spec.has_lanes,
                "uses": list(spec.uses),
                "solve": spec.solve,
                "runtime": spec.runtime,
                "requires": spec.requires,
                "inputs": [{"name": a.name, "size": a.size, "doc": a.doc, "entries": list(a.meanings)} for a in spec.inputs],
                "outputs": [{"name": o.name, "shape": list(o.shape), "doc": o.doc} for o in spec.outputs],
                "ops": ops,
            }
        )
    return {
        "generated_by": "derive/emit.py (python -m derive); do not edit, run `make derive`",
        "source_hash": source_hash(),
        "op_count": "sympy.count_ops over the CSE'd intermediates and outputs",
        "c_sources": c_sources,
        "layout": layout.layout(),
        "constants": layout.constants(),
        "kernels": kernels,
    }


def _check_layout(by_name: dict) -> None:
    """The layout names R's rows SLUNGLOAD_R_ROWS and its row blocks R_BLOCKS (SLUNGLOAD_R_LOAD, ...): B_R must
    be R_ROWS x U_SIZE, and the blocks must tile its rows."""
    shape = next(o.shape for o in by_name["R_affine"].outputs if o.name == "B_R")
    if shape != (layout.R_ROWS, layout.INPUT.size):
        raise ValueError(f"B_R is {shape}, derive/layout.py says ({layout.R_ROWS}, {layout.INPUT.size})")
    starts = [start for _, start, _ in layout.R_BLOCKS]
    if starts != [sum(size for _, _, size in layout.R_BLOCKS[:i]) for i in range(len(starts))] or \
            sum(size for _, _, size in layout.R_BLOCKS) != layout.R_ROWS:
        raise ValueError(f"derive/layout.py's R_BLOCKS {layout.R_BLOCKS} do not tile the {layout.R_ROWS} rows of R")


