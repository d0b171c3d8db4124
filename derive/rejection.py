"""Disturbance rejection (docs/math.md §12): an observer of the decoupled channels' disturbances and the
paper's law with them cancelled outside its bounded position loop.

In the coordinates x = g(z) the paper's closed loop is a thrust-propelled system and two double
integrators (SPEC §6).  Whatever the model does not know (a force on the load or the vehicles, drag,
a wrong mass, a lagging thrust direction) shows as an extra acceleration d in its eight rate channels
(x's rates, in the order ``b``: v', ω', ω_θ', ω_ψ')::

    v' = T n − g e3 + d_v,   ω' = Π(n) τ + d_ω,   ω_θ' = τ_θ + d_θ,   ω_ψ' = τ_ψ + d_ψ

so that the channels' accelerations under an input u are ``b(z, u) = R(z, u) − (g e3, 0)`` (SPEC §5)
and the plant's are b + d.

*The observer* (per channel, from the measured rate y only: positions and velocities) models d as a
parabola, y' = b + d, d' = r, r' = s, s' = 0, and steps over the sample period h as the current
estimator ``x̂⁻ = Φ x̂ + Γ b``, ``x̂ = x̂⁻ + K (y − ŷ⁻)`` with Φ the exact transition of that chain of
integrators; K puts the four eigenvalues of the error's map (I − K C)Φ at q = exp(−ω_o h) (the
continuous quadruple pole −ω_o):

    k1 = 1 − q⁴,   k2 = (1 − q)² (11 q² + 14 q + 11) / (6 h),   k3 = 2 (1 − q)³ (1 + q) / h²,
    k4 = (1 − q)⁴ / h³

(ω_o = ω_p for the three load-velocity channels, ω_a for the five angular ones).  A step, a ramp or a
parabola of d is then estimated with no steady error, along the closed form of that map
(tests/test_rejection.py).

*The law* cancels d̂ where it enters, outside the saturations: in the position loop's desired thrust
vector U = u_DI + γ − d̂_v (the jets' p̈* less d̂_v), and in the transformed input
τ − Π(n) d̂_ω, τ_θ − d̂_θ, τ_ψ − d̂_ψ; then ū as ever.  Against a steady force the authority is then the
vehicles' thrust, not k_p s_p.  Between samples the law reads d as the observer models it,
d̂ + r̂ (t − t_k) + ŝ (t − t_k)²/2 (the runtime low-passes ŝ first): the backstepping's exact U⁽¹⁾ and
U⁽²⁾ then have −r̂_v and −ŝ_v (the jets' p*⁽³⁾, p*⁽⁴⁾ less them), and the attitude law's u̇ the
estimate's rate; without it the load's
direction n lags n_c by r̂_v/(|U| k_a) (0.2–0.3° and 2–3 cm under a 2.5 N force on the circle).
"""

from __future__ import annotations

import sympy as sp

from .symbols import CHANNELS, DHAT, DHAT_ACC, DHAT_RATE, E3, JETS5, OBS, OBSERVER, X, grav, jet, xn
from .symbols import NU as NU_ARG

__all__ = ["observer_gains", "channel_accelerations", "observer_step", "disturbance_flow", "rejecting_law",
           "rejection_kernels"]


def observer_gains(omega: sp.Expr, h: sp.Expr) -> tuple:
    """(k1, k2, k3, k4): the current estimator's gains with the quadruple eigenvalue q = exp(−ω h) (module
    docstring): the coefficients of det(λ I − (I − K C) Φ) = (λ − q)⁴, solved by hand."""
    q = sp.exp(-omega * h)
    return (1 - q**4, (1 - q) ** 2 * (11 * q**2 + 14 * q + 11) / (6 * h), 2 * (1 - q) ** 3 * (1 + q) / h**2,
            (1 - q) ** 4 / h**3)


def channel_accelerations(tr, u: sp.Matrix) -> sp.Matrix:
    """b(z, u) = R(z, u) − (g e3, 0): the channels' accelerations the model predicts under u (SPEC §5)."""
    R = tr.A_R + tr.B_R * u
    return R - sp.Matrix.vstack(grav * E3, sp.zeros(5, 1))


def observer_step() -> sp.Matrix:
    """The observer's state after one sample period: predicted under the channels' accelerations b of
    the input held over it, corrected with the rates y of the new measured x (module docstring)."""
    omega_p, omega_a, h = OBSERVER.symbols
    y = sp.Matrix([*X.symbols[3:6], *X.symbols[9:12], X.symbols[13], X.symbols[15]])  # v, ω, ω_θ, ω_ψ
    b = CHANNELS.symbols
    yhat, d, r, a = (OBS.symbols[8 * k: 8 * k + 8] for k in range(4))
    out = [None] * 32
    for i in range(8):
        k1, k2, k3, k4 = observer_gains(omega_p if i < 3 else omega_a, h)
        y_pred = yhat[i] + h * (b[i] + d[i]) + h**2 / 2 * r[i] + h**3 / 6 * a[i]
        d_pred = d[i] + h * r[i] + h**2 / 2 * a[i]
        r_pred = r[i] + h * a[i]
        e = y[i] - y_pred
        out[i], out[8 + i], out[16 + i], out[24 + i] = y_pred + k1 * e, d_pred + k2 * e, r_pred + k3 * e, a[i] + k4 * e
    return sp.Matrix(out)


