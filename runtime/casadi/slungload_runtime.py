"""Hand-written part of the CasADi backend: the composite kernels as CasADi expressions.

The emitter copies this file verbatim after the generated kernels of
``generated/slungload_casadi.py``, from the line after the end of this preamble: the import below
only lets the file be read (and linted) on its own, where the generated names are not defined.
The least-squares solve of B_R u = nu_bar - A_R is the C backend's Householder QR
(runtime/c/linalg.c), operation for operation, as CasADi expressions: the normal equations would
square cond(B_R) and differ from the other backends by up to 5e-7 at valid states.
"""

import casadi

from slungload_casadi import (  # noqa: F401  (the generated module's names; see above)
    GAINS_K_R, JETS_D1, JETS_WIDTH, P_L1, P_L2, U_U1, U_U2, ZBAR_R1, ZBAR_R2, Z_P, Z_P1, Z_P2, Z_SIZE, R_affine,
    R_affine_rate, nu_bar, nu_bar_rate, nu_cl, nu_cl_rate, state_transform, state_transform_rate, vector_field,
)
# --- end of the standalone preamble ---------------------------------------------------------------


def _qr(B):
    """Householder QR of B (m x n, m >= n) as in slungload_qr_factor: the reflectors below the
    diagonal and R above it (as lists of rows), R's diagonal and the reflectors' beta."""
    m, n = B.shape
    A = [[B[i, j] for j in range(n)] for i in range(m)]
    diag, beta = [], []
    for k in range(n):
        norm2 = 0
        for i in range(k, m):
            norm2 = norm2 + A[i][k] * A[i][k]
        norm = casadi.sqrt(norm2)
        akk = A[k][k]
        alpha = casadi.if_else(akk > 0, -norm, norm)
        A[k][k] = akk - alpha
        bk = 1.0 / (norm2 + norm * casadi.fabs(akk))  # 2 / |v|^2
        for j in range(k + 1, n):
            s = 0
            for i in range(k, m):
                s = s + A[i][k] * A[i][j]
            s = s * bk
            for i in range(k, m):
                A[i][j] = A[i][j] - s * A[i][k]
        diag.append(alpha)
        beta.append(bk)
    return A, diag, beta


def _qr_solve(factored, r):
    """x = argmin |B x - r| from _qr(B), as slungload_qr_solve."""
    A, diag, beta = factored
    m, n = len(A), len(diag)
    r = [r[i] for i in range(m)]
    for k in range(n):
        s = 0
        for i in range(k, m):
            s = s + A[i][k] * r[i]
        s = s * beta[k]
        for i in range(k, m):
            r[i] = r[i] - s * A[i][k]
    x = [None] * n
    for k in range(n - 1, -1, -1):
        s = r[k]
        for j in range(k + 1, n):
            s = s - A[k][j] * x[j]
        x[k] = s / diag[k]
    return casadi.vertcat(*x)


def _least_squares(B, r):
    """argmin |B x - r| for B of full column rank (SPEC §5)."""
    return _qr_solve(_qr(B), r)


def _input_transform(z, nu, P):
    """u = argmin |B_R u - (nu_bar - A_R)| (SPEC §5)."""
    A_R, B_R = R_affine(z, P)
    return _least_squares(B_R, nu_bar(z, nu, P) - A_R)


def _closed_loop_input(z, jets, P, gains):
    """u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC §7)."""
    return _input_transform(z, nu_cl(state_transform(z, P), jets, P, gains), P)


def _closed_loop_input_rate(z, zdot, jets, P, gains):
    """u = B_R^+ r with r = nu_bar - A_R; differentiating B_R u = r: u_dot = B_R^+ (r_dot - B_R_dot u)."""
    x, xd = state_transform_rate(z, zdot, P)
    nu, nud = nu_cl_rate(x, xd, jets[:JETS_WIDTH], jets[JETS_D1:], P, gains)
    A, B, Ad, Bd = R_affine_rate(z, zdot, P)
    nb, nbd = nu_bar_rate(z, zdot, nu, nud, P)
    factored = _qr(B)  # one factorization, two solves (as runtime/c/composites.c)
    u = _qr_solve(factored, nb - A)
    return u, _qr_solve(factored, nbd - Ad - casadi.mtimes(Bd, u))


def _attitude_input(zbar, jets, P, gains):
    """The attitude loop (SPEC §8): throttle U_i = n_i.u_cl,i / n_i.r_i and
    w_ri = r_i* x u_cl,i_dot/|u_cl,i| + k_r r_i x r_i*, with u_cl_dot along the actual flow."""
    z = zbar[:Z_SIZE]
    r1, r2 = zbar[ZBAR_R1:ZBAR_R1 + 3], zbar[ZBAR_R2:ZBAR_R2 + 3]
    u = _closed_loop_input(z, jets[:JETS_WIDTH], P, gains)
    n1 = (z[Z_P1:Z_P1 + 3] - z[Z_P:Z_P + 3]) / P[P_L1]
    n2 = (z[Z_P2:Z_P2 + 3] - z[Z_P:Z_P + 3]) / P[P_L2]
    u1, u2 = u[U_U1:U_U1 + 3], u[U_U2:U_U2 + 3]
    U1 = casadi.dot(n1, u1) / casadi.dot(n1, r1)
    U2 = casadi.dot(n2, u2) / casadi.dot(n2, r2)
    zd = vector_field(z, casadi.vertcat(U1 * r1, U2 * r2), P)  # the actual flow
    _, ud = _closed_loop_input_rate(z, zd, jets, P, gains)
    norm1, norm2 = casadi.norm_2(u1), casadi.norm_2(u2)
    rs1, rs2 = u1 / norm1, u2 / norm2
    k_r = gains[GAINS_K_R]
    w1 = casadi.cross(rs1, ud[U_U1:U_U1 + 3]) / norm1 + k_r * casadi.cross(r1, rs1)
    w2 = casadi.cross(rs2, ud[U_U2:U_U2 + 3]) / norm2 + k_r * casadi.cross(r2, rs2)
    return casadi.vertcat(U1, U2, w1, w2), u, casadi.vertcat(rs1, rs2)
