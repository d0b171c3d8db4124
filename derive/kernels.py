"""The kernel registry: the one intermediate representation between derive/ and the emitters.

Every kernel is a :class:`~derive.ir.KernelSpec` (its types: :mod:`derive.ir`); SPEC §8's
attitude kernels are listed in :mod:`derive.attitude_kernels`.

A new kernel is one entry in :func:`all_kernels`, then ``make derive``.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import sympy as sp

from .attitude_kernels import attitude_kernels
from .cables import cable_modes
from .controllers import controllers, fused_law
from .ir import COMPOSITES, KernelSpec, Output
from .rejection import rejection_kernels
from .symbols import (
    FORCES,
    GAINS,
    INPUT,
    JETS,
    NU,
    PARAMS,
    STATE,
    TARGET,
    TAUT,
    ZBAR,
    X,
)
from .transforms import inverse_state_transform, transforms

__all__ = ["Output", "KernelSpec", "all_kernels", "COMPOSITES"]

def _jacobian(Z, intermediates, definitions, symbols) -> sp.Matrix:
    """d Z / d symbols with the named intermediates (the tensions) and the model's definitions
    (n_i = (p_i - p)/l_i, 1/m_i, ...) substituted first: a derivative of the inputs only."""
    Z = sp.Matrix(Z)
    for sym, value in list(reversed(intermediates)) + list(reversed(definitions)):
        Z = Z.xreplace({sym: value})
    return Z.jacobian(sp.Matrix(symbols))


def _scalar(M: sp.Matrix) -> sp.Expr:
    return M[0]


def _closed_loop_closed_form(tr, C, z, jets, P, gains) -> KernelSpec:
    """u_cl = ubar(z, nu_cl(t, g(z))) as one expression kernel (derive/controllers.py: fused_law)."""
    return KernelSpec(
        "closed_loop_input_closed_form",
        "u_cl(t, z) = ubar(z, nu_cl(t, g(z))) in one closed form, without the rank check: g, the law and the "
        "closed-form ubar CSE'd together, the law's sin(2 psi) as 2 d_x d_y / (d_x^2 + d_y^2).",
        "SPEC §7 (paper eq. 9), §5, §6",
        (z, jets, P, gains),
        (
            Output.of("u", tr.ubar.u, "vehicle forces (u1, u2) [N]"),
            Output.of("rank_margin", tr.ubar.rank_margin, "rank margins of the solve (as input_transform_closed_form)"),
        ),
        intermediates=fused_law(tr, C) + tuple(tr.ubar.intermediates),
        requires="z_domain",
        cse=None,
        notes="closed_loop_input is this with the rank check (status 1 where a rank_margin <= RANK_TOL^2).",
    )


@cache
def all_kernels() -> tuple[KernelSpec, ...]:
    """Every kernel that ``make derive`` emits, in emission order."""
    tr = transforms()
    M = tr.model
    C = controllers()
    z, u, nu, x, P, gains, jets = STATE, INPUT, NU, X, PARAMS, GAINS, JETS
    h, _ = inverse_state_transform()
    O = Output.of
    defs = tuple(M.definitions)

    specs = (
        KernelSpec(
            "tensions",
            "Cable tensions (T1, T2) that keep the flow tangent to the constraint manifold.",
            "SPEC §2 (paper eq. 2)",
            (z, u, P),
            (O("T", M.T, "tensions (T1, T2) [N]"),),
            notes="Negative where a cable would have to push: the taut-cable model does not hold there",
        ),
        KernelSpec(
            "vector_field",
            "Vector field zdot = Z(z, u) of the load and the two vehicles.",
            "SPEC §2 (paper eqs. 6-7)",
            (z, u, P),
            (O("zdot", M.Z_emit, "time derivative of z, in the order of z"),),
            intermediates=M.tension_intermediates,
            notes="The bilateral model: the cables are rods that may push. A negative tension (check it "
                  "with tensions(z, u, P)) is not physical; slungload's simulations stop there (slack_cable)",
        ),
        KernelSpec(
            "vector_field_jacobian",
            "Jacobians of the vector field: dZ/dz and dZ/du, derived symbolically.",
            "SPEC §2 (linearization, with the tensions of SPEC §2 differentiated too)",
            (z, u, P),
            (
                O("dZ_dz", _jacobian(M.Z_emit, M.tension_intermediates, defs, z.symbols), "dZ/dz (18x18), rows and columns in the order of z"),
                O("dZ_du", _jacobian(M.Z_emit, M.tension_intermediates, defs, u.symbols), "dZ/du (18x6)"),
            ),
            cse=None,  # "basic" takes 6 s here and saves little
            lanes=False,  # linearization calls it one point at a time; its 4-wide body was 2 s of the C build
        ),
        KernelSpec(
            "vector_field_affine",
            "Input-affine split Z(z, u) = A(z) + B(z_k) u of the vector field.",
            "SPEC §2",
            (z, P),
            (
                O("A", M.A, "drift A(z) = (z_d, A_d(z))"),
                O("B", M.Bfull, "input matrix: zero in the first 9 rows; depends on z_k only"),
            ),
        ),
        KernelSpec(
            "N_flow",
            "N = w1 n1 + w2 n2 and its derivatives along the flow: N, N^(1), A_N, B_N.",
            "SPEC §3-4 (paper eqs. 11, 16)",
            (z, P),
            (
                O("N", tr.N.f, "N"),
                O("N1", tr.N.f1, "N^(1) = DN z_d"),
                O("A_N", tr.N.A, "A_N: N^(2) = A_N + B_N u"),
                O("B_N", tr.N.B, "B_N"),
            ),
        ),
        KernelSpec(
            "n_N_flow",
            "Unit vector n_N = N/|N|, its angular velocity omega_N, and tau_N = A_nN + B_nN u.",
            "SPEC §3-4 (paper eqs. 12-14)",
            (z, P),
            (
                O("n_N", tr.nN.n, "n_N"),
                O("omega_N", tr.nN.omega, "omega_N: d/dt n_N = omega_N x n_N"),
                O("A_nN", tr.nN.A, "A_nN: tau_N = A_nN + B_nN u"),
                O("B_nN", tr.nN.B, "B_nN"),
            ),
        ),
        KernelSpec(
            "tau_N",
            "Angular acceleration tau_N = d/dt omega_N of n_N along Z(z, u).",
            "SPEC §3 (paper eq. 14)",
            (z, u, P),
            (O("tau_N", tr.nN.A + tr.nN.B * M.u, "tau_N [rad/s^2]"),),
        ),
        KernelSpec(
            "theta_flow",
            "Cable angle theta = arccos(n1.n2), theta^(1), and theta^(2) = A_theta + B_theta u.",
            "SPEC §4 (paper eq. 18)",
            (z, P),
            (
                O("theta", _scalar(tr.theta.f), "theta [rad]"),
                O("theta1", _scalar(tr.theta.f1), "theta^(1) [rad/s]"),
                O("A_theta", _scalar(tr.theta.A), "A_theta"),
                O("B_theta", tr.theta.B.T, "B_theta (row of 6)"),
            ),
            requires="z_domain",
        ),
        KernelSpec(
            "psi_flow",
            "Yaw psi of the cable plane, psi^(1), and psi^(2) = A_psi + B_psi u.",
            "SPEC §4 (paper eq. 19)",
            (z, P),
            (
                O("psi", _scalar(tr.psi.f), "psi in (-pi/2, pi/2] [rad]"),
                O("psi1", _scalar(tr.psi.f1), "psi^(1) [rad/s]"),
                O("A_psi", _scalar(tr.psi.A), "A_psi"),
                O("B_psi", tr.psi.B.T, "B_psi (row of 6)"),
            ),
            requires="z_domain",
        ),
        KernelSpec(
            "R_affine",
            "Regulated quantities R(z, u) = A_R(z) + B_R(z_k) u: (sum T_i n_i / m, tau_N, theta^(2), psi^(2)).",
            "SPEC §5 (paper eq. 23; 8 rows, SPEC §10.3)",
            (z, P),
            (O("A_R", tr.A_R, "A_R (8)"), O("B_R", tr.B_R, "B_R (8x6), rank 6 on the domain")),
            requires="z_domain",
        ),
        KernelSpec(
            "nu_bar",
            "Target of R: nu_bar(z, nu) = (T n_N, Pi(n_N) tau, tau_theta, tau_psi).",
            "SPEC §5",
            (z, nu, P),
            (O("nu_bar", tr.nu_bar, "nu_bar (8)"),),
        ),
        KernelSpec(
            "input_transform_closed_form",
            "ubar(z, nu) in closed form, without its rank check: the tensions from the load rows of R, the cable "
            "accelerations from two 2 x 2 systems (in-plane, then out-of-plane), u_i from the vehicle equations.",
            "SPEC §5 (paper eq. 23)",
            (z, nu, P),
            (
                O("u", tr.ubar.u, "vehicle forces (u1, u2) [N]"),
                O("rank_margin", tr.ubar.rank_margin,
                  "sin^2 of the angle between the rows of the in-plane and of the out-of-plane 2 x 2 block; "
                  "0 where B_R loses rank"),
            ),
            intermediates=tr.ubar.intermediates,
            requires="z_domain",
            notes="input_transform is this with the rank check (status 1 where a rank_margin <= RANK_TOL^2).",
        ),
        KernelSpec(
            "input_transform",
            "Input transformation u = ubar(z, nu), the solution of R(z, u) = nu_bar(z, nu) (B_R u = nu_bar - A_R, "
            "exact on the domain), in closed form.",
            "SPEC §5 (paper eq. 23)",
            (z, nu, P),
            (Output("u", (6,), (), "vehicle forces (u1, u2) [N]"),),
            composite=True,
            uses=("input_transform_closed_form",),
            solve="the rank check: B_R is singular where a rank_margin <= RANK_TOL^2",
            runtime=COMPOSITES,
            lanes=True,
            notes="Fails (status 1) when B_R is numerically rank-deficient or not finite, i.e. outside the domain.",
            requires="z_domain",
        ),
        KernelSpec(
            "state_transform",
            "State transformation x = g(z) = (p, v, n_N, omega_N, theta, theta^(1), psi, psi^(1)).",
            "SPEC §6 (paper eq. 25)",
            (z, P),
            (O("x", tr.g, "transformed state x (16)"),),
            requires="z_domain",
        ),
        KernelSpec(
            "state_transform_inverse",
            "Inverse state transformation z = h(x) on the branch alpha > 0.",
            "SPEC §6",
            (x, P),
            (O("z", h, "state z (18)"),),
            notes="x must lie in X-tilde: |n| = 1, omega.n = 0, theta in (0, pi/4).",
            requires="x_domain",
        ),
        KernelSpec(
            "thrust_propelled_terms",
            "Desired thrust vector U, its exact derivatives U^(1), U^(2), b and b^(1).",
            "SPEC §7 (thrust-propelled subsystem)",
            (x, jets, P, gains),
            (
                O("U", C.U, "U = u_DI + gamma [m/s^2]"),
                O("U1", C.U1, "U^(1) along the subsystem's flow"),
                O("U2", C.U2, "U^(2) along the subsystem's flow"),
                O("b", C.b, "b = (dV/de_v) x n"),
                O("b1", C.b1, "b^(1) along the subsystem's flow"),
            ),
            cse=None,  # "basic" makes this kernel bigger and takes 30 s
        ),
        KernelSpec(
            "backstepping_terms",
            "Backstepping of the thrust direction: n_c = U/|U|, omega_c and its exact rate omega_c^(1).",
            "SPEC §7 (thrust-propelled subsystem)",
            (x, jets, P, gains),
            (
                O("n_c", C.n_c, "desired thrust direction n_c = U/|U|"),
                O("w_c", C.w_c, "omega_c = omega_nc - k_a n_c x n + (|U|/k_Vp) b [rad/s]"),
                O("w_c1", C.w_c1, "omega_c^(1) along the subsystem's flow (omega^(1) = tau) [rad/s^2]"),
            ),
            cse=None,
        ),
        KernelSpec(
            "nu_cl",
            "Decoupled control law nu_cl(t, x) = (T, tau, tau_theta, tau_psi).",
            "SPEC §7 (paper eqs. 8, 28 with the sign of SPEC §10.1)",
            (x, jets, P, gains),
            (O("nu", C.nu, "transformed input nu (6)"),),
            requires="x_law_domain",
            cse=None,  # "basic" makes this kernel bigger and takes 30 s
        ),
        _closed_loop_closed_form(tr, C, z, jets, P, gains),
        KernelSpec(
            "closed_loop_input",
            "Closed-loop input u_cl(t, z) = ubar(z, nu_cl(t, g(z))).",
            "SPEC §7 (paper eq. 9)",
            (z, jets, P, gains),
            (Output("u", (6,), (), "vehicle forces (u1, u2) [N]"),),
            composite=True,
            uses=("closed_loop_input_closed_form",),
            runtime=COMPOSITES,
            lanes=True,
            notes="Fails (status 1) where ubar does.",
            requires="z_domain",
        ),
    )
    # every kernel of z may use the cable directions n_i and their rates (derive/model.py)
    specs = specs + attitude_kernels(M) + (
        KernelSpec(
            "forced_tensions",
            "Cable tensions under external forces f = (F, F1, F2) on the load and the vehicles.",
            "SPEC §2 with external forces",
            (z, u, FORCES, P),
            (O("T", M.T_forced, "tensions (T1, T2) [N]"),),
        ),
        KernelSpec(
            "forced_vector_field",
            "Vector field under external forces f = (F, F1, F2): the true plant of robustness studies.",
            "SPEC §2 with external forces (f = 0 gives vector_field)",
            (z, u, FORCES, P),
            (O("zdot", M.Z_forced_emit, "time derivative of z, in the order of z"),),
            intermediates=M.forced_intermediates,
        ),
    )
    specs = specs + rejection_kernels(tr, C)
    H = cable_modes()
    specs = specs + (
        KernelSpec(
            "hybrid_tensions",
            "Cable tensions in the cable mode sigma (1: taut, 0: slack), under external forces f = (F, F1, F2).",
            "SPEC §11 (SPEC §2 restricted to the taut cables)",
            (z, u, FORCES, TAUT, P),
            (O("T", H.T, "tensions (T1, T2) [N]; 0 on a slack cable"),),
            notes="sigma = (1, 1) is forced_tensions.  A taut cable whose tension is negative goes slack",
        ),
        KernelSpec(
            "hybrid_vector_field",
            "Vector field in the cable mode sigma: slack cables exert no force, taut ones keep |p_i - p| = l_i.",
            "SPEC §11",
            (z, u, FORCES, TAUT, P),
            (O("zdot", H.Z, "time derivative of z, in the order of z"),),
            intermediates=H.intermediates,
            notes="sigma = (1, 1) is forced_vector_field; (0, 0) is free flight",
        ),
        KernelSpec(
            "cable_impulse",
            "Impulses along the cables of sigma that take their rates of stretch n_i.(v_i - v) to the targets b.",
            "SPEC §11 (re-tightening)",
            (z, TARGET, TAUT, P),
            (
                O("z_after", H.z_after, "the state after the impulse (positions kept)"),
                O("J", H.J, "impulses (J1, J2) [N s] along the cables, >= 0 where a cable pulls"),
            ),
            notes="Momentum conserving; b_i = 0 is inelastic, b_i = -e n_i.(v_i - v) restitution e",
        ),
    )
    # every kernel of z may use the cable directions n_i and their rates (derive/model.py)
    return tuple(replace(s, definitions=defs) if s.inputs[0] in (z, ZBAR) else s for s in specs)


