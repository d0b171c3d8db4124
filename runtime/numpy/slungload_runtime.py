"""Hand-written part of the NumPy backend: the domain Z~, the solve of B_R u = r and the composite
kernels (SPEC §4, §5, §7, §8).

The emitter copies this file verbatim after the generated kernels of
``generated/slungload_kernels.py``, from the line after the end of this preamble: the import below
only lets the file be read (and linted) on its own, where the generated names are not defined.
"""

from numpy import arccos, pi  # noqa: F401
import numpy

from slungload_kernels import (  # noqa: F401  (the generated module's names; see above)
    ATTITUDE_UNDEFINED, DEGENERACY_TOL, GAINS_K_R, NOT_FINITE, OUTSIDE_DOMAIN, P_L1, P_L2, P_W1, P_W2, RANK_TOL,
    R_LOAD, R_PSI, R_TAU_N, R_THETA, SINGULAR,
    U_U1, U_U2, ZBAR_R1, ZBAR_R2, Z_P, Z_P1, Z_P2, Z_SIZE, JETS_D1, JETS_WIDTH, R_affine, nu_bar, nu_bar_rate,
    nu_cl, nu_cl_rate, R_affine_rate, state_transform, state_transform_rate, vector_field,
)
# --- end of the standalone preamble ---------------------------------------------------------------


