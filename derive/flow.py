"""Derivatives along the flow (SPEC §3), for any function of the kinematic state.

One operator, :func:`lie`, differentiates an expression along a vector field; :func:`lie_forward` is
the same derivative in forward mode, node by node over the expression's CSE'd graph, which keeps
the chain rule's shared factors shared (the controller's nested rates, SPEC §7).
:func:`flow_derivatives` applies it twice along ``Z`` to get ``f⁽¹⁾`` and the
input-affine ``f⁽²⁾ = A_f + B_f u``; :func:`unit_vector_flow` turns the
derivatives of a vector ``f`` into those of its direction ``n_f``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .model import Model
from .symbols import PARAMS, skew

__all__ = ["lie", "lie_forward", "FlowDerivatives", "UnitVectorFlow", "flow_derivatives", "cable_flow_derivatives",
           "unit_vector_flow", "norm"]


def lie(expr, coords: sp.Matrix, rates: sp.Matrix) -> sp.Matrix:
    """Time derivative of ``expr(coords)`` along ``d coords/dt = rates``: ``D expr · rates``."""
    expr = sp.Matrix([expr]) if not isinstance(expr, sp.MatrixBase) else expr
    return expr.jacobian(coords) * rates


def lie_forward(expr, coords: sp.Matrix, rates: sp.Matrix) -> sp.Matrix:
    """:func:`lie` in forward mode: ``expr`` is CSE'd, and every intermediate ``t = f(a, b, …)`` gets
    its rate ``ṫ = ∂f/∂a ȧ + ∂f/∂b ḃ + …`` from those before it, seeded by ``rates``.

    The same derivative as ``D expr · rates`` (tests/test_derive.py checks it against :func:`lie`),
    but its form follows the expression's own graph: differentiating an expanded second derivative
    (U⁽²⁾ of SPEC §7) repeats the chain rule's factors, which CSE cannot always find again.
    """
    expr = sp.Matrix([expr]) if not isinstance(expr, sp.MatrixBase) else expr
    temps, reduced = sp.cse(list(expr), symbols=sp.numbered_symbols("lf", cls=sp.Dummy), order="canonical")
    rate = dict(zip(coords, rates))

    def d(e):
        return sp.Add(*[sp.diff(e, s) * rate[s] for s in sorted(e.free_symbols & rate.keys(), key=sp.default_sort_key)])

    value, dvalue = {}, {}  # each temporary, and its rate, in the coordinates
    for sym, rhs in temps:
        dsym = sp.Dummy("d" + sym.name)
        dvalue[dsym] = d(rhs).xreplace(dvalue).xreplace(value)
        value[sym] = rhs.xreplace(value)
        rate[sym] = dsym
    out = [d(e).xreplace(dvalue).xreplace(value) for e in reduced]
    return sp.Matrix(expr.rows, expr.cols, out)


def norm(f: sp.Matrix) -> sp.Expr:
    return sp.sqrt((f.T * f)[0])


@dataclass
class FlowDerivatives:
    """``f``, ``f⁽¹⁾ = Df z_d`` and ``f⁽²⁾ = A_f + B_f u`` (SPEC §3, paper eq. 11)."""

    f: sp.Matrix
    f1: sp.Matrix
    A: sp.Matrix
    B: sp.Matrix


@dataclass
class UnitVectorFlow:
    """``n_f = f/|f|``, ``ω_f``, and ``τ_f = A_n + B_n u`` (SPEC §3, paper eqs. 12–14)."""

    n: sp.Matrix
    omega: sp.Matrix
    A: sp.Matrix
    B: sp.Matrix


def flow_derivatives(f, model: Model) -> FlowDerivatives:
    """First and second derivatives of ``f(z_k)`` along ``ż = Z(z, u)`` (SPEC §3).

    ``f⁽¹⁾ = Df z_d``, ``A_f = D_{z_k}(f⁽¹⁾) z_d + Df A_d``, ``B_f = Df B``.

    ``f`` may be written in the positions ``(p, p1, p2)``, in the model's cable-direction
    symbols ``n1, n2``, or both: the operator differentiates along the model's kinematic
    variables with their known rates, which is the chain rule.
    """
    f = sp.Matrix([f]) if not isinstance(f, sp.MatrixBase) else f
    f1 = lie(f, model.kin, model.kin_rates)
    Df1_dyn = f1.jacobian(model.dyn)  # = Df · ∂(kin rates)/∂z_d, the part that meets the accelerations
    A = lie(f1, model.kin, model.kin_rates) + Df1_dyn * model.dyn_A
    B = Df1_dyn * model.dyn_B
    return FlowDerivatives(f, f1, A, B)


def cable_flow_derivatives(f, model: Model) -> FlowDerivatives:
    """``f(n1, n2)`` and its derivatives with the cable accelerations ``n̈_i`` kept as symbols.

    ``f⁽¹⁾ = Df ṅ``, ``f⁽²⁾ = D(f⁽¹⁾)·(ṅ, n̈)``, with ``n̈ = (model.ndd1, model.ndd2)``: returned
    as ``A`` (``B`` is an empty 0-column matrix).  The input transformation (SPEC §5) solves
    for ``n̈`` instead of ``u``; :func:`flow_derivatives` is this with ``n̈ = (a_i − a)/l_i``.
    """
    f = sp.Matrix([f]) if not isinstance(f, sp.MatrixBase) else f
    if f.free_symbols - set(model.n1) - set(model.n2) - set(PARAMS.symbols):
        raise ValueError("cable_flow_derivatives: f must depend on the cable directions n1, n2 only")
    n = sp.Matrix.vstack(model.n1, model.n2)
    nd = sp.Matrix.vstack(model.nd1, model.nd2)
    ndd = sp.Matrix.vstack(model.ndd1, model.ndd2)
    f1 = lie(f, n, nd)
    f2 = lie(f1, n, nd) + f1.jacobian(nd) * ndd
    return FlowDerivatives(f, f1, f2, sp.zeros(f.rows, 0))


def unit_vector_flow(F: FlowDerivatives) -> UnitVectorFlow:
    """Direction of a vector ``f ≠ 0`` and its angular velocity and acceleration (SPEC §3).

    ``ω_f = S(n_f) f⁽¹⁾/|f|``,
    ``A_n = S(n_f)(A_f/|f| − 2(n_fᵀ f⁽¹⁾) f⁽¹⁾/|f|²)``, ``B_n = S(n_f) B_f/|f|``.
    """
    r = norm(F.f)
    n = F.f / r
    Sn = skew(n)
    radial = (n.T * F.f1)[0]
    omega = Sn * F.f1 / r
    A = Sn * (F.A / r - 2 * radial * F.f1 / r**2)
    B = Sn * F.B / r
    return UnitVectorFlow(n, omega, A, B)
