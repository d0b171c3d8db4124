/* The constraint manifold (SPEC sec. 2), the controller domain Z~ (SPEC sec. 4) and the projection
 * onto the manifold.  Hand-written; the emitter copies this file verbatim into
 * generated/slungload_kernels.c.  The one C implementation of these checks: the composite kernels
 * and the steppers call it; slungload_codegen/kernels/validate.py states the same conditions in Python. */
#include "slungload_kernels.h"

#include <math.h>

#define SLUNGLOAD_COS_QUARTER_PI 0.70710678118654752440

int slungload_check_domain(const double *z, const double *P)
{
    /* theta = acos(n1.n2) is not computed: theta < pi/4 <=> c > cos(pi/4), and
     * theta > SLUNGLOAD_DEGENERACY_TOL <=> c < cos(SLUNGLOAD_DEGENERACY_TOL). */
    double r[2][3], inv[2], c = 0.0, dx, dy;
    int i, j;
    (void)P;
    if (!slungload_all_finite(z, SLUNGLOAD_Z_SIZE)) return SLUNGLOAD_NOT_FINITE;
    for (i = 0; i < 2; ++i) {
        double n2 = 0.0;
        for (j = 0; j < 3; ++j) {
            r[i][j] = z[SLUNGLOAD_Z_P1 + 3 * i + j] - z[SLUNGLOAD_Z_P + j];
            n2 += r[i][j] * r[i][j];
        }
        if (!(n2 > 0.0)) return SLUNGLOAD_OUTSIDE_DOMAIN;
        inv[i] = 1.0 / sqrt(n2);
    }
    for (j = 0; j < 3; ++j) c += r[0][j] * r[1][j];
    c *= inv[0] * inv[1];
    dx = r[0][0] * inv[0] - r[1][0] * inv[1];
    dy = r[0][1] * inv[0] - r[1][1] * inv[1];
    if (!(dx * dx + dy * dy > SLUNGLOAD_DEGENERACY_TOL * SLUNGLOAD_DEGENERACY_TOL)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    if (!(c < cos(SLUNGLOAD_DEGENERACY_TOL) && c > SLUNGLOAD_COS_QUARTER_PI)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    if (!(r[0][2] > 0.0 && r[1][2] > 0.0)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    return SLUNGLOAD_OK;
}

int slungload_check_transformed(const double *x, double theta_max)
{
    /* stricter than the tolerance by a relative 1e-9: the C check never accepts what
     * slungload_codegen/kernels/validate.py:transformed_state_violation refuses */
    const double n = sqrt(x[SLUNGLOAD_X_N] * x[SLUNGLOAD_X_N] + x[SLUNGLOAD_X_N + 1] * x[SLUNGLOAD_X_N + 1] +
                          x[SLUNGLOAD_X_N + 2] * x[SLUNGLOAD_X_N + 2]);
    const double theta = x[SLUNGLOAD_X_THETA];
    if (!(fabs(n - 1.0) <= SLUNGLOAD_MANIFOLD_TOL * (1.0 - 1e-9))) return SLUNGLOAD_OUTSIDE_DOMAIN;
    if (!(theta > 0.0 && theta < theta_max)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    return SLUNGLOAD_OK;
}

int slungload_check_state(const double *z, const double *P)
{
    int i, j;
    if (!slungload_all_finite(z, SLUNGLOAD_Z_SIZE)) return SLUNGLOAD_NOT_FINITE;
    for (i = 0; i < 2; ++i) {
        const double l = P[SLUNGLOAD_P_L1 + i];
        double r[3], dv[3], dist, radial = 0.0, dvnorm = 0.0, s = 1.0;
        for (j = 0; j < 3; ++j) {
            r[j] = z[SLUNGLOAD_Z_P1 + 3 * i + j] - z[SLUNGLOAD_Z_P + j];
            dv[j] = z[SLUNGLOAD_Z_V1 + 3 * i + j] - z[SLUNGLOAD_Z_V + j];
            if (fabs(dv[j]) > s) s = fabs(dv[j]);
        }
        dist = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        /* (v_i - v).(p_i - p) = 0 relative to max(1, |v_i - v|), with dv scaled by s first so that a
         * huge velocity cannot overflow the bound to inf */
        for (j = 0; j < 3; ++j) {
            dv[j] /= s;
            radial += r[j] * dv[j];
            dvnorm += dv[j] * dv[j];
        }
        dvnorm = sqrt(dvnorm);
        if (!(fabs(dist - l) <= SLUNGLOAD_MANIFOLD_TOL * l)) return SLUNGLOAD_OFF_MANIFOLD;
        if (!(fabs(radial) <= SLUNGLOAD_MANIFOLD_TOL * l * (dvnorm > 1.0 / s ? dvnorm : 1.0 / s)))
            return SLUNGLOAD_OFF_MANIFOLD;
    }
    return slungload_check_domain(z, P);
}

void slungload_project(const double *z, const double *P, double *out)
{
    const double both[2] = {1.0, 1.0};
    slungload_project_cables(z, P, both, out);
}

void slungload_project_cables(const double *z, const double *P, const double *cables, double *out)
{
    int i, j;
    for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) out[j] = z[j];
    for (i = 0; i < 2; ++i) {
        const double l = P[SLUNGLOAD_P_L1 + i];
        double r[3], dv[3], dist, radial = 0.0;
        if (cables[i] == 0.0) continue;
        for (j = 0; j < 3; ++j) {
            r[j] = z[SLUNGLOAD_Z_P1 + 3 * i + j] - z[SLUNGLOAD_Z_P + j];
            dv[j] = z[SLUNGLOAD_Z_V1 + 3 * i + j] - z[SLUNGLOAD_Z_V + j];
        }
        dist = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        for (j = 0; j < 3; ++j) r[j] /= dist; /* n_i */
        for (j = 0; j < 3; ++j) radial += r[j] * dv[j];
        for (j = 0; j < 3; ++j) {
            out[SLUNGLOAD_Z_P1 + 3 * i + j] = z[SLUNGLOAD_Z_P + j] + l * r[j];
            out[SLUNGLOAD_Z_V1 + 3 * i + j] = z[SLUNGLOAD_Z_V + j] + (l / dist) * (dv[j] - r[j] * radial);
        }
    }
}
