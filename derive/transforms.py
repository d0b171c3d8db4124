"""Controlled quantities, the input transformation and the state transformation (SPEC §4–6).

N, θ, ψ and their flow derivatives → R = A_R + B_R u (paper eq. 23) → ν̄ →
g (paper eq. 25) → its inverse h on the branch α > 0 (SPEC §6).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from .flow import FlowDerivatives, UnitVectorFlow, flow_derivatives, lie, unit_vector_flow
from .model import Model, model
from .symbols import (
    E3,
    NU,
    X,
    l1,
    l2,
    m,
    skew,
    w1,
    w2,
    x_psi,
    x_theta,
    x_wpsi,
    x_wtheta,
    xn,
    xp,
    xv,
    xw,
)

__all__ = ["Transforms", "transforms", "inverse_state_transform"]


def cable_yaw(d: sp.Matrix) -> sp.Expr:
    """ψ = ½ atan2(2 d_x d_y, d_x² − d_y²): heading of δ = Π(e3) d modulo π (SPEC §4)."""
    return sp.atan2(2 * d[0] * d[1], d[0] ** 2 - d[1] ** 2) / 2


@dataclass
class Transforms:
    """The quantities of SPEC §4–6 as SymPy expressions of ``(z, u, ν)``."""

    model: Model
    N: FlowDerivatives
    nN: UnitVectorFlow
    theta: FlowDerivatives
    psi: FlowDerivatives
    A_R: sp.Matrix
    B_R: sp.Matrix
    nu_bar: sp.Matrix
    g: sp.Matrix
    delta: sp.Matrix


@cache
def transforms() -> Transforms:
    """Build N, n_N, θ, ψ, R and g once per process (SPEC §4–6)."""
    M = model()
    n1, n2 = M.n1, M.n2

    # --- N = w1 n1 + w2 n2 and its direction n_N (SPEC §4) ---------------------
    N = flow_derivatives(w1 * n1 + w2 * n2, M)
    nN = unit_vector_flow(N)

    # --- cable angle θ = arccos(n1ᵀ n2) --------------------------------------
    theta = flow_derivatives(sp.acos(M.c), M)

    # --- yaw ψ of the cable plane ------------------------------------------------
    # ψ = ½ atan2(2 d_x d_y, d_x² − d_y²) equals atan2(d_y, d_x) up to a locally constant
    # multiple of π, so the two have the same derivatives; the simpler one is differentiated.
    d = n1 - n2
    heading = flow_derivatives(sp.atan2(d[1], d[0]), M)
    psi = FlowDerivatives(sp.Matrix([cable_yaw(d)]), heading.f1, heading.A, heading.B)
    delta = sp.Matrix([d[0], d[1], 0])

    # --- R(z, u) = A_R + B_R u (paper eq. 23; 8 rows, SPEC §10.3) -------------------
    A_R = sp.Matrix.vstack((M.T_A[0] * n1 + M.T_A[1] * n2) / m, nN.A, theta.A, psi.A)
    B_R = sp.Matrix.vstack((n1 * M.T_B[0, :] + n2 * M.T_B[1, :]) / m, nN.B, theta.B, psi.B)

    # --- ν̄(z, ν) = (T n_N, Π(n_N) τ, τ_θ, τ_ψ) (SPEC §5) -----------------------------
    nu = NU.symbols
    tau = sp.Matrix(nu[1:4])
    nvec = nN.n
    nu_bar = sp.Matrix.vstack(nu[0] * nvec, tau - nvec * (nvec.T * tau)[0], sp.Matrix(nu[4:6]))

    # --- g(z) = (p, v, n_N, ω_N, θ, θ⁽¹⁾, ψ, ψ⁽¹⁾) (paper eq. 25) --------------------
    p = M.zk[0:3, 0]
    v = M.zd[0:3, 0]
    assert not (N.f.free_symbols & set(M.zk)), "N must depend on z_k only through n1, n2"
    g = sp.Matrix.vstack(p, v, nvec, nN.omega, theta.f, theta.f1, psi.f, psi.f1)

    return Transforms(M, N, nN, theta, psi, A_R, B_R, nu_bar, g, delta)


def inverse_state_transform() -> tuple[sp.Matrix, dict[str, sp.Expr]]:
    """``h = g⁻¹`` on X̃, branch α > 0 (SPEC §6).

    With ĥ = (cos ψ, sin ψ, 0), ``d = n1 − n2 = α ĥ + β e3``, ``|d|² = 2(1 − cos θ)``,
    ``N = |N| n`` and the unit-length condition ``Nᵀd = (w1 − w2)|d|²/2``, (α, β) is
    where the line ``α Nᵀĥ + β N_z = κ`` meets the circle ``α² + β² = |d|²``; of the two
    points, the one with α > 0.  Velocities are the derivative of the positions along
    ``ṅ = ω × n``, ``θ̇ = ω_θ``, ``ψ̇ = ω_ψ``.

    Returns the 18 entries of ``z = h(x)`` and the intermediate expressions, for tests.
    """
    cos_t = sp.cos(x_theta)
    d2 = 4 * sp.sin(x_theta / 2) ** 2  # = 2(1 − cos θ), without cancellation at small θ
    N_norm = sp.sqrt(w1**2 + w2**2 + 2 * w1 * w2 * cos_t)
    N = N_norm * xn
    hhat = sp.Matrix([sp.cos(x_psi), sp.sin(x_psi), 0])
    a = (N.T * hhat)[0]
    b = N[2]
    q = a**2 + b**2
    kappa = (w1 - w2) * d2 / 2
    r = sp.sqrt(d2 - kappa**2 / q)
    alpha = kappa * a / q + b * r / sp.sqrt(q)
    beta = kappa * b / q - a * r / sp.sqrt(q)
    d = alpha * hhat + beta * E3
    n1 = N + w2 * d
    n2 = N - w1 * d

    coords = sp.Matrix.vstack(xn, sp.Matrix([x_theta, x_psi]))
    rates = sp.Matrix.vstack(skew(xw) * xn, sp.Matrix([x_wtheta, x_wpsi]))
    n1dot = lie(n1, coords, rates)
    n2dot = lie(n2, coords, rates)
    z = sp.Matrix.vstack(xp, xp + l1 * n1, xp + l2 * n2, xv, xv + l1 * n1dot, xv + l2 * n2dot)
    assert len(X.symbols) == 16
    return z, {"alpha": alpha, "beta": beta, "N_norm": N_norm}