def domain_failures(z):
    """The conditions of Z~ (SPEC §4) at z (..., 18), in order: ``[(name, failed, value)]``.

    The cable directions are ``(p_i - p)/|p_i - p|``; ``failed`` is a boolean batch mask and
    ``value`` the quantity the condition bounds.  The one Python statement of Z~:
    ``slungload_codegen.validate`` words its messages from it.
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


def _range_lu_factor(z, P, B):
    """As slungload_range_lu_factor (runtime/c/linalg.c), batched, operation for operation: M = Q^T B_R
    in the orthonormal basis Q = blockdiag([s t], [a b], 1, 1) of B_R's range, s, t = (n1 +- n2)/|.|,
    a = n1 x n2/|.|, b = n_N x a; LU with partial pivoting (the first row of largest |M_ik|).

    Returns ``(Q, M, inv_diag, piv, status)``: Q as (..., 4, 3) rows s, t, a, b; status SINGULAR where
    a pivot is 0 or not finite or min |U_kk| <= RANK_TOL max |U_kk|."""
    B = numpy.asarray(B, dtype=float)
    batch = numpy.broadcast_shapes(z.shape[:-1], P.shape[:-1], B.shape[:-2])
    z, P = numpy.broadcast_to(z, batch + z.shape[-1:]), numpy.broadcast_to(P, batch + P.shape[-1:])
    B = numpy.broadcast_to(B, batch + B.shape[-2:])
    if numpy.prod(batch, dtype=int) == 1:  # one state: the same operations on Python floats, ~10x faster
        return _range_lu_factor_one(z.reshape(-1).tolist(), P.reshape(-1).tolist(), B.reshape(8, 6).tolist(),
                                    batch)
    n1 = (z[..., Z_P1:Z_P1 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L1:P_L1 + 1]
    n2 = (z[..., Z_P2:Z_P2 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L2:P_L2 + 1]
    s, t = n1 + n2, n1 - n2
    nN = P[..., P_W1:P_W1 + 1] * n1 + P[..., P_W2:P_W2 + 1] * n2
    a = numpy.stack([n1[..., 1] * n2[..., 2] - n1[..., 2] * n2[..., 1], n1[..., 2] * n2[..., 0] - n1[..., 0] * n2[..., 2],
                     n1[..., 0] * n2[..., 1] - n1[..., 1] * n2[..., 0]], axis=-1)

    def inv_norm(v):
        return 1.0 / numpy.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])

    s, t, nN, a = (v * inv_norm(v)[..., None] for v in (s, t, nN, a))
    b = numpy.stack([nN[..., 1] * a[..., 2] - nN[..., 2] * a[..., 1], nN[..., 2] * a[..., 0] - nN[..., 0] * a[..., 2],
                     nN[..., 0] * a[..., 1] - nN[..., 1] * a[..., 0]], axis=-1)
    Q = numpy.stack([s, t, a, b], axis=-2)

    def rows(q, block):
        return (q[..., 0:1] * B[..., block, :] + q[..., 1:2] * B[..., block + 1, :]) + q[..., 2:3] * B[..., block + 2, :]

    M = numpy.stack([rows(s, R_LOAD), rows(t, R_LOAD), rows(a, R_TAU_N), rows(b, R_TAU_N), B[..., R_THETA, :],
                     B[..., R_PSI, :]], axis=-2).reshape((-1, 6, 6)).copy()
    m = M.shape[0]
    every = numpy.arange(m)
    n = M.shape[-1]
    inv_diag = numpy.empty((m, n))
    piv = numpy.empty((m, n), dtype=numpy.intp)
    ok = numpy.ones(m, dtype=bool)
    umax, umin = numpy.zeros(m), numpy.full(m, numpy.inf)
    with numpy.errstate(all="ignore"):
        for k in range(n):
            col = numpy.abs(M[:, k:, k])
            p = k + numpy.argmax(numpy.where(numpy.isnan(col), -numpy.inf, col), axis=-1)  # NaN never wins, as in C
            piv[:, k] = p
            row_k, row_p = M[every, k, :].copy(), M[every, p, :].copy()
            M[every, p, :] = row_k
            M[every, k, :] = row_p
            big = numpy.abs(M[:, k, k])
            ok &= (big > 0.0) & numpy.isfinite(big)
            umax, umin = numpy.maximum(umax, big), numpy.minimum(umin, big)
            inv = 1.0 / M[:, k, k]
            inv_diag[:, k] = inv
            lower = M[:, k + 1:, k] * inv[:, None]
            M[:, k + 1:, k] = lower
            M[:, k + 1:, k + 1:] -= lower[:, :, None] * M[:, k, None, k + 1:]
    ok &= umin > RANK_TOL * umax
    status = numpy.where(ok, 0, SINGULAR).astype(numpy.int32).reshape(batch)
    shape = batch + (n,)
    return (Q, M.reshape(batch + (n, n)), inv_diag.reshape(shape), piv.reshape(shape), status)


def _range_lu_factor_one(z, P, B, batch):
    """:func:`_range_lu_factor` of one state on Python floats (lists), in the C's order of operations."""
    import math

    n1 = [(z[Z_P1 + i] - z[Z_P + i]) / P[P_L1] for i in range(3)]
    n2 = [(z[Z_P2 + i] - z[Z_P + i]) / P[P_L2] for i in range(3)]

    def unit(v):
        inv = 1.0 / math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        return [v[0] * inv, v[1] * inv, v[2] * inv]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    with numpy.errstate(all="ignore"):
        try:
            s = unit([n1[i] + n2[i] for i in range(3)])
            t = unit([n1[i] - n2[i] for i in range(3)])
            nN = unit([P[P_W1] * n1[i] + P[P_W2] * n2[i] for i in range(3)])
            a = unit(cross(n1, n2))
        except (ZeroDivisionError, ValueError):  # a zero or non-finite norm: singular, as in C
            nan = [math.nan] * 3
            s = t = nN = a = nan
    b = cross(nN, a)

    def row(q, block):
        return [q[0] * B[block][j] + q[1] * B[block + 1][j] + q[2] * B[block + 2][j] for j in range(6)]

    M = [row(s, R_LOAD), row(t, R_LOAD), row(a, R_TAU_N), row(b, R_TAU_N), list(B[R_THETA]), list(B[R_PSI])]
    n = 6
    piv, inv_diag, ok = [0] * n, [math.nan] * n, True
    umax, umin = 0.0, math.inf
    for k in range(n):
        p, big = k, abs(M[k][k])
        for i in range(k + 1, n):
            if abs(M[i][k]) > big:
                big, p = abs(M[i][k]), i
        piv[k] = p
        M[k], M[p] = M[p], M[k]
        if not (big > 0.0 and math.isfinite(big)):
            ok = False
            break
        umax, umin = max(umax, big), min(umin, big)
        inv = 1.0 / M[k][k]
        inv_diag[k] = inv
        for i in range(k + 1, n):
            low = M[i][k] * inv
            M[i][k] = low
            Mi, Mk = M[i], M[k]
            for j in range(k + 1, n):
                Mi[j] -= low * Mk[j]
    ok = ok and umin > RANK_TOL * umax
    shape = batch + (n,)
    return (numpy.array([s, t, a, b], dtype=float).reshape(batch + (4, 3)), numpy.array(M, dtype=float).reshape(batch + (n, n)),
            numpy.array(inv_diag, dtype=float).reshape(shape), numpy.array(piv, dtype=numpy.intp).reshape(shape),
            numpy.full(batch, 0 if ok else SINGULAR, dtype=numpy.int32))


