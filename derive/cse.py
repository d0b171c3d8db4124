"""Common-subexpression elimination of a kernel, once for every backend, and its printed form.

CSE runs once per kernel over all of its outputs; forward-mode kernels differentiate their
primal's CSE'd graph (:func:`_tangent_cse`).  :func:`printed` hands a template the result in one
printer's syntax.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .kernels import KernelSpec

__all__ = ["Printed", "kernel_cse", "printed"]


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
    wanted, k = [], 0
    for out in primal.outputs:
        if not spec.tangent_outputs or out.name in spec.tangent_outputs:
            wanted += reduced[k:k + out.size]
        k += out.size
    outs = list(reduced) + [d(e) for e in wanted]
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


def kernel_cse(spec: KernelSpec, specs: dict | None = None, done: dict | None = None):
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


def printed(spec: KernelSpec, cse, printer) -> Printed:
    temps, reduced, ops = cse
    used = set().union(*(e.free_symbols for e in reduced), *(rhs.free_symbols for _, rhs in temps))
    inputs = [(arg, [(i, s.name) for i, s in enumerate(arg.symbols) if s in used]) for arg in spec.inputs]
    ptemps = [(t.name, printer.doprint(rhs)) for t, rhs in temps]
    outs, k = [], 0
    for out in spec.outputs:
        outs.append((out, [printer.doprint(e) for e in reduced[k : k + out.size]]))
        k += out.size
    return Printed(spec, inputs, ptemps, outs, ops)


