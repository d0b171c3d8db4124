"""Controllers of the three decoupled subsystems (SPEC §7), with exact time derivatives.

The thrust-propelled controller needs ``U⁽¹⁾``, ``U⁽²⁾`` and ``ḃ``: each is the derivative
(:func:`~derive.flow.lie_forward`, forward mode) along the subsystem's own flow
``ė_p = e_v``, ``ė_v = (Uᵀn) n − γ``, ``ṅ = ω × n``, ``γ̇ = p*⁽³⁾``, ``γ̈ = p*⁽⁴⁾``.
No finite differences anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from .flow import lie_forward, norm
from .symbols import E3, GAIN_SYMBOLS, NU, X, grav, jet, skew, x_psi, x_theta, x_wpsi, x_wtheta, xn, xp, xv, xw

__all__ = ["Controllers", "controllers", "fused_law", "saturation"]

G = GAIN_SYMBOLS


def saturation(s, x):
    """σ_s(x) = s x / sqrt(s² + x²) (SPEC §7), element-wise."""
    return x.applyfunc(lambda xi: s * xi / sp.sqrt(s**2 + xi**2))


@dataclass
class Controllers:
    """Expressions of SPEC §7 in the transformed state x, the jets, the gains and g."""

    tau_theta: sp.Expr
    tau_psi: sp.Expr
    U: sp.Matrix
    U1: sp.Matrix
    U2: sp.Matrix
    b: sp.Matrix
    b1: sp.Matrix
    T: sp.Expr
    tau: sp.Matrix
    nu: sp.Matrix
    V: sp.Expr
    n_c: sp.Matrix
    w_c: sp.Matrix
    w_c1: sp.Matrix


@cache
def controllers() -> Controllers:
    # --- cable angle (SPEC §7, with the sign of §10.1) -----------------------------
    quarter = sp.pi / 4
    tau_theta = -G["k_theta"] * (x_theta - G["theta_star"]) / (x_theta * (quarter - x_theta)) - G[
        "k_omega_theta"
    ] * x_wtheta

    # --- yaw -----------------------------------------------------------------------
    tau_psi = -G["k_psi"] * sp.sin(2 * x_psi) - G["k_omega_psi"] * x_wpsi

    # --- thrust-propelled subsystem: bounded double integrator + backstepping ----------
    n, w = xn, xw
    kp, kv, s_p, s_v, beta = G["k_p"], G["k_v"], G["s_p"], G["s_v"], G["beta"]
    e_p = xp - jet[0]
    e_v = xv - jet[1]
    gamma = grav * E3 + jet[2]
    U = -kp * saturation(s_p, e_p) - kv * saturation(s_v, e_v) + gamma
    T = (U.T * n)[0]

    # Lyapunov function of the bounded double integrator and ∂V/∂e_v
    V = sum(
        kp * (s_p * sp.sqrt(e_p[j] ** 2 + s_p**2) - s_p**2)
        + beta * saturation(s_p, e_p)[j] * saturation(s_v, e_v)[j]
        + e_v[j] ** 2 / 2
        for j in range(3)
    )
    dV_dev = sp.Matrix([sp.diff(V, xv[j]) for j in range(3)])  # ∂V/∂e_v = ∂V/∂v
    b = skew(dV_dev) * n

    # the subsystem's flow, written on (p, v, n, p*, p*', p*'', p*^(3))
    coords = sp.Matrix.vstack(xp, xv, n, jet[0], jet[1], jet[2], jet[3])
    rates = sp.Matrix.vstack(xv, T * n - grav * E3, skew(w) * n, jet[1], jet[2], jet[3], jet[4])
    U1 = lie_forward(U, coords, rates)
    U2 = lie_forward(U1, coords, rates)
    b1 = lie_forward(b, coords, rates)

    ka, kd, kVp, kVd = G["k_a"], G["k_d"], G["k_Vp"], G["k_Vd"]
    nU = norm(U)
    n_c = U / nU
    Snc = skew(n_c)
    w_nc = Snc * U1 / nU
    w_c = w_nc - ka * Snc * n + (nU / kVp) * b
    UU1 = (U.T * U1)[0]
    tau_nc = Snc * (U2 / nU - 2 * UU1 * U1 / nU**3)
    w_c1 = (
        tau_nc
        - ka * skew(skew(w_nc) * n_c) * n
        - ka * Snc * skew(w) * n
        + UU1 / (nU * kVp) * b
        + (nU / kVp) * b1
    )
    Sn = skew(n)
    inner = w_c1 + (w_c.T * n)[0] * Sn * w_c - kd * (w - w_c) + (kVp / kVd) * Sn * n_c
    tau = inner - n * (n.T * inner)[0]  # Π(n) inner

    nu = sp.Matrix([T, tau[0], tau[1], tau[2], tau_theta, tau_psi])
    return Controllers(tau_theta, tau_psi, U, U1, U2, b, b1, T, tau, nu, V, n_c, w_c, w_c1)


def fused_law(tr, C: Controllers, nu: sp.Matrix | None = None) -> tuple:
    """The named intermediates that make u_cl = ubar(z, nu_cl(t, g(z))) one closed form in z: x = g(z)
    (SPEC §6), then nu = nu_cl(t, x) with its sin(2 psi) written from the cables.  With d = n1 - n2,
    2 psi = atan2(2 d_x d_y, d_x^2 - d_y^2) (SPEC §4), so sin(2 psi) = 2 d_x d_y / (d_x^2 + d_y^2): no
    atan2 and no sin, and psi itself is not needed (unless the law reads it otherwise; then it is
    computed as g does).  tests/test_controllers.py checks the fused kernel against the chain
    state_transform -> nu_cl -> input_transform_closed_form.  ``nu``: another law's ν in x (the
    rejecting law of derive/rejection.py), fused the same way."""
    d = tr.model.n1 - tr.model.n2
    sin2psi = 2 * d[0] * d[1] / (d[0] ** 2 + d[1] ** 2)
    law = [e.xreplace({sp.sin(2 * x_psi): sin2psi}) for e in (C.nu if nu is None else nu)]
    needs_psi = any(e.has(x_psi) for e in law)  # a law that reads psi otherwise keeps its atan2
    x_defs = tuple((s, e) for s, e in zip(X.symbols, tr.g) if s != x_psi or needs_psi)
    return x_defs + tuple(zip(NU.symbols, law))
