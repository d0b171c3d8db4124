"""The kernel registry: the one intermediate representation between derive/ and the emitters.

A :class:`KernelSpec` names a kernel, documents it (with the SPEC/paper
equation), lists its array inputs (:class:`~derive.symbols.Arg`, each entry
documented) and its outputs (:class:`Output`, row-major flattened SymPy
expressions).  *Composite* kernels (ū with its rank check, u_cl, the attitude law) are not one
expression: they chain other kernels, written once per backend in runtime/; their
layout is still declared here.

A new kernel is one entry in :func:`all_kernels`, then ``make derive``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cache

import sympy as sp

from .controllers import controllers
from .symbols import (
    ATT_INPUT,
    FORCES,
    GAINS,
    INPUT,
    JETS,
    JETS5,
    JETS_DOT,
    NU,
    NUDOT,
    PARAMS,
    STATE,
    X,
    XDOT,
    ZBAR,
    ZDOT,
    r1,
    r2,
    skew,
    thrust1,
    thrust2,
    wr1,
    wr2,
)
from .transforms import inverse_state_transform, transforms

__all__ = ["Output", "KernelSpec", "all_kernels", "COMPOSITES"]

# where the composite kernels' bodies are written by hand (runtime/c/composites.c for C,
# runtime/numpy/slungload_runtime.py for NumPy)
COMPOSITES = "runtime/c/composites.c, runtime/numpy/slungload_runtime.py"


@dataclass(frozen=True)
class Output:
    """One output array of a kernel: ``exprs`` is its row-major flattening, ``shape`` its shape."""

    name: str
    shape: tuple
    exprs: tuple
    doc: str

    @staticmethod
    def of(name: str, value, doc: str) -> "Output":
        if isinstance(value, sp.MatrixBase):
            shape = (value.rows,) if value.cols == 1 else (value.rows, value.cols)
            exprs = tuple(value)  # row-major
        else:
            shape, exprs = (), (sp.sympify(value),)
        return Output(name, shape, exprs, doc)

    @property
    def size(self) -> int:
        n = 1
        for s in self.shape:
            n *= s
        return n


@dataclass(frozen=True)
class KernelSpec:
    """A kernel: name, documentation, inputs, outputs (see module docstring)."""

    name: str
    summary: str
    equation: str
    inputs: tuple
    outputs: tuple
    composite: bool = False
    uses: tuple = field(default=())  # composite kernels: the kernels they chain ...
    solve: str = ""  # ... the solve they end with ...
    runtime: str = ""  # ... and the hand-written file (per backend, runtime/<c|numpy>/...) with their body
    notes: str = ""
    # "z_domain": z must lie in Z~ (SPEC §4); "x_domain": |n| = 1, theta in (0, pi) (X~, SPEC §6);
    # "x_law_domain": also theta < pi/4, where the cable-angle law's barrier lives (SPEC §7)
    requires: str = ""
    definitions: tuple = field(default=())  # named intermediates (symbol, expr) the outputs may use
    cse: str | None = "basic"  # sympy.cse optimizations
    intermediates: tuple = field(default=())  # (symbol, expr) computed inside the kernel, CSE'd with the outputs
    tangent_of: str = ""  # forward-mode kernel: the primal kernel it differentiates ...
    tangent_map: tuple = field(default=())  # ... and ((primal input, its rate input), ...)
    tangent_outputs: tuple = field(default=())  # ... and the primal outputs whose rates it returns (all if empty)
    lanes: bool = False  # composite kernels: a hand-written ..._lanes body (the batches' AVX2 path) exists

    def expanded_outputs(self) -> list:
        """Every output entry with the named intermediates substituted: expressions of the inputs only."""
        exprs = [e for o in self.outputs for e in o.exprs]
        for sym, value in reversed(self.intermediates):
            exprs = [e.xreplace({sym: value}) for e in exprs]
        for sym, value in reversed(self.definitions):
            exprs = [e.xreplace({sym: value}) for e in exprs]
        return exprs


def _jacobian(Z, intermediates, definitions, symbols) -> sp.Matrix:
    """d Z / d symbols with the named intermediates (the tensions) and the model's definitions
    (n_i = (p_i - p)/l_i, 1/m_i, ...) substituted first: a derivative of the inputs only."""
    Z = sp.Matrix(Z)
    for sym, value in list(reversed(intermediates)) + list(reversed(definitions)):
        Z = Z.xreplace({sym: value})
    return Z.jacobian(sp.Matrix(symbols))


def _scalar(M: sp.Matrix) -> sp.Expr:
    return M[0]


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
        KernelSpec(
            "closed_loop_input",
            "Closed-loop input u_cl(t, z) = ubar(z, nu_cl(t, g(z))).",
            "SPEC §7 (paper eq. 9)",
            (z, jets, P, gains),
            (Output("u", (6,), (), "vehicle forces (u1, u2) [N]"),),
            composite=True,
            uses=("state_transform", "nu_cl", "input_transform_closed_form"),
            runtime=COMPOSITES,
            lanes=True,
            notes="Fails (status 1) where ubar does.",
            requires="z_domain",
        ),
    )
    # every kernel of z may use the cable directions n_i and their rates (derive/model.py)
    specs = specs + _attitude_kernels(M) + (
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
    # every kernel of z may use the cable directions n_i and their rates (derive/model.py)
    return tuple(replace(s, definitions=defs) if s.inputs[0] in (z, ZBAR) else s for s in specs)


def _rate(name: str, primal: str, inputs: tuple, primal_outputs: tuple, tangent_map: tuple, summary: str,
          equation: str, requires: str = "", differentiated: tuple = ()) -> KernelSpec:
    """A forward-mode kernel: the primal's outputs and the time derivatives of those named in
    ``differentiated`` (all if empty) along the given input rates.

    The emitter differentiates the primal's CSE'd expression graph node by node (derive/emit.py).
    """
    outputs = tuple(Output(n, shape, (), doc) for n, shape, doc in primal_outputs) + tuple(
        Output(n + "_dot", shape, (), f"time derivative of {n}") for n, shape, _ in primal_outputs
        if not differentiated or n in differentiated
    )
    return KernelSpec(name, summary, equation, inputs, outputs, tangent_of=primal, tangent_map=tangent_map,
                      requires=requires, cse=None, tangent_outputs=differentiated)


def _attitude_kernels(M) -> tuple:
    """SPEC §8: the augmented model and the pieces of the attitude loop (exact u_cl rate)."""
    z, P, gains = STATE, PARAMS, GAINS
    # ż = Z(z, (U1 r1, U2 r2)), ṙ_i = ω_ri × r_i
    forces = {s: e for s, e in zip(M.u, list(thrust1 * r1) + list(thrust2 * r2))}
    zdot = M.Z_emit.xreplace(forces)
    inter = tuple((sym, value.xreplace(forces)) for sym, value in M.tension_intermediates)
    zbar_dot = sp.Matrix.vstack(zdot, skew(wr1) * r1, skew(wr2) * r2)
    return (
        KernelSpec(
            "attitude_vector_field",
            "Augmented vector field of vehicles that push along r_i: (Z(z, (U1 r1, U2 r2)), w_r1 x r1, w_r2 x r2).",
            "SPEC §8",
            (ZBAR, ATT_INPUT, P),
            (Output.of("zbar_dot", zbar_dot, "time derivative of zbar, in the order of zbar"),),
            intermediates=inter,
        ),
        _rate("state_transform_rate", "state_transform", (z, ZDOT, P), (("x", (16,), "g(z)"),),
              (("z", "zdot"),), "g(z) and its rate Dg(z) zdot along any zdot.", "SPEC §6, §8", "z_domain"),
        _rate("R_affine_rate", "R_affine", (z, ZDOT, P), (("A_R", (8,), "A_R"), ("B_R", (8, 6), "B_R")),
              (("z", "zdot"),), "A_R, B_R and their rates along any zdot.", "SPEC §5, §8", "z_domain"),
        _rate("nu_bar_rate", "nu_bar", (z, ZDOT, NU, NUDOT, P), (("nu_bar", (8,), "nu_bar"),),
              (("z", "zdot"), ("nu", "nudot")), "nu_bar(z, nu) and its rate along (zdot, nudot).", "SPEC §5, §8"),
        _rate("input_transform_closed_form_rate", "input_transform_closed_form", (z, ZDOT, NU, NUDOT, P),
              (("u", (6,), "ubar(z, nu)"), ("rank_margin", (2,), "rank margins of the solve")),
              (("z", "zdot"), ("nu", "nudot")), "ubar(z, nu) in closed form and its rate along (zdot, nudot).",
              "SPEC §5, §8", "z_domain", differentiated=("u",)),
        _rate("nu_cl_rate", "nu_cl", (X, XDOT, JETS, JETS_DOT, P, gains), (("nu", (6,), "nu_cl"),),
              (("x", "xdot"), ("jets", "jets_dot")), "nu_cl(t, x) and its rate along (xdot, jets_dot).",
              "SPEC §7, §8", "x_domain"),
        KernelSpec(
            "closed_loop_input_rate",
            "u_cl(t, z) and its exact time derivative along zdot (any flow): the forward-mode rate of the "
            "closed-form ubar along (zdot, nu_cl's rate).",
            "SPEC §8",
            (z, ZDOT, JETS5, P, gains),
            (Output("u", (6,), (), "u_cl [N]"), Output("u_dot", (6,), (), "d/dt u_cl along zdot [N/s]")),
            composite=True,
            uses=("state_transform_rate", "nu_cl_rate", "input_transform_closed_form_rate"),
            solve="the rank check of input_transform",
            runtime=COMPOSITES,
            requires="z_domain",
        ),
        KernelSpec(
            "attitude_input",
            "Attitude loop (SPEC §8): throttle U_i = n_i.u_cl,i / n_i.r_i and w_ri = w_ri* + k_r r_i x r_i*, "
            "with r_i* = u_cl,i/|u_cl,i| and w_ri* = r_i* x u_cl,i_dot/|u_cl,i| from the exact rate of u_cl "
            "along zdot = Z(z, (U1 r1, U2 r2)).",
            "SPEC §8",
            (ZBAR, JETS5, P, gains),
            (
                Output("v", (8,), (), "input (U1, U2, omega_r1, omega_r2) of attitude_vector_field"),
                Output("u", (6,), (), "u_cl, the fully actuated law it follows [N]"),
                Output("r_star", (6,), (), "desired thrust directions (r1*, r2*)"),
            ),
            composite=True,
            uses=("closed_loop_input", "vector_field", "closed_loop_input_rate"),
            solve="the throttle and the thrust-direction rates of SPEC §8",
            runtime=COMPOSITES,
            requires="z_domain",
            notes="Fails (status 5) where the law is undefined: r_i.n_i <= 0 or |u_cl,i| = 0",
        ),
    )
