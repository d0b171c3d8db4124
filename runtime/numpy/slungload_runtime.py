"""Hand-written part of the NumPy backend: the domain Z~, the rank check of ubar and the composite
kernels (SPEC §4, §5, §7, §8).

The emitter copies this file verbatim after the generated kernels of
``generated/slungload_kernels.py``, from the line after the end of this preamble: the import below
only lets the file be read (and linted) on its own, where the generated names are not defined.
"""

from numpy import arccos, pi  # noqa: F401
import numpy

from slungload_kernels import (  # noqa: F401  (the generated module's names; see above)
    ATTITUDE_UNDEFINED, DEGENERACY_TOL, GAINS_K_R, NOT_FINITE, OUTSIDE_DOMAIN, P_L1, P_L2, RANK_TOL, SINGULAR,
    U_U1, U_U2, ZBAR_R1, ZBAR_R2, Z_P, Z_P1, Z_P2, Z_SIZE, JETS_D1, JETS_WIDTH, closed_loop_input_closed_form,
    closed_loop_input_rejecting_closed_form, input_transform_closed_form, input_transform_closed_form_rate,
    nu_cl_rate, nu_rejecting_rate, rejection_flow, state_transform_rate, vector_field,
)
# --- end of the standalone preamble ---------------------------------------------------------------


def domain_failures(z):
    """The conditions of Z~ (SPEC §4) at z (..., 18), in order: ``[(name, failed, value)]``.

    The cable directions are ``(p_i - p)/|p_i - p|``; ``failed`` is a boolean batch mask and
    ``value`` the quantity the condition bounds.  The one Python statement of Z~:
    ``slungload_codegen.kernels.validate`` words its messages from it.
    """
    r1 = z[..., Z_P1:Z_P1 + 3] - z[..., Z_P:Z_P + 3]
    r2 = z[..., Z_P2:Z_P2 + 3] - z[..., Z_P:Z_P + 3]
    with numpy.errstate(all="ignore"):
        n1 = r1 / numpy.linalg.norm(r1, axis=-1)[..., None]
        n2 = r2 / numpy.linalg.norm(r2, axis=-1)[..., None]
        c = numpy.sum(n1 * n2, axis=-1)
        theta = arccos(numpy.clip(c, -1.0, 1.0))
        delta = numpy.hypot(n1[..., 0] - n2[..., 0], n1[..., 1] - n2[..., 1])
        return [
            ("delta", ~(delta > DEGENERACY_TOL), delta),
            ("theta", ~((theta > DEGENERACY_TOL) & (theta < pi / 4)), theta),
            ("n1.e3", ~(n1[..., 2] > 0), n1[..., 2]),
            ("n2.e3", ~(n2[..., 2] > 0), n2[..., 2]),
            ("n1.n2", ~(c > 0), c),
        ]


def domain_ok(z):
    """Z~ of SPEC §4 as a boolean batch mask (see :func:`domain_failures`)."""
    failed = [bad for _, bad, _ in domain_failures(z)]
    return ~numpy.logical_or.reduce(failed)


def _rank_checked(z, margin, *outputs):
    """The rank check of the closed-form solve (as runtime/c/composites.c): status SINGULAR where a
    rank_margin <= RANK_TOL^2 or an output is not finite, OUTSIDE_DOMAIN outside Z~; outputs NaN there."""
    with numpy.errstate(invalid="ignore"):
        ok = numpy.all(margin > RANK_TOL * RANK_TOL, axis=-1)
    for out in outputs:
        ok &= numpy.isfinite(out).all(axis=-1)
    status = numpy.where(ok, 0, SINGULAR).astype(numpy.int32)
    status = numpy.where(numpy.broadcast_to(domain_ok(z), status.shape), status, OUTSIDE_DOMAIN).astype(numpy.int32)
    bad = status != 0
    for out in outputs:
        out[bad] = numpy.nan
    return status


def _input_transform(z, nu, P):
    """u = ubar(z, nu), the solution of B_R u = nu_bar - A_R (SPEC §5), status OUTSIDE_DOMAIN outside Z~."""
    u, margin = input_transform_closed_form(z, nu, P)
    return u, _rank_checked(z, margin, u)


def _closed_loop_input(z, jets, P, gains):
    """u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC §7), the three in one generated closed form."""
    u, margin = closed_loop_input_closed_form(z, jets, P, gains)
    return u, _rank_checked(z, margin, u)


