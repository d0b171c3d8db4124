"""Emit the kernels of :mod:`derive.kernels` as a NumPy module and as C, plus a manifest.

CSE runs once per kernel over all of its outputs; every backend prints that
same CSE'd form.  Templates only lay out what is decided here.  Output is
deterministic, and ``generated/`` is replaced file by file from a complete
temporary copy, so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter

from .kernels import KernelSpec, all_kernels

ROOT = Path(__file__).resolve().parent.parent
TEMPLATES = ROOT / "templates"
DERIVE = ROOT / "derive"

# (template, output file) for every generated file
FILES = (
    ("numpy/__init__.py.jinja", "__init__.py"),
    ("numpy/slungload_kernels.py.jinja", "slungload_kernels.py"),
    ("c/slungload_kernels.h.jinja", "slungload_kernels.h"),
    ("c/slungload_kernels.c.jinja", "slungload_kernels.c"),
)


# ---------------------------------------------------------------------------
# Printers: integer and half-integer powers become multiplications and sqrt
# ---------------------------------------------------------------------------
def _pow_parts(printer, expr):
    """Print ``b**e`` for small integer and half-integer ``e`` without pow(); None otherwise."""
    base, exp = expr.base, expr.exp
    if not exp.is_Rational:
        return None
    num, den = int(exp.p), int(exp.q)
    if den not in (1, 2) or abs(num) > 8:
        return None
    b = printer.parenthesize(base, 1000)  # always parenthesise the base
    k, half = (abs(num), False) if den == 1 else (abs(num) // 2, True)
    factors = [b] * k + ([printer._sqrt(printer._print(base))] if half else [])
    body = "*".join(factors)
    if num > 0:
        return body if len(factors) == 1 else f"({body})"
    return f"{printer._one}/({body})"


class CPrinter(C99CodePrinter):
    _one = "1.0"

    def __init__(self):
        super().__init__({"math_macros": {}})

    def _sqrt(self, s):
        return f"sqrt({s})"

    def _print_Pow(self, expr):
        out = _pow_parts(self, expr)
        return out if out is not None else super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pi(self, expr):
        return "SLUNGLOAD_PI"


class NumpyPrinter(NumPyPrinter):
    _one = "1.0"

    def __init__(self):
        super().__init__({"fully_qualified_modules": False, "inline": True})

    def _sqrt(self, s):
        return f"sqrt({s})"

    def _print_Pow(self, expr, rational=False):
        out = _pow_parts(self, expr)
        return out if out is not None else super()._print_Pow(expr, rational=rational)

    def _print_Rational(self, expr):
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Pi(self, expr):
        return "pi"


# ---------------------------------------------------------------------------
# CSE and the printed form handed to the templates
# ---------------------------------------------------------------------------
@dataclass
class Printed:
    """One kernel, CSE'd and printed for one backend."""

    spec: KernelSpec
    inputs: list  # [(arg, [(index, symbol name) used])]
    temps: list  # [(name, code)]
    outputs: list  # [(output, [code per flattened entry])]
    ops: int


def _topological(assignments):
    """Order (symbol, expr) assignments so each comes after those it uses; stable otherwise."""
    pending = list(assignments)
    defined = {sym for sym, _ in pending}
    done, out = set(), []
    while pending:
        for i, (sym, rhs) in enumerate(pending):
            if not ((rhs.free_symbols & defined) - done):
                out.append(pending.pop(i))
                done.add(sym)
                break
        else:
            raise ValueError("cyclic intermediates")
    return out


def _inline_negations(temps, reduced):
    """Put back temporaries that only negate a symbol (``_tmp4 = -v_x``): ``v1_x + _tmp4`` is then
    printed ``v1_x - v_x``, one operation instead of two."""
    subs, kept = {}, []
    for sym, rhs in temps:
        rhs = rhs.xreplace(subs)
        if rhs.is_Mul and len(rhs.args) == 2 and rhs.args[0] == -1 and rhs.args[1].is_Symbol:
            subs[sym] = rhs
        else:
            kept.append((sym, rhs))
    return kept, [e.xreplace(subs) for e in reduced]


