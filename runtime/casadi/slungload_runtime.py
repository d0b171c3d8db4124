"""Hand-written part of the CasADi backend: the composite kernels as CasADi expressions.

The emitter copies this file verbatim after the generated kernels of
``generated/slungload_casadi.py``, from the line after the end of this preamble: the import below
only lets the file be read (and linted) on its own, where the generated names are not defined.
The solve of B_R u = nu_bar - A_R is the C backend's (runtime/c/linalg.c), operation for operation,
as CasADi expressions: B_R projected onto an orthonormal basis of its range, then LU with partial
pivoting (the pivot rows chosen with if_else); the normal equations would square cond(B_R) and differ
from the other backends by up to 5e-7 at valid states.
"""

import casadi

from slungload_casadi import (  # noqa: F401  (the generated module's names; see above)
    GAINS_K_R, JETS_D1, JETS_WIDTH, P_L1, P_L2, P_W1, P_W2, R_LOAD, R_PSI, R_TAU_N, R_THETA, U_U1, U_U2, ZBAR_R1,
    ZBAR_R2, Z_P, Z_P1, Z_P2, Z_SIZE, R_affine, R_affine_rate, nu_bar, nu_bar_rate, nu_cl, nu_cl_rate,
    state_transform, state_transform_rate, vector_field,
)
# --- end of the standalone preamble ---------------------------------------------------------------


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _unit(v):
    inv = 1.0 / casadi.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return [v[i] * inv for i in range(3)]


def _range_lu(z, P, B):
    """slungload_range_lu_factor (runtime/c/linalg.c) as CasADi expressions, operation for operation:
    M = Q^T B_R in the orthonormal basis Q = blockdiag([s t], [a b], 1, 1) of B_R's range, then LU
    with partial pivoting, the pivot row chosen with if_else (the first row of largest |M_ik|)."""
    n1 = [(z[Z_P1 + i] - z[Z_P + i]) / P[P_L1] for i in range(3)]
    n2 = [(z[Z_P2 + i] - z[Z_P + i]) / P[P_L2] for i in range(3)]
    s = _unit([n1[i] + n2[i] for i in range(3)])
    t = _unit([n1[i] - n2[i] for i in range(3)])
    nN = _unit([P[P_W1] * n1[i] + P[P_W2] * n2[i] for i in range(3)])
    a = _unit(_cross(n1, n2))
    b = _cross(nN, a)
    n = B.shape[1]

    def row(q, block, j):
        return q[0] * B[block, j] + q[1] * B[block + 1, j] + q[2] * B[block + 2, j]

    A = [[row(s, R_LOAD, j) for j in range(n)], [row(t, R_LOAD, j) for j in range(n)],
         [row(a, R_TAU_N, j) for j in range(n)], [row(b, R_TAU_N, j) for j in range(n)],
         [B[R_THETA, j] for j in range(n)], [B[R_PSI, j] for j in range(n)]]
    pivots, inv_diag = [], []
    for k in range(n):
        big, p = casadi.fabs(A[k][k]), k
        for i in range(k + 1, n):
            larger = casadi.fabs(A[i][k]) > big
            big = casadi.if_else(larger, casadi.fabs(A[i][k]), big)
            p = casadi.if_else(larger, i, p)
        top = list(A[k])
        for i in range(k + 1, n):  # exchange rows k and p (p == k: none)
            chosen = p == i
            for j in range(n):
                top[j], A[i][j] = casadi.if_else(chosen, A[i][j], top[j]), casadi.if_else(chosen, A[k][j], A[i][j])
        A[k] = top
        inv = 1.0 / A[k][k]
        for i in range(k + 1, n):
            low = A[i][k] * inv
            A[i][k] = low
            for j in range(k + 1, n):
                A[i][j] = A[i][j] - low * A[k][j]
        pivots.append(p)
        inv_diag.append(inv)
    return (s, t, a, b), A, inv_diag, pivots


def _range_lu_solve(factored, r):
    """u = M^-1 Q^T r from _range_lu, as slungload_range_lu_solve."""
    (s, t, a, b), A, inv_diag, pivots = factored
    n = len(inv_diag)

    def dot(q, block):
        return q[0] * r[block] + q[1] * r[block + 1] + q[2] * r[block + 2]

    y = [dot(s, R_LOAD), dot(t, R_LOAD), dot(a, R_TAU_N), dot(b, R_TAU_N), r[R_THETA], r[R_PSI]]
    for k in range(n):  # the row exchanges, in order, then L (its rows are in their final places)
        for i in range(k + 1, n):
            chosen = pivots[k] == i
            y[k], y[i] = casadi.if_else(chosen, y[i], y[k]), casadi.if_else(chosen, y[k], y[i])
    for k in range(n):
        for i in range(k + 1, n):
            y[i] = y[i] - A[i][k] * y[k]
    u = [None] * n
    for k in range(n - 1, -1, -1):
        acc = y[k]
        for j in range(k + 1, n):
            acc = acc - A[k][j] * u[j]
        u[k] = acc * inv_diag[k]
    return casadi.vertcat(*u)


def _input_transform(z, nu, P):
    """u = argmin |B_R u - (nu_bar - A_R)| (SPEC §5)."""
    A_R, B_R = R_affine(z, P)
    return _range_lu_solve(_range_lu(z, P, B_R), nu_bar(z, nu, P) - A_R)


def _closed_loop_input(z, jets, P, gains):
    """u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC §7)."""
    return _input_transform(z, nu_cl(state_transform(z, P), jets, P, gains), P)


def _closed_loop_input_rate(z, zdot, jets, P, gains):
    """u = B_R^+ r with r = nu_bar - A_R; differentiating B_R u = r: u_dot = B_R^+ (r_dot - B_R_dot u)."""
    x, xd = state_transform_rate(z, zdot, P)
    nu, nud = nu_cl_rate(x, xd, jets[:JETS_WIDTH], jets[JETS_D1:], P, gains)
    A, B, Ad, Bd = R_affine_rate(z, zdot, P)
    nb, nbd = nu_bar_rate(z, zdot, nu, nud, P)
    factored = _range_lu(z, P, B)  # one factorization, two solves (as runtime/c/composites.c)
    u = _range_lu_solve(factored, nb - A)
    rd = nbd - Ad
    rd = casadi.vertcat(*[_minus_row(rd[i], Bd, u, i) for i in range(rd.shape[0])])
    return u, _range_lu_solve(factored, rd)


def _minus_row(acc, Bd, u, i):
    """rd_i - sum_j Bd_ij u_j, one column at a time (as the C loop)."""
    for j in range(Bd.shape[1]):
        acc = acc - Bd[i, j] * u[j]
    return acc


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
