/* Dense linear algebra of the input transformation (SPEC sec. 5): the least-squares solve of
 * B_R u = nu_bar - A_R by Householder QR, and two array helpers.  Hand-written; the emitter copies
 * this file verbatim into generated/slungload_kernels.c. */
#include "slungload_kernels.h"

#include <math.h>

int slungload_all_finite(const double *a, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(a[i])) return 0;
    return 1;
}

void slungload_fill_nan(double *a, int n)
{
    int i;
    for (i = 0; i < n; ++i) a[i] = NAN;
}

/* Householder QR of the SLUNGLOAD_R_ROWS x SLUNGLOAD_U_SIZE matrix B_R, in place: R above the
 * diagonal of B and in diag, the reflectors v_k below (v_k = column k from row k;
 * H_k = I - beta_k v_k v_k^T).  Returns SLUNGLOAD_SINGULAR when B is numerically rank-deficient
 * (min |R_kk| <= SLUNGLOAD_RANK_TOL max |R_kk|) or not finite. */
int slungload_qr_factor(double *B, double *diag, double *beta)
{
    const int m = SLUNGLOAD_R_ROWS, n = SLUNGLOAD_U_SIZE;
    double dmax = 0.0, dmin = HUGE_VAL;
    int i, j, k;
    for (k = 0; k < n; ++k) {
        double norm2 = 0.0, norm, alpha, akk = B[k * n + k];
        for (i = k; i < m; ++i) norm2 += B[i * n + k] * B[i * n + k];
        norm = sqrt(norm2);
        if (!(norm > 0.0) || !isfinite(norm)) return SLUNGLOAD_SINGULAR;
        alpha = akk > 0.0 ? -norm : norm;
        B[k * n + k] = akk - alpha;
        beta[k] = 1.0 / (norm2 + norm * fabs(akk)); /* 2 / |v|^2 */
        for (j = k + 1; j < n; ++j) {
            double s = 0.0;
            for (i = k; i < m; ++i) s += B[i * n + k] * B[i * n + j];
            s *= beta[k];
            for (i = k; i < m; ++i) B[i * n + j] -= s * B[i * n + k];
        }
        diag[k] = alpha;
        if (fabs(alpha) > dmax) dmax = fabs(alpha);
        if (fabs(alpha) < dmin) dmin = fabs(alpha);
    }
    return dmin > SLUNGLOAD_RANK_TOL * dmax ? SLUNGLOAD_OK : SLUNGLOAD_SINGULAR;
}

/* x = argmin |B x - r| with B factored by slungload_qr_factor; r (SLUNGLOAD_R_ROWS) is overwritten.
 * Returns SLUNGLOAD_SINGULAR (x NaN) when the solution is not finite. */
int slungload_qr_solve(const double *B, const double *diag, const double *beta, double *r, double *x)
{
    const int m = SLUNGLOAD_R_ROWS, n = SLUNGLOAD_U_SIZE;
    int i, j, k;
    for (k = 0; k < n; ++k) {
        double s = 0.0;
        for (i = k; i < m; ++i) s += B[i * n + k] * r[i];
        s *= beta[k];
        for (i = k; i < m; ++i) r[i] -= s * B[i * n + k];
    }
    for (k = n - 1; k >= 0; --k) {
        double s = r[k];
        for (j = k + 1; j < n; ++j) s -= B[k * n + j] * x[j];
        x[k] = s / diag[k];
    }
    if (slungload_all_finite(x, n)) return SLUNGLOAD_OK;
    slungload_fill_nan(x, n);
    return SLUNGLOAD_SINGULAR;
}
