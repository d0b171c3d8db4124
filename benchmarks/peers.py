"""The same math in the peers' tools, for side-by-side measurements in ``make bench``.

* CasADi (optional ``bench`` extra): our derived SymPy expressions, expanded back to
  the inputs (no named intermediates, no structure), are rebuilt as CasADi SX graphs,
  made into ``casadi.Function`` with ``cse=True``, and emitted with CasADi's own
  C code generator.  ū is our closed form (``input_transform_closed_form``) and u_cl
  composes it with g and ν_cl, as our C does.
* Plain SymPy: ``sympy.cse`` + ``sympy.ccode`` of the same expanded expressions.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import sympy as sp

from derive.kernels import all_kernels

PEER_KERNELS = ("vector_field", "R_affine", "input_transform", "closed_loop_input")


def have_casadi() -> bool:
    try:
        import casadi  # noqa: F401
    except ImportError:
        return False
    return True


@cache
def specs():
    return {k.name: k for k in all_kernels()}


def _sx_modules():
    import casadi as ca

    return [{"sqrt": ca.sqrt, "acos": ca.acos, "atan2": ca.atan2, "sin": ca.sin, "cos": ca.cos, "pi": np.pi}, "math"]


def _sx_outputs(name, args):
    """CasADi SX outputs of one of our expression kernels, from our expanded SymPy expressions."""
    import casadi as ca

    spec = specs()[name]
    syms = [s for a in spec.inputs for s in a.symbols]
    f = sp.lambdify(syms, spec.expanded_outputs(), modules=_sx_modules())
    flat = [args[a.name][j] for a in spec.inputs for j in range(a.size)]
    values = f(*flat)
    outs, k = [], 0
    for o in spec.outputs:
        vals = values[k : k + o.size]
        k += o.size
        if len(o.shape) == 2:  # row-major in ours; reshape for CasADi
            outs.append(ca.reshape(ca.vertcat(*vals), o.shape[1], o.shape[0]).T)
        else:
            outs.append(ca.vertcat(*vals))
    return outs


def casadi_functions() -> dict:
    """{kernel name: (casadi.Function, input names)} for the kernels of :data:`PEER_KERNELS`."""
    import casadi as ca

    sizes = {a.name: a.size for s in specs().values() for a in s.inputs if a.name != "jets"}
    sizes["jets"] = 15
    sym = {a: ca.SX.sym(a, sizes[a]) for a in ("z", "u", "nu", "P", "jets", "gains")}
    opts = {"cse": True}
    out = {}
    zdot = _sx_outputs("vector_field", sym)[0]
    out["vector_field"] = (ca.Function("cas_vector_field", [sym["z"], sym["u"], sym["P"]], [zdot], opts), ("z", "u", "P"))
    A_R, B_R = _sx_outputs("R_affine", sym)
    out["R_affine"] = (ca.Function("cas_R_affine", [sym["z"], sym["P"]], [A_R, B_R], opts), ("z", "P"))

    def ubar(nu):
        return _sx_outputs("input_transform_closed_form", dict(sym, nu=nu))[0]

    out["input_transform"] = (
        ca.Function("cas_input_transform", [sym["z"], sym["nu"], sym["P"]], [ubar(sym["nu"])], opts),
        ("z", "nu", "P"),
    )
    x = _sx_outputs("state_transform", sym)[0]
    nu = _sx_outputs("nu_cl", dict(sym, x=x))[0]
    out["closed_loop_input"] = (
        ca.Function("cas_closed_loop_input", [sym["z"], sym["jets"], sym["P"], sym["gains"]], [ubar(nu)], opts),
        ("z", "jets", "P", "gains"),
    )
    return out


def compiled_map(f, n: int, tmp):
    """``f.map(n)`` as CasADi users compile it: its generated C built into a shared library with the
    flags of ours (slungload_codegen/kernels/build.py) and loaded back with ``casadi.external``."""
    import subprocess
    from pathlib import Path

    import casadi as ca

    from slungload_codegen.kernels.build import CFLAGS

    name = f"{f.name()}_map"
    fm = f.map(name, "serial", n, [], [])
    src, lib = Path(tmp) / f"{name}.c", Path(tmp) / f"{name}.so"
    cg = ca.CodeGenerator(f"{name}.c", {"casadi_real": "double", "casadi_int": "long long"})
    cg.add(fm)
    cg.generate(str(tmp) + "/")
    subprocess.run(["cc", *CFLAGS, "-o", str(lib), str(src), "-lm"], check=True, capture_output=True)
    return ca.external(name, str(lib))


def casadi_ops(f) -> int:
    """Arithmetic operations of a CasADi SX Function: its instructions less inputs, outputs and constants."""
    import casadi as ca

    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)


def plain_sympy_ops(name) -> int:
    """Operations of ``sympy.cse`` (default settings) over the expanded expressions of a kernel."""
    exprs = specs()[name].expanded_outputs()
    temps, reduced = sp.cse(exprs)
    return int(sum(sp.count_ops(r) for _, r in temps) + sum(sp.count_ops(e) for e in reduced))