def _range_lu_solve(factored, r):
    """u = M^-1 Q^T r from :func:`_range_lu_factor`, as slungload_range_lu_solve; status SINGULAR where
    the factorization failed or u is not finite (u NaN there)."""
    Q, M, inv_diag, piv, status = factored
    batch = numpy.broadcast_shapes(status.shape, r.shape[:-1])
    r = numpy.broadcast_to(r, batch + r.shape[-1:])
    Q, M = numpy.broadcast_to(Q, batch + Q.shape[-2:]), numpy.broadcast_to(M, batch + M.shape[-2:])
    inv_diag = numpy.broadcast_to(inv_diag, batch + inv_diag.shape[-1:])
    piv = numpy.broadcast_to(piv, batch + piv.shape[-1:])
    status = numpy.broadcast_to(status, batch)
    if numpy.prod(batch, dtype=int) == 1:  # one state: Python floats, in the C's order of operations
        return _range_lu_solve_one(Q.reshape(4, 3).tolist(), M.reshape(6, 6).tolist(), inv_diag.reshape(6).tolist(),
                                   piv.reshape(6).tolist(), int(status.reshape(-1)[0]), r.reshape(-1).tolist(), batch)

    def dot(q, block):
        return (q[..., 0] * r[..., block] + q[..., 1] * r[..., block + 1]) + q[..., 2] * r[..., block + 2]

    y = numpy.stack([dot(Q[..., 0, :], R_LOAD), dot(Q[..., 1, :], R_LOAD), dot(Q[..., 2, :], R_TAU_N),
                     dot(Q[..., 3, :], R_TAU_N), r[..., R_THETA], r[..., R_PSI]], axis=-1).reshape(-1, 6).copy()
    M, inv_diag, piv = M.reshape(-1, 6, 6), inv_diag.reshape(-1, 6), piv.reshape(-1, 6)
    m, n = y.shape
    every = numpy.arange(m)
    u = numpy.empty((m, n))
    with numpy.errstate(all="ignore"):
        for k in range(n):  # the row exchanges, in order, then L (its rows are in their final places)
            p = piv[:, k]
            yk, yp = y[every, k].copy(), y[every, p].copy()
            y[every, p] = yk
            y[every, k] = yp
        for k in range(n):
            y[:, k + 1:] -= M[:, k + 1:, k] * y[:, k:k + 1]
        for k in range(n - 1, -1, -1):
            acc = y[:, k].copy()
            for j in range(k + 1, n):
                acc -= M[:, k, j] * u[:, j]
            u[:, k] = acc * inv_diag[:, k]
    u = u.reshape(batch + (n,))
    status = numpy.where((status == 0) & numpy.isfinite(u).all(axis=-1), 0, SINGULAR).astype(numpy.int32)
    u[status != 0] = numpy.nan
    return u, status


def _range_lu_solve_one(Q, M, inv_diag, piv, status, r, batch):
    """:func:`_range_lu_solve` of one state on Python floats."""
    import math

    s, t, a, b = Q

    def dot(q, block):
        return q[0] * r[block] + q[1] * r[block + 1] + q[2] * r[block + 2]

    y = [dot(s, R_LOAD), dot(t, R_LOAD), dot(a, R_TAU_N), dot(b, R_TAU_N), r[R_THETA], r[R_PSI]]
    n = 6
    for k in range(n):
        p = piv[k]
        y[k], y[p] = y[p], y[k]
    for k in range(n):
        for i in range(k + 1, n):
            y[i] -= M[i][k] * y[k]
    u = [0.0] * n
    with numpy.errstate(all="ignore"):
        for k in range(n - 1, -1, -1):
            acc = y[k]
            for j in range(k + 1, n):
                acc -= M[k][j] * u[j]
            u[k] = acc * inv_diag[k]
    ok = status == 0 and all(math.isfinite(x) for x in u)
    out = numpy.array(u if ok else [math.nan] * n, dtype=float).reshape(batch + (n,))
    return out, numpy.full(batch, 0 if ok else SINGULAR, dtype=numpy.int32)