def _renumber(temps, reduced):
    """Number the CSE temporaries _tmp0, _tmp1, … in the order they are computed (their rates d_tmpK alike)."""
    names = iter(sp.numbered_symbols("_tmp"))
    subs = {sym: next(names) for sym, _ in temps if sym.name.startswith("_tmp")}
    for sym, _ in temps:
        base = sp.Symbol(sym.name[1:], real=True) if sym.name.startswith("d_tmp") else None
        if base is not None:
            match = next((new for old, new in subs.items() if old.name == base.name), None)
            if match is not None:
                subs[sym] = sp.Symbol("d" + match.name, real=True)
    return [(subs.get(s, s), rhs.xreplace(subs)) for s, rhs in temps], [e.xreplace(subs) for e in reduced]


def _tangent_cse(spec: KernelSpec, primal: KernelSpec, primal_cse):
    """Forward-mode differentiation over the primal kernel's CSE'd expression graph.

    Every intermediate ``t = f(a, b, …)`` gets a rate ``dt = ∂f/∂a da + ∂f/∂b db + …`` right after it,
    seeded by the rate inputs of ``spec.tangent_map``; outputs are the primal outputs and their rates.
    A second CSE pass shares the local derivatives.  Nothing is differentiated twice.
    """
    temps, reduced, _ = primal_cse
    by_name = {a.name: a for a in spec.inputs}
    rate = {}
    for primal_name, rate_name in spec.tangent_map:
        rate.update(dict(zip(by_name[primal_name].symbols, by_name[rate_name].symbols)))

    def d(expr):
        return sp.Add(*[sp.diff(expr, s) * rate[s] for s in sorted(expr.free_symbols & rate.keys(), key=str)])

    out_temps = []
    for sym, rhs in temps:
        out_temps.append((sym, rhs))
        drhs = d(rhs)
        if drhs != 0:
            dsym = sp.Symbol("d" + sym.name, real=True)
            out_temps.append((dsym, drhs))
            rate[sym] = dsym
    outs = list(reduced) + [d(e) for e in reduced]
    # share subexpressions of the local derivatives (the primal part is CSE'd already)
    tangent_rhs = [rhs for sym, rhs in out_temps if sym.name.startswith("d")]
    new_temps, new_exprs = sp.cse(tangent_rhs + outs, symbols=sp.numbered_symbols("_tmpd"), order="canonical")
    k = 0
    rebuilt = []
    for sym, rhs in out_temps:
        if sym.name.startswith("d"):
            rebuilt.append((sym, new_exprs[k]))
            k += 1
        else:
            rebuilt.append((sym, rhs))
    temps_all = _topological(rebuilt + list(new_temps))
    return temps_all, new_exprs[k:]


def _cse(spec: KernelSpec, specs: dict | None = None, done: dict | None = None):
    """CSE over all outputs of a kernel at once; the named intermediates it uses go first.

    Forward-mode kernels (``spec.tangent_of``) differentiate their primal's CSE'd form instead.
    """
    if spec.tangent_of:
        primal = specs[spec.tangent_of]
        temps, reduced = _tangent_cse(spec, primal, done[primal.name])
        defs = []  # the primal's definitions are already in its temps
        temps, reduced = _renumber(*_inline_negations(temps, reduced))
        ops = sum(sp.count_ops(rhs) for _, rhs in temps) + sum(sp.count_ops(e) for e in reduced)
        return temps, reduced, int(ops)
    named = list(spec.intermediates)
    exprs = [e for _, e in named] + [e for out in spec.outputs for e in out.exprs]
    temps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_tmp"), order="canonical", optimizations=spec.cse)
    temps = _topological(list(temps) + [(sym, reduced[i]) for i, (sym, _) in enumerate(named)])
    reduced = reduced[len(named):]
    temps, reduced = _renumber(*_inline_negations(temps, reduced))
    used = set().union(*(e.free_symbols for e in reduced), *(rhs.free_symbols for _, rhs in temps))
    defs = []
    for sym, value in reversed(spec.definitions):  # keep a definition if anything later needs it
        if sym in used:
            defs.append((sym, value))
            used |= value.free_symbols
    temps = defs[::-1] + list(temps)
    ops = sum(sp.count_ops(rhs) for _, rhs in temps) + sum(sp.count_ops(e) for e in reduced)
    return temps, reduced, int(ops)


