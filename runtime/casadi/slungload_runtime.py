"""Hand-written part of the CasADi backend: the composite kernels as CasADi expressions.

The emitter copies this file verbatim after the generated kernels of
``generated/slungload_casadi.py``, from the line after the end of this preamble: the import below
only lets the file be read (and linted) on its own, where the generated names are not defined.
ubar is the generated closed form (derive/transforms.py), as in the other backends; CasADi functions
have no status, so the rank check of the C and NumPy backends is left to the caller (rank_margin).
"""

import casadi

from slungload_casadi import (  # noqa: F401  (the generated module's names; see above)
    GAINS_K_R, JETS_D1, JETS_WIDTH, P_L1, P_L2, U_U1, U_U2, ZBAR_R1, ZBAR_R2, Z_P, Z_P1, Z_P2, Z_SIZE,
    closed_loop_input_closed_form, closed_loop_input_rejecting_closed_form, input_transform_closed_form,
    input_transform_closed_form_rate, nu_cl_rate, nu_rejecting_rate, rejection_flow, state_transform_rate,
    vector_field,
)
# --- end of the standalone preamble ---------------------------------------------------------------


def _input_transform(z, nu, P):
    """u = ubar(z, nu), the solution of B_R u = nu_bar - A_R (SPEC §5), in closed form."""
    return input_transform_closed_form(z, nu, P)[0]


def _closed_loop_input(z, jets, P, gains):
    """u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC §7), the three in one generated closed form."""
    return closed_loop_input_closed_form(z, jets, P, gains)[0]


def _closed_loop_input_rejecting(z, jets, dhat, dhat_rate, dhat_acc, P, gains):
    """The rejecting law u(t, z, dhat) = ubar(z, nu_rejecting(t, g(z), dhat)) (docs/math.md §12)."""
    return closed_loop_input_rejecting_closed_form(z, jets, dhat, dhat_rate, dhat_acc, P, gains)[0]


def _law_rate(z, zdot, jets, P, gains, dhat=None, dhat_rate=None, dhat_acc=None):
    """u_cl (dhat None) or the rejecting law (d d + r t + s t^2/2 (dhat, dhat_rate, dhat_acc)), and its rate along zdot (SPEC §8)."""
    x, xd = state_transform_rate(z, zdot, P)
    if dhat is None:
        nu, nud = nu_cl_rate(x, xd, jets[:JETS_WIDTH], jets[JETS_D1:], P, gains)
    else:
        nu, nud = nu_rejecting_rate(x, xd, jets[:JETS_WIDTH], jets[JETS_D1:], dhat, dhat_rate, dhat_acc, P, gains)
    u, _, ud = input_transform_closed_form_rate(z, zdot, nu, nud, P)
    return u, ud


def _closed_loop_input_rate(z, zdot, jets, P, gains):
    """u_cl and its rate along zdot: the forward-mode rate of the closed-form ubar (SPEC §8)."""
    return _law_rate(z, zdot, jets, P, gains)


def _closed_loop_input_rejecting_rate(z, zdot, jets, dhat, dhat_rate, dhat_acc, P, gains):
    """The rejecting law and its rate along zdot, d d + r t + s t^2/2 (dhat, dhat_rate, dhat_acc) (docs/math.md §12)."""
    return _law_rate(z, zdot, jets, P, gains, dhat, dhat_rate, dhat_acc)


def _attitude_input(zbar, jets, P, gains):
    """The attitude loop (SPEC §8): throttle U_i = n_i.u_cl,i / n_i.r_i and
    w_ri = r_i* x u_cl,i_dot/|u_cl,i| + k_r r_i x r_i*, with u_cl_dot along the actual flow."""
    return _attitude_law(zbar, jets, P, gains)


def _attitude_input_rejecting(zbar, jets, dhat, dhat_rate, dhat_acc, P, gains):
    """The attitude loop on the rejecting law (docs/math.md §12), d d + r t + s t^2/2 (dhat, dhat_rate, dhat_acc)."""
    return _attitude_law(zbar, jets, P, gains, dhat, dhat_rate, dhat_acc)


def _attitude_law(zbar, jets, P, gains, dhat=None, dhat_rate=None, dhat_acc=None):
    z = zbar[:Z_SIZE]
    r1, r2 = zbar[ZBAR_R1:ZBAR_R1 + 3], zbar[ZBAR_R2:ZBAR_R2 + 3]
    u = (_closed_loop_input(z, jets[:JETS_WIDTH], P, gains) if dhat is None
         else _closed_loop_input_rejecting(z, jets[:JETS_WIDTH], dhat, dhat_rate, dhat_acc, P, gains))
    n1 = (z[Z_P1:Z_P1 + 3] - z[Z_P:Z_P + 3]) / P[P_L1]
    n2 = (z[Z_P2:Z_P2 + 3] - z[Z_P:Z_P + 3]) / P[P_L2]
    u1, u2 = u[U_U1:U_U1 + 3], u[U_U2:U_U2 + 3]
    U1 = casadi.dot(n1, u1) / casadi.dot(n1, r1)
    U2 = casadi.dot(n2, u2) / casadi.dot(n2, r2)
    zd = vector_field(z, casadi.vertcat(U1 * r1, U2 * r2), P)  # the actual flow ...
    if dhat is not None:  # ... with the estimated disturbance's accelerations
        zd = zd + rejection_flow(z, dhat, P)
    _, ud = _law_rate(z, zd, jets, P, gains, dhat, dhat_rate, dhat_acc)
    norm1, norm2 = casadi.norm_2(u1), casadi.norm_2(u2)
    rs1, rs2 = u1 / norm1, u2 / norm2
    k_r = gains[GAINS_K_R]
    w1 = casadi.cross(rs1, ud[U_U1:U_U1 + 3]) / norm1 + k_r * casadi.cross(r1, rs1)
    w2 = casadi.cross(rs2, ud[U_U2:U_U2 + 3]) / norm2 + k_r * casadi.cross(r2, rs2)
    return casadi.vertcat(U1, U2, w1, w2), u, casadi.vertcat(rs1, rs2)