def _minus_matvec(r, Bd, u):
    """r - B_dot u, one column at a time (as the C loop)."""
    for j in range(Bd.shape[-1]):
        r = r - Bd[..., j] * u[..., None, j]
    return r


def _input_transform(z, nu, P):
    """u = argmin |B_R u - (nu_bar - A_R)| (SPEC §5), status OUTSIDE_DOMAIN outside Z~."""
    A_R, B_R = R_affine(z, P)
    u, status = _range_lu_solve(_range_lu_factor(z, P, B_R), nu_bar(z, nu, P) - A_R)
    outside = ~numpy.broadcast_to(domain_ok(z), status.shape)
    u[outside] = numpy.nan
    status[outside] = OUTSIDE_DOMAIN
    return u, status


def _closed_loop_input(z, jets, P, gains):
    """u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC §7)."""
    x = state_transform(z, P)
    return _input_transform(z, nu_cl(x, jets, P, gains), P)


def _closed_loop_input_rate(z, zdot, jets, P, gains):
    """u = B_R^+ r with r = nu_bar - A_R; differentiating B_R u = r: u_dot = B_R^+ (r_dot - B_R_dot u)."""
    x, xd = state_transform_rate(z, zdot, P)
    # the law reads (p*, ..., p*^(4)); its rate along time reads (p*^(1), ..., p*^(5))
    nu, nud = nu_cl_rate(x, xd, jets[..., :JETS_WIDTH], jets[..., JETS_D1:], P, gains)
    A, B, Ad, Bd = R_affine_rate(z, zdot, P)
    nb, nbd = nu_bar_rate(z, zdot, nu, nud, P)
    factored = _range_lu_factor(z, P, B)  # one factorization, two solves (as runtime/c/composites.c)
    u, status = _range_lu_solve(factored, nb - A)
    ud, status_d = _range_lu_solve(factored, _minus_matvec(nbd - Ad, Bd, u))
    status = numpy.where(status != 0, status, status_d)
    outside = ~numpy.broadcast_to(domain_ok(z), status.shape)
    status[outside] = OUTSIDE_DOMAIN
    bad = status != 0
    u[bad] = numpy.nan
    ud[bad] = numpy.nan
    return u, ud, status


def _attitude_input(zbar, jets, P, gains):
    """The attitude loop (SPEC §8): throttle U_i = n_i.u_cl,i / n_i.r_i and
    w_ri = r_i* x u_cl,i_dot/|u_cl,i| + k_r r_i x r_i*, with u_cl_dot along the actual flow."""
    z = zbar[..., :Z_SIZE]
    r1, r2 = zbar[..., ZBAR_R1:ZBAR_R1 + 3], zbar[..., ZBAR_R2:ZBAR_R2 + 3]
    u, status = _closed_loop_input(z, jets[..., :JETS_WIDTH], P, gains)
    n1 = (z[..., Z_P1:Z_P1 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L1:P_L1 + 1]
    n2 = (z[..., Z_P2:Z_P2 + 3] - z[..., Z_P:Z_P + 3]) / P[..., P_L2:P_L2 + 1]
    u1, u2 = u[..., U_U1:U_U1 + 3], u[..., U_U2:U_U2 + 3]
    nr1, nr2 = numpy.sum(n1 * r1, axis=-1), numpy.sum(n2 * r2, axis=-1)
    norm1, norm2 = numpy.linalg.norm(u1, axis=-1), numpy.linalg.norm(u2, axis=-1)
    undefined = ~((nr1 > 0) & (nr2 > 0) & (norm1 > 0) & (norm2 > 0))
    U1 = numpy.sum(n1 * u1, axis=-1) / nr1  # throttle U_i = n_i.u_cl,i / n_i.r_i
    U2 = numpy.sum(n2 * u2, axis=-1) / nr2
    forces = numpy.concatenate([U1[..., None] * r1, U2[..., None] * r2], axis=-1)
    zd = vector_field(z, forces, P)  # the actual flow
    _, ud, status_d = _closed_loop_input_rate(z, zd, jets, P, gains)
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
