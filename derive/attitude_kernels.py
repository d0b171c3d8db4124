"""SPEC §8's kernels: the augmented model of vehicles that push along r_i, the forward-mode rates
of the primal kernels, and the composite attitude law (its exact u_cl rate, no finite differences)."""

from __future__ import annotations

import sympy as sp

from .ir import COMPOSITES, KernelSpec, Output
from .symbols import (
    ATT_INPUT,
    GAINS,
    JETS,
    JETS5,
    JETS_DOT,
    NU,
    NUDOT,
    PARAMS,
    STATE,
    XDOT,
    ZBAR,
    ZDOT,
    X,
    r1,
    r2,
    skew,
    thrust1,
    thrust2,
    wr1,
    wr2,
)

__all__ = ["attitude_kernels", "rate_kernel"]


def rate_kernel(name: str, primal: str, inputs: tuple, primal_outputs: tuple, tangent_map: tuple, summary: str,
          equation: str, requires: str = "", differentiated: tuple = ()) -> KernelSpec:
    """A forward-mode kernel: the primal's outputs and the time derivatives of those named in
    ``differentiated`` (all if empty) along the given input rates.

    The emitter differentiates the primal's CSE'd expression graph node by node (derive/emit.py).
    """
    outputs = tuple(Output(n, shape, (), doc) for n, shape, doc in primal_outputs) + tuple(
        Output(n + "_dot", shape, (), f"time derivative of {n}") for n, shape, _ in primal_outputs
        if not differentiated or n in differentiated
    )
    # no lanes: the attitude loop calls the rates one point at a time (a batch of them still works,
    # point by point); their lanes were ~40% of the C library's compile time
    return KernelSpec(name, summary, equation, inputs, outputs, tangent_of=primal, tangent_map=tangent_map,
                      requires=requires, cse=None, tangent_outputs=differentiated, lanes=False)


def attitude_kernels(M) -> tuple:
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
        rate_kernel("state_transform_rate", "state_transform", (z, ZDOT, P), (("x", (16,), "g(z)"),),
              (("z", "zdot"),), "g(z) and its rate Dg(z) zdot along any zdot.", "SPEC §6, §8", "z_domain"),
        rate_kernel("R_affine_rate", "R_affine", (z, ZDOT, P), (("A_R", (8,), "A_R"), ("B_R", (8, 6), "B_R")),
              (("z", "zdot"),), "A_R, B_R and their rates along any zdot.", "SPEC §5, §8", "z_domain"),
        rate_kernel("nu_bar_rate", "nu_bar", (z, ZDOT, NU, NUDOT, P), (("nu_bar", (8,), "nu_bar"),),
              (("z", "zdot"), ("nu", "nudot")), "nu_bar(z, nu) and its rate along (zdot, nudot).", "SPEC §5, §8"),
        rate_kernel("input_transform_closed_form_rate", "input_transform_closed_form", (z, ZDOT, NU, NUDOT, P),
              (("u", (6,), "ubar(z, nu)"), ("rank_margin", (2,), "rank margins of the solve")),
              (("z", "zdot"), ("nu", "nudot")), "ubar(z, nu) in closed form and its rate along (zdot, nudot).",
              "SPEC §5, §8", "z_domain", differentiated=("u",)),
        rate_kernel("nu_cl_rate", "nu_cl", (X, XDOT, JETS, JETS_DOT, P, gains), (("nu", (6,), "nu_cl"),),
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
