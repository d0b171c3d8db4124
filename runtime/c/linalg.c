/* Dense linear algebra of the input transformation (SPEC sec. 5): the solve of B_R u = nu_bar - A_R
 * in an orthonormal basis of B_R's range, and two array helpers.  Hand-written; the emitter copies
 * this file verbatim into generated/slungload_kernels.c. */
#include "slungload_kernels.h"

#include <math.h>

/* Every entry finite: a - a is +0 for a finite a and NaN for inf or NaN, so the sum of those is 0
 * exactly when all are finite.  Four sums and no branch per entry: 4x faster than isfinite() entry by
 * entry on 48 entries (the checked kernels run it on their inputs and outputs).  Needs IEEE
 * arithmetic: -ffast-math would fold a - a to 0. */
int slungload_all_finite(const double *a, int n)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += a[i] - a[i];
        s1 += a[i + 1] - a[i + 1];
        s2 += a[i + 2] - a[i + 2];
        s3 += a[i + 3] - a[i + 3];
    }
    for (; i < n; ++i) s0 += a[i] - a[i];
    return (s0 + s1) + (s2 + s3) == 0.0;
}

void slungload_fill_nan(double *a, int n)
{
    int i;
    for (i = 0; i < n; ++i) a[i] = NAN;
}

/* The solve of the input transformation (SPEC sec. 5): B_R u = r, with r in the range of B_R
 * (exactly, on Z~).  That range is spanned by the orthonormal columns of
 *     Q = blockdiag([s t], [a b], 1, 1)   (R_ROWS x U_SIZE),
 * s, t = (n1 +- n2)/|n1 +- n2| (the cable plane: R's load block lies in span{n1, n2}),
 * a = n1 x n2/|n1 x n2| and b = n_N x a (the plane normal to n_N: R's tau_N block), and the rows of
 * theta^(2) and psi^(2).  So B_R = Q M with M = Q^T B_R (6 x 6), M has the singular values of B_R,
 * and u = M^-1 Q^T r: the least-squares solution, exactly.  M is factored by LU with partial
 * pivoting (the first row of largest |M_ik| is the pivot); L's multipliers overwrite M below the
 * diagonal, U above it, with U's diagonal as reciprocals in inv_diag.  Returns SLUNGLOAD_SINGULAR
 * when M is numerically rank-deficient (min |U_kk| <= SLUNGLOAD_RANK_TOL max |U_kk|) or not
 * finite.  The NumPy and CasADi runtimes do the same operations in the same order. */