def _print(spec: KernelSpec, cse, printer) -> Printed:
    temps, reduced, ops = cse
    used = set().union(*(e.free_symbols for e in reduced), *(rhs.free_symbols for _, rhs in temps))
    inputs = [(arg, [(i, s.name) for i, s in enumerate(arg.symbols) if s in used]) for arg in spec.inputs]
    ptemps = [(t.name, printer.doprint(rhs)) for t, rhs in temps]
    outs, k = [], 0
    for out in spec.outputs:
        outs.append((out, [printer.doprint(e) for e in reduced[k : k + out.size]]))
        k += out.size
    return Printed(spec, inputs, ptemps, outs, ops)


def source_hash() -> str:
    """SHA-256 over derive/*.py and templates/**, the sources of generated/."""
    h = hashlib.sha256()
    files = sorted(DERIVE.glob("*.py")) + sorted(p for p in TEMPLATES.rglob("*") if p.is_file())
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
        done[s.name] = ([], [], 0) if s.composite else _cse(s, by_name, done)
    cses = [done[s.name] for s in specs]
    cprinter, nprinter = CPrinter(), NumpyPrinter()
    c_kernels = [_print(s, c, cprinter) for s, c in zip(specs, cses)]
    np_kernels = [_print(s, c, nprinter) for s, c in zip(specs, cses)]
    env = _environment()
    files = {}
    for template, name in FILES:
        kernels = np_kernels if template.startswith("numpy/") else c_kernels
        text = env.get_template(template).render(kernels=kernels, template=template, file_name=name)
        if template.startswith("c/"):
            text = text.replace("§", "sec. ").encode("ascii", "replace").decode("ascii")
        files[name] = text
    files["manifest.json"] = json.dumps(manifest(specs, cses), indent=1, sort_keys=False) + "\n"
    return files


def manifest(specs, cses) -> dict:
    """Kernel names, layouts and op counts, with the hash of the sources they came from."""
    kernels = []
    for spec, (_, _, ops) in zip(specs, cses):
        kernels.append(
            {
                "name": spec.name,
                "summary": spec.summary,
                "equation": spec.equation,
                "composite": spec.composite,
                "uses": list(spec.uses),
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
        "kernels": kernels,
    }


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two directories (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0


def write(out_dir: Path, files: dict[str, str]) -> list[str]:
    """Replace ``out_dir`` by exactly ``files``, all at once.

    Everything is written (and flushed) into a sibling temporary folder, which is then
    swapped with ``out_dir`` in one atomic rename: a run killed at any point leaves
    ``out_dir`` either as it was or complete.  (Where the atomic swap is unsupported, files
    are moved in one by one: each is complete, the set may mix old and new until rerun.)
    Returns the names that changed.
    """
    out_dir = Path(out_dir)
    old = {p.name: p.read_text(encoding="utf-8") for p in out_dir.iterdir() if p.is_file()} if out_dir.is_dir() else {}
    changed = sorted({n for n, t in files.items() if old.get(n) != t} | (set(old) - set(files)))
    if out_dir.is_dir() and not changed:
        return []
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.new-{os.getpid()}-", dir=out_dir.parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        for name, text in files.items():
            with open(tmp / name, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        if not out_dir.exists():
            os.replace(tmp, out_dir)
        elif not _exchange(tmp, out_dir):
            for name in files:
                os.replace(tmp / name, out_dir / name)
            for name in set(old) - set(files):
                (out_dir / name).unlink()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # after a swap: the old content
    return changed


def _remove_stale(out_dir: Path) -> None:
    """Remove ``.NAME.new-PID-*`` folders that a killed run left beside ``out_dir`` (PID no longer alive;
    an older run's folder without a PID is stale too)."""
    for stale in out_dir.parent.glob(f".{out_dir.name}.new-*"):
        pid = stale.name[len(f".{out_dir.name}.new-"):].split("-")[0]
        if not (pid.isdigit() and _pid_alive(int(pid))):
            shutil.rmtree(stale, ignore_errors=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
