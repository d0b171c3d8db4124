"""Controlled quantities, the input transformation and the state transformation (SPEC §4–6).

N, θ, ψ and their flow derivatives → R = A_R + B_R u (paper eq. 23) → ν̄ →
ū in closed form (SPEC §5) → g (paper eq. 25) → its inverse h on the branch α > 0 (SPEC §6).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from .flow import FlowDerivatives, UnitVectorFlow, cable_flow_derivatives, flow_derivatives, lie, norm, unit_vector_flow
from .model import Model, model
from .symbols import (
    E3,
    NU,
    X,
    l1,
    l2,
    m,
    m1,
    m2,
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

__all__ = ["Transforms", "InputSolution", "CableBlocks", "cable_blocks", "transforms", "inverse_state_transform"]


def cable_yaw(d: sp.Matrix) -> sp.Expr:
    """ψ = ½ atan2(2 d_x d_y, d_x² − d_y²): heading of δ = Π(e3) d modulo π (SPEC §4)."""
    return sp.atan2(2 * d[0] * d[1], d[0] ** 2 - d[1] ** 2) / 2


@dataclass
class InputSolution:
    """ū(z, ν) in closed form (SPEC §5): ``u`` (6) in terms of the named ``intermediates``
    ``(γ1, γ2, β1, β2)``, and ``rank_margin`` (2), sin² of the angle between the rows of the
    in-plane and of the out-of-plane 2×2 block (0 where B_R loses rank)."""

    u: sp.Matrix
    rank_margin: sp.Matrix
    intermediates: tuple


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
    ubar: InputSolution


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

    return Transforms(M, N, nN, theta, psi, A_R, B_R, nu_bar, g, delta, _input_solution(M))


@dataclass
class CableBlocks:
    """The rows aᵀτ_N, θ⁽²⁾, bᵀτ_N, ψ⁽²⁾ as affine functions of the cable accelerations n̈ (``rows``,
    with the coefficients ``C`` of n̈_i = γ_i e_i + β_i a, block lower triangular [[E, 0], [F, G]]) and the
    directions a = n1 × n2, b = N × a, e_i = n_i × a (:func:`_input_solution`'s docstring)."""

    rows: sp.Matrix
    C: sp.Matrix
    a: sp.Matrix
    b: sp.Matrix
    e: tuple
    N: FlowDerivatives

    def solve(self, target: sp.Matrix, unknowns: tuple) -> tuple:
        """``((γ1, ·), (γ2, ·), (β1, ·), (β2, ·))``: C (γ, β) = target by Cramer's rule, block by block."""
        C = self.C
        E, F, G = C[0:2, 0:2], C[3, 0:2], C[2:4, 2:4]
        g1, g2, b1, b2 = unknowns
        det_E = E[0, 0] * E[1, 1] - E[0, 1] * E[1, 0]
        r4 = target[3] - F[0] * g1 - F[1] * g2
        det_G = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
        return (
            (g1, (E[1, 1] * target[0] - E[0, 1] * target[1]) / det_E),
            (g2, (E[0, 0] * target[1] - E[1, 0] * target[0]) / det_E),
            (b1, (G[1, 1] * target[2] - G[0, 1] * r4) / det_G),
            (b2, (G[0, 0] * r4 - G[1, 0] * target[2]) / det_G),
        )


@cache
def cable_blocks(M: Model) -> CableBlocks:
    """The cable-acceleration structure shared by ū (SPEC §5) and the disturbance flow (docs/math.md §12)."""
    n1, n2 = M.n1, M.n2
    N = cable_flow_derivatives(w1 * n1 + w2 * n2, M)
    tau_N = unit_vector_flow(N).A
    theta2 = cable_flow_derivatives(sp.acos(M.c), M).A[0]
    d = n1 - n2
    psi2 = cable_flow_derivatives(sp.atan2(d[1], d[0]), M).A[0]  # ψ⁽²⁾ (see transforms())
    a = n1.cross(n2)
    b = N.f.cross(a)
    e = (n1.cross(a), n2.cross(a))
    rows = sp.Matrix([(a.T * tau_N)[0], theta2, (b.T * tau_N)[0], psi2])
    J = rows.jacobian(sp.Matrix.vstack(M.ndd1, M.ndd2))  # rows = J n̈ + offset, J depends on n1, n2 only

    def coefficient(r, i, direction):
        return (J[r, 3 * i:3 * i + 3] * direction)[0]

    C = sp.Matrix(4, 4, lambda r, k: coefficient(r, k % 2, e[k % 2] if k < 2 else a))  # columns γ1 γ2 β1 β2
    for r, k in ((0, 2), (0, 3), (1, 2), (1, 3), (2, 0), (2, 1)):
        if sp.expand(C[r, k]) != 0:
            raise AssertionError(f"input transformation: coefficient ({r}, {k}) should vanish identically")
    return CableBlocks(rows, C, a, b, e, N)


def _input_solution(M: Model) -> InputSolution:
    """ū(z, ν): the solution of R(z, u) = ν̄(z, ν) in closed form (SPEC §5, paper eq. 23).

    R depends on u only through the tensions and the cable accelerations n̈_i = (a_i − a)/l_i, so
    the 8 × 6 system splits:

    * The load rows, (T1 n1 + T2 n2)/m = T n_N with n_N = N/|N|, N = w1 n1 + w2 n2, give the
      tensions T_i = m T w_i/|N|, and a = T n_N − g e3.
    * τ_N, θ⁽²⁾ and ψ⁽²⁾ are affine in n̈.  On the manifold n_iᵀn̈_i = −|ṅ_i|², so
      n̈_i = γ_i e_i + β_i a − |ṅ_i|² n_i with a = n1 × n2 (normal to the cable plane) and
      e_i = n_i × a (in the plane, ⊥ n_i).  In the rows aᵀτ_N, θ⁽²⁾, bᵀτ_N (b = N × a), ψ⁽²⁾
      the coefficients of (γ1, γ2, β1, β2) are block lower triangular,
      ``[[E, 0], [F, G]]`` (E, G 2 × 2): the in-plane motion sets aᵀτ_N and θ⁽²⁾, the
      out-of-plane motion bᵀτ_N, and ψ⁽²⁾ sees both.  (aᵀ and bᵀ of Π(n_N)τ are aᵀτ and bᵀτ.)
      So γ = E⁻¹(…), then β = G⁻¹(… − F γ), by Cramer's rule.
    * u_i = m_i (l_i n̈_i + a + g e3) + T_i n_i (the vehicle equation of SPEC §2 solved for u_i).

    These tensions are the model's tensions of this u, so R(z, ū) = ν̄ holds exactly on the
    manifold; B_R has full rank exactly where det E det G ≠ 0.  The zero blocks are checked here,
    symbolically.
    """
    n1, n2, nd1, nd2 = M.n1, M.n2, M.nd1, M.nd2
    T, tau, tau_theta, tau_psi = NU.symbols[0], sp.Matrix(NU.symbols[1:4]), NU.symbols[4], NU.symbols[5]
    K = cable_blocks(M)
    a, b, e, N = K.a, K.b, K.e, K.N
    ndd = sp.Matrix.vstack(M.ndd1, M.ndd2)
    radial = {s: v for s, v in zip(ndd, list(-(nd1.T * nd1)[0] * n1) + list(-(nd2.T * nd2)[0] * n2))}
    target = sp.Matrix([(a.T * tau)[0], tau_theta, (b.T * tau)[0], tau_psi]) - K.rows.xreplace(radial)
    g1, g2, b1, b2 = sp.symbols("ubar_gamma1 ubar_gamma2 ubar_beta1 ubar_beta2", real=True)
    intermediates = K.solve(target, (g1, g2, b1, b2))
    T_per_N = T / norm(N.f)
    forces = []
    for i, (mi, li, wi, ni, ndi, gi, bi) in enumerate(((m1, l1, w1, n1, nd1, g1, b1), (m2, l2, w2, n2, nd2, g2, b2))):
        ndd_i = gi * e[i] + bi * a - (ndi.T * ndi)[0] * ni
        forces.append(mi * li * ndd_i + mi * T_per_N * N.f + m * wi * T_per_N * ni)

    def sin2(A):  # sin² of the angle between the rows of a 2 × 2 block
        return (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) ** 2 / (
            (A[0, 0] ** 2 + A[0, 1] ** 2) * (A[1, 0] ** 2 + A[1, 1] ** 2))

    return InputSolution(sp.Matrix.vstack(*forces), sp.Matrix([sin2(K.C[0:2, 0:2]), sin2(K.C[2:4, 2:4])]), intermediates)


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