int slungload_range_lu_factor(const double *z, const double *P, const double *B, slungload_range_lu *f)
{
    const int n = SLUNGLOAD_U_SIZE;
    double n1[3], n2[3], nN[3], ss = 0.0, tt = 0.0, NN = 0.0, aa = 0.0, *s = f->Q, *t = f->Q + 3, *a = f->Q + 6,
                                                                           *b = f->Q + 9, *M = f->M;
    double umax = 0.0, umin = HUGE_VAL;
    int i, j, k;
    for (i = 0; i < 3; ++i) {
        n1[i] = (z[SLUNGLOAD_Z_P1 + i] - z[SLUNGLOAD_Z_P + i]) / P[SLUNGLOAD_P_L1];
        n2[i] = (z[SLUNGLOAD_Z_P2 + i] - z[SLUNGLOAD_Z_P + i]) / P[SLUNGLOAD_P_L2];
        s[i] = n1[i] + n2[i];
        t[i] = n1[i] - n2[i];
        nN[i] = P[SLUNGLOAD_P_W1] * n1[i] + P[SLUNGLOAD_P_W2] * n2[i];
        ss += s[i] * s[i];
        tt += t[i] * t[i];
        NN += nN[i] * nN[i];
    }
    a[0] = n1[1] * n2[2] - n1[2] * n2[1];
    a[1] = n1[2] * n2[0] - n1[0] * n2[2];
    a[2] = n1[0] * n2[1] - n1[1] * n2[0];
    for (i = 0; i < 3; ++i) aa += a[i] * a[i];
    ss = 1.0 / sqrt(ss);
    tt = 1.0 / sqrt(tt);
    NN = 1.0 / sqrt(NN);
    aa = 1.0 / sqrt(aa);
    for (i = 0; i < 3; ++i) {
        s[i] *= ss;
        t[i] *= tt;
        nN[i] *= NN;
        a[i] *= aa;
    }
    b[0] = nN[1] * a[2] - nN[2] * a[1];
    b[1] = nN[2] * a[0] - nN[0] * a[2];
    b[2] = nN[0] * a[1] - nN[1] * a[0];
    for (j = 0; j < n; ++j) {
        const double *L = B + SLUNGLOAD_R_LOAD * n + j, *T = B + SLUNGLOAD_R_TAU_N * n + j;
        M[0 * n + j] = s[0] * L[0] + s[1] * L[n] + s[2] * L[2 * n];
        M[1 * n + j] = t[0] * L[0] + t[1] * L[n] + t[2] * L[2 * n];
        M[2 * n + j] = a[0] * T[0] + a[1] * T[n] + a[2] * T[2 * n];
        M[3 * n + j] = b[0] * T[0] + b[1] * T[n] + b[2] * T[2 * n];
        M[4 * n + j] = B[SLUNGLOAD_R_THETA * n + j];
        M[5 * n + j] = B[SLUNGLOAD_R_PSI * n + j];
    }
    for (k = 0; k < n; ++k) {
        int p = k;
        double big = fabs(M[k * n + k]), inv;
        for (i = k + 1; i < n; ++i)
            if (fabs(M[i * n + k]) > big) {
                big = fabs(M[i * n + k]);
                p = i;
            }
        f->piv[k] = p;
        if (p != k)
            for (j = 0; j < n; ++j) {
                const double tmp = M[k * n + j];
                M[k * n + j] = M[p * n + j];
                M[p * n + j] = tmp;
            }
        if (!(big > 0.0) || !isfinite(big)) return SLUNGLOAD_SINGULAR;
        if (big > umax) umax = big;
        if (big < umin) umin = big;
        inv = 1.0 / M[k * n + k];
        f->inv_diag[k] = inv;
        for (i = k + 1; i < n; ++i) {
            const double l = M[i * n + k] * inv;
            M[i * n + k] = l;
            for (j = k + 1; j < n; ++j) M[i * n + j] -= l * M[k * n + j];
        }
    }
    return umin > SLUNGLOAD_RANK_TOL * umax ? SLUNGLOAD_OK : SLUNGLOAD_SINGULAR;
}

/* u = M^-1 Q^T r from slungload_range_lu_factor; r has SLUNGLOAD_R_ROWS entries.  Returns
 * SLUNGLOAD_SINGULAR (u NaN) when the solution is not finite. */
int slungload_range_lu_solve(const slungload_range_lu *f, const double *r, double *u)
{
    const int n = SLUNGLOAD_U_SIZE;
    const double *s = f->Q, *t = f->Q + 3, *a = f->Q + 6, *b = f->Q + 9, *M = f->M;
    const double *L = r + SLUNGLOAD_R_LOAD, *T = r + SLUNGLOAD_R_TAU_N;
    double y[SLUNGLOAD_U_SIZE];
    int i, j, k;
    y[0] = s[0] * L[0] + s[1] * L[1] + s[2] * L[2];
    y[1] = t[0] * L[0] + t[1] * L[1] + t[2] * L[2];
    y[2] = a[0] * T[0] + a[1] * T[1] + a[2] * T[2];
    y[3] = b[0] * T[0] + b[1] * T[1] + b[2] * T[2];
    y[4] = r[SLUNGLOAD_R_THETA];
    y[5] = r[SLUNGLOAD_R_PSI];
    for (k = 0; k < n; ++k) { /* the row exchanges, in order, then L (its rows are in their final places) */
        const int p = f->piv[k];
        if (p != k) {
            const double tmp = y[k];
            y[k] = y[p];
            y[p] = tmp;
        }
    }
    for (k = 0; k < n; ++k)
        for (i = k + 1; i < n; ++i) y[i] -= M[i * n + k] * y[k];
    for (k = n - 1; k >= 0; --k) {
        double acc = y[k];
        for (j = k + 1; j < n; ++j) acc -= M[k * n + j] * u[j];
        u[k] = acc * f->inv_diag[k];
    }
    if (slungload_all_finite(u, n)) return SLUNGLOAD_OK;
    slungload_fill_nan(u, n);
    return SLUNGLOAD_SINGULAR;
}