def disturbance_flow(tr) -> tuple[sp.Matrix, tuple]:
    """Δż (18) and its named intermediates: the accelerations a channel disturbance d adds to the model's
    flow, on the manifold.  The load's is d_v; each vehicle's a + l_i n̈_i with the cable accelerations
    n̈_i = γ_i e_i + β_i a (⊥ n_i: the cables keep their lengths) that give the angular channels theirs,
    aᵀτ_N = aᵀd_ω, θ⁽²⁾ = d_θ, bᵀτ_N = bᵀd_ω, ψ⁽²⁾ = d_ψ: the block-triangular solve of ū (SPEC §5),
    whose rows are linear in n̈.  The attitude law differentiates u along ż + Δż(d̂): the flow it
    expects, disturbance included (without it the rigid vehicles' thrust directions trail by ~1.5°
    under a 1 N force on each)."""
    from .transforms import cable_blocks

    M = tr.model
    K = cable_blocks(M)
    d = DHAT.symbols
    d_v, d_w = sp.Matrix(d[0:3]), sp.Matrix(d[3:6])
    target = sp.Matrix([(K.a.T * d_w)[0], d[6], (K.b.T * d_w)[0], d[7]])
    unknowns = sp.symbols("dflow_gamma1 dflow_gamma2 dflow_beta1 dflow_beta2", real=True)
    inter = K.solve(target, unknowns)
    g1, g2, b1, b2 = unknowns
    from .symbols import l1, l2

    acc1 = d_v + l1 * (g1 * K.e[0] + b1 * K.a)
    acc2 = d_v + l2 * (g2 * K.e[1] + b2 * K.a)
    return sp.Matrix.vstack(sp.zeros(9, 1), d_v, acc1, acc2), inter


def rejecting_law(C) -> tuple[sp.Matrix, dict]:
    """ν of the rejecting law in x, the jets, d̂, its rate and the gains, and the jets' substitution it makes:
    the paper's ν_cl with p̈* less d̂_v and p*⁽³⁾ less its rate (U = u_DI + γ − d̂_v, whose exact derivatives
    the backstepping reads), then τ − Π(n) d̂_ω, τ_θ − d̂_θ, τ_ψ − d̂_ψ."""
    d, r, a = DHAT.symbols, DHAT_RATE.symbols, DHAT_ACC.symbols
    d_w = sp.Matrix(d[3:6])
    jets = {jet[k][j]: jet[k][j] - part[j] for k, part in ((2, d), (3, r), (4, a)) for j in range(3)}
    nu = C.nu.xreplace(jets)
    n = xn
    tau_bias = d_w - n * (n.T * d_w)[0]
    bias = sp.Matrix([0, tau_bias[0], tau_bias[1], tau_bias[2], d[6], d[7]])
    assert NU_ARG.size == 6 and JETS5.size == 18  # the law's ν and the attitude jets this module is written for
    return nu - bias, jets