def _closed_loop_input_rejecting(z, jets, dhat, dhat_rate, dhat_acc, P, gains):
    """The rejecting law u(t, z, dhat) = ubar(z, nu_rejecting(t, g(z), dhat)) (docs/math.md §12), in one closed form."""
    u, margin = closed_loop_input_rejecting_closed_form(z, jets, dhat, dhat_rate, dhat_acc, P, gains)
    return u, _rank_checked(z, margin, u)


def _law_rate(z, zdot, jets, P, gains, dhat=None, dhat_rate=None, dhat_acc=None):
    """u_cl (dhat None) or the rejecting law (d d + r t + s t^2/2 (dhat, dhat_rate, dhat_acc)), and its rate along zdot: the
    forward-mode rate of the closed-form ubar along (zdot, the law's rate) (SPEC §8)."""
    x, xd = state_transform_rate(z, zdot, P)
    # the law reads (p*, ..., p*^(4)); its rate along time reads (p*^(1), ..., p*^(5))
    if dhat is None:
        nu, nud = nu_cl_rate(x, xd, jets[..., :JETS_WIDTH], jets[..., JETS_D1:], P, gains)
    else:
        nu, nud = nu_rejecting_rate(x, xd, jets[..., :JETS_WIDTH], jets[..., JETS_D1:], dhat, dhat_rate, dhat_acc, P, gains)
    u, margin, ud = input_transform_closed_form_rate(z, zdot, nu, nud, P)
    return u, ud, _rank_checked(z, margin, u, ud)


def _closed_loop_input_rate(z, zdot, jets, P, gains):
    """u_cl and its rate along zdot (SPEC §8)."""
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
    z = zbar[..., :Z_SIZE]
    r1, r2 = zbar[..., ZBAR_R1:ZBAR_R1 + 3], zbar[..., ZBAR_R2:ZBAR_R2 + 3]
    if dhat is None:
        u, status = _closed_loop_input(z, jets[..., :JETS_WIDTH], P, gains)
    else:
        u, status = _closed_loop_input_rejecting(z, jets[..., :JETS_WIDTH], dhat, dhat_rate, dhat_acc, P, gains)
    n1 = (z[..., Z_P1:Z_P1 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L1:P_L1 + 1]
    n2 = (z[..., Z_P2:Z_P2 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L2:P_L2 + 1]
    u1, u2 = u[..., U_U1:U_U1 + 3], u[..., U_U2:U_U2 + 3]
    nr1, nr2 = numpy.sum(n1 * r1, axis=-1), numpy.sum(n2 * r2, axis=-1)
    norm1, norm2 = numpy.linalg.norm(u1, axis=-1), numpy.linalg.norm(u2, axis=-1)
    undefined = ~((nr1 > 0) & (nr2 > 0) & (norm1 > 0) & (norm2 > 0))
    U1 = numpy.sum(n1 * u1, axis=-1) / nr1  # throttle U_i = n_i.u_cl,i / n_i.r_i
    U2 = numpy.sum(n2 * u2, axis=-1) / nr2
    forces = numpy.concatenate([U1[..., None] * r1, U2[..., None] * r2], axis=-1)
    zd = vector_field(z, forces, P)  # the actual flow ...
    if dhat is not None:  # ... with the estimated disturbance's accelerations
        zd = zd + rejection_flow(z, dhat, P)
    _, ud, status_d = _law_rate(z, zd, jets, P, gains, dhat, dhat_rate, dhat_acc)
    k_r = gains[..., GAINS_K_R:GAINS_K_R + 1]
    rs1, rs2 = u1 / norm1[..., None], u2 / norm2[..., None]
    w1 = numpy.cross(rs1, ud[..., U_U1:U_U1 + 3]) / norm1[..., None] + k_r * numpy.cross(r1, rs1)
    w2 = numpy.cross(rs2, ud[..., U_U2:U_U2 + 3]) / norm2[..., None] + k_r * numpy.cross(r2, rs2)
    v = numpy.concatenate([U1[..., None], U2[..., None], w1, w2], axis=-1)
    r_star = numpy.concatenate([rs1, rs2], axis=-1)
    status = numpy.where(status != 0, status, numpy.where(undefined, ATTITUDE_UNDEFINED, status_d))
    status = numpy.where((status == 0) & ~numpy.isfinite(v).all(axis=-1), NOT_FINITE, status)
    bad = status != 0
    for a in (v, u, r_star):
        a[bad] = numpy.nan
    return v, u, r_star, status