def rejection_kernels(tr, C) -> tuple:
    """The kernels of disturbance rejection (docs/math.md §12), in emission order."""
    from .attitude_kernels import rate_kernel
    from .controllers import fused_law
    from .ir import COMPOSITES, KernelSpec, Output
    from .symbols import GAINS, INPUT, JETS, JETS_DOT, PARAMS, STATE, XDOT, ZBAR, ZDOT

    z, P, gains = STATE, PARAMS, GAINS
    nu, _ = rejecting_law(C)
    flow, flow_intermediates = disturbance_flow(tr)
    O = Output.of
    return (
        KernelSpec(
            "rejection_channels",
            "The decoupled channels' accelerations under u: b(z, u) = R(z, u) - (g e3, 0), in the order of x's rates.",
            "docs/math.md §12 (SPEC §5)",
            (z, INPUT, P),
            (O("b", channel_accelerations(tr, sp.Matrix(INPUT.symbols)), "b = (v', omega', omega_theta', omega_psi')"),),
            requires="z_domain",
        ),
        KernelSpec(
            "rejection_observer_step",
            "One sample period of the disturbance observer: predicted under the held input's channel "
            "accelerations b, corrected with the rates of the new measured x.",
            "docs/math.md §12",
            (X, CHANNELS, OBS, OBSERVER),
            (O("obs_next", observer_step(), "the observer's state at the new sample"),),
            notes="Quadruple eigenvalue exp(-omega h) of the error's map per channel: a step, a ramp or a parabola is estimated "
                  "without steady error",
        ),
        KernelSpec(
            "rejection_flow",
            "The accelerations a channel disturbance d adds to the model's flow: dzdot (18), on the manifold, whose "
            "channels' accelerations are d (but for d_omega's component along n_N, always 0).",
            "docs/math.md §12 (the cable accelerations of SPEC §5's solve)",
            (z, DHAT, P),
            (O("dzdot", flow, "the added time derivative of z (zero in the positions)"),),
            intermediates=flow_intermediates,
            requires="z_domain",
        ),
        KernelSpec(
            "nu_rejecting",
            "The rejecting law nu(t, x, dhat): nu_cl with U = u_DI + gamma - dhat_v, then tau - Pi(n) dhat_omega, "
            "tau_theta - dhat_theta, tau_psi - dhat_psi.",
            "docs/math.md §12 (SPEC §7)",
            (X, JETS, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
            (O("nu", nu, "transformed input nu (6)"),),
            requires="x_law_domain",
            cse=None,
        ),
        KernelSpec(
            "closed_loop_input_rejecting_closed_form",
            "u(t, z, dhat) = ubar(z, nu_rejecting(t, g(z), dhat)) in one closed form, without the rank check.",
            "docs/math.md §12, SPEC §5-7",
            (z, JETS, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
            (
                Output.of("u", tr.ubar.u, "vehicle forces (u1, u2) [N]"),
                Output.of("rank_margin", tr.ubar.rank_margin, "rank margins of the solve"),
            ),
            intermediates=fused_law(tr, C, nu) + tuple(tr.ubar.intermediates),
            requires="z_domain",
            cse=None,
        ),
        KernelSpec(
            "closed_loop_input_rejecting",
            "The rejecting closed-loop input u(t, z, dhat) = ubar(z, nu_rejecting(t, g(z), dhat)).",
            "docs/math.md §12",
            (z, JETS, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
            (Output("u", (6,), (), "vehicle forces (u1, u2) [N]"),),
            composite=True,
            uses=("closed_loop_input_rejecting_closed_form",),
            runtime=COMPOSITES,
            notes="dhat = 0 is closed_loop_input (to rounding).  Fails (status 1) where ubar does.",
            requires="z_domain",
        ),
        rate_kernel("nu_rejecting_rate", "nu_rejecting", (X, XDOT, JETS, JETS_DOT, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
                    (("nu", (6,), "nu of the rejecting law"),),
                    (("x", "xdot"), ("jets", "jets_dot"), ("dhat", "dhat_rate"), ("dhat_rate", "dhat_acc")),
                    "nu_rejecting and its rate along (xdot, jets_dot, dhat_rate, dhat_acc): d a parabola between samples.",
                    "docs/math.md §12", "x_domain"),
        KernelSpec(
            "closed_loop_input_rejecting_rate",
            "The rejecting u(t, z, dhat) and its exact time derivative along zdot, d the parabola dhat + dhat_rate t + dhat_acc t^2/2.",
            "docs/math.md §12, SPEC §8",
            (z, ZDOT, JETS5, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
            (Output("u", (6,), (), "u [N]"), Output("u_dot", (6,), (), "d/dt u along zdot [N/s]")),
            composite=True,
            uses=("state_transform_rate", "nu_rejecting_rate", "input_transform_closed_form_rate"),
            solve="the rank check of input_transform",
            runtime=COMPOSITES,
            requires="z_domain",
        ),
        KernelSpec(
            "attitude_input_rejecting",
            "The attitude loop (SPEC §8) on the rejecting law: throttle and thrust-direction rates from u(t, z, dhat) "
            "and its exact rate along zdot = Z(z, (U1 r1, U2 r2)) + dzdot(dhat), d the parabola dhat + dhat_rate t + dhat_acc t^2/2.",
            "docs/math.md §12, SPEC §8",
            (ZBAR, JETS5, DHAT, DHAT_RATE, DHAT_ACC, P, gains),
            (
                Output("v", (8,), (), "input (U1, U2, omega_r1, omega_r2) of attitude_vector_field"),
                Output("u", (6,), (), "the fully actuated rejecting law it follows [N]"),
                Output("r_star", (6,), (), "desired thrust directions (r1*, r2*)"),
            ),
            composite=True,
            uses=("closed_loop_input_rejecting", "vector_field", "rejection_flow", "closed_loop_input_rejecting_rate"),
            solve="the throttle and the thrust-direction rates of SPEC §8",
            runtime=COMPOSITES,
            requires="z_domain",
            notes="Fails (status 5) where the law is undefined: r_i.n_i <= 0 or |u_i| = 0",
        ),
    )
