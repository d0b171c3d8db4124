/* The composite kernels: chains of generated kernels and a least-squares solve (SPEC sec. 5, 7, 8).
 * Hand-written; the emitter copies this file verbatim into generated/slungload_kernels.c.  Their
 * prototypes, documentation and batch versions are generated from the IR (derive/kernels.py, whose
 * `uses` lists the kernels each one chains). */
#include "slungload_kernels.h"

#include <math.h>

#define SLUNGLOAD_B_SIZE (SLUNGLOAD_R_ROWS * SLUNGLOAD_U_SIZE)

/* u = B_R^+ (nu_bar - A_R) on Z~, z already checked (SPEC sec. 5) */
static int input_transform_in_domain(const double *z, const double *nu, const double *P, double *u)
{
    double A_R[SLUNGLOAD_R_ROWS], B_R[SLUNGLOAD_B_SIZE], nb[SLUNGLOAD_R_ROWS];
    slungload_range_lu f;
    int i, s;
    slungload_R_affine(z, P, A_R, B_R);
    slungload_nu_bar(z, nu, P, nb);
    for (i = 0; i < SLUNGLOAD_R_ROWS; ++i) nb[i] -= A_R[i];
    s = slungload_range_lu_factor(z, P, B_R, &f);
    if (s == SLUNGLOAD_OK) return slungload_range_lu_solve(&f, nb, u);
    slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
    return s;
}

/* u = argmin |B_R u - (nu_bar - A_R)| (SPEC sec. 5) */
int slungload_input_transform(const double *z, const double *nu, const double *P, double *u)
{
    const int s = slungload_check_domain(z, P);
    if (s == SLUNGLOAD_OK) return input_transform_in_domain(z, nu, P, u);
    slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
    return s;
}

/* u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC sec. 7) */
int slungload_closed_loop_input(const double *z, const double *jets, const double *P, const double *gains, double *u)
{
    double x[SLUNGLOAD_X_SIZE], nu[SLUNGLOAD_NU_SIZE];
    int s = slungload_check_domain(z, P);
    if (s != SLUNGLOAD_OK) {
        slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
        return s;
    }
    slungload_state_transform(z, P, x);
    slungload_nu_cl(x, jets, P, gains, nu);
    return input_transform_in_domain(z, nu, P, u);
}

/* u_cl and its rate along zdot: u = B_R^+ r, r = nu_bar - A_R; differentiating B_R u = r gives
 * u_dot = B_R^+ (r_dot - B_R_dot u), whose right side is in B_R's range too (SPEC sec. 8) */
int slungload_closed_loop_input_rate(const double *z, const double *zdot, const double *jets, const double *P,
                                     const double *gains, double *u, double *u_dot)
{
    double x[SLUNGLOAD_X_SIZE], xd[SLUNGLOAD_X_SIZE], nu[SLUNGLOAD_NU_SIZE], nud[SLUNGLOAD_NU_SIZE];
    double A[SLUNGLOAD_R_ROWS], B[SLUNGLOAD_B_SIZE], Ad[SLUNGLOAD_R_ROWS], Bd[SLUNGLOAD_B_SIZE];
    double nb[SLUNGLOAD_R_ROWS], nbd[SLUNGLOAD_R_ROWS];
    slungload_range_lu f;
    int i, j, s = slungload_check_domain(z, P);
    if (s == SLUNGLOAD_OK) {
        slungload_state_transform_rate(z, zdot, P, x, xd);
        /* the law reads (p*, ..., p*^(4)); its rate along time reads (p*^(1), ..., p*^(5)) */
        slungload_nu_cl_rate(x, xd, jets, jets + SLUNGLOAD_JETS_D1, P, gains, nu, nud);
        slungload_R_affine_rate(z, zdot, P, A, B, Ad, Bd);
        slungload_nu_bar_rate(z, zdot, nu, nud, P, nb, nbd);
        for (i = 0; i < SLUNGLOAD_R_ROWS; ++i) nb[i] -= A[i];
        s = slungload_range_lu_factor(z, P, B, &f);
        if (s == SLUNGLOAD_OK) s = slungload_range_lu_solve(&f, nb, u);
        if (s == SLUNGLOAD_OK) {
            for (i = 0; i < SLUNGLOAD_R_ROWS; ++i) {
                nbd[i] -= Ad[i];
                for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) nbd[i] -= Bd[i * SLUNGLOAD_U_SIZE + j] * u[j];
            }
            s = slungload_range_lu_solve(&f, nbd, u_dot);
        }
        if (s == SLUNGLOAD_OK) return s;
    }
    slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
    slungload_fill_nan(u_dot, SLUNGLOAD_U_SIZE);
    return s;
}

/* The attitude loop (SPEC sec. 8): throttle U_i = n_i.u_cl,i / n_i.r_i and
 * w_ri = w_ri* + k_r r_i x r_i*, with r_i* = u_cl,i/|u_cl,i| and w_ri* = r_i* x u_cl,i_dot/|u_cl,i|
 * from the exact rate of u_cl along the actual flow zdot = Z(z, (U1 r1, U2 r2)). */
int slungload_attitude_input(const double *zbar, const double *jets, const double *P, const double *gains, double *v,
                             double *u, double *r_star)
{
    double ua[SLUNGLOAD_U_SIZE], zd[SLUNGLOAD_Z_SIZE], ud[SLUNGLOAD_U_SIZE];
    int i, j, s = slungload_closed_loop_input(zbar, jets, P, gains, u);
    const double k_r = gains[SLUNGLOAD_GAINS_K_R];
    for (i = 0; s == SLUNGLOAD_OK && i < 2; ++i) {
        const double *r = zbar + SLUNGLOAD_ZBAR_R1 + 3 * i;
        const double *ui = u + SLUNGLOAD_U_U1 + 3 * i;
        double nr = 0.0, nu = 0.0, uu = 0.0;
        for (j = 0; j < 3; ++j) {
            const double n = (zbar[SLUNGLOAD_ZBAR_P1 + 3 * i + j] - zbar[SLUNGLOAD_ZBAR_P + j]) / P[SLUNGLOAD_P_L1 + i];
            nr += n * r[j];
            nu += n * ui[j];
            uu += ui[j] * ui[j];
        }
        if (!(nr > 0.0) || !(uu > 0.0)) s = SLUNGLOAD_ATTITUDE_UNDEFINED;
        v[SLUNGLOAD_V_U1 + i] = nu / nr; /* throttle U_i = n_i.u_cl,i / n_i.r_i */
        for (j = 0; j < 3; ++j) ua[SLUNGLOAD_U_U1 + 3 * i + j] = v[SLUNGLOAD_V_U1 + i] * r[j];
    }
    if (s == SLUNGLOAD_OK) {
        slungload_vector_field(zbar, ua, P, zd); /* the actual flow */
        s = slungload_closed_loop_input_rate(zbar, zd, jets, P, gains, u, ud);
    }
    for (i = 0; s == SLUNGLOAD_OK && i < 2; ++i) {
        const double *r = zbar + SLUNGLOAD_ZBAR_R1 + 3 * i, *ui = u + SLUNGLOAD_U_U1 + 3 * i;
        const double *udi = ud + SLUNGLOAD_U_U1 + 3 * i;
        const double norm = sqrt(ui[0] * ui[0] + ui[1] * ui[1] + ui[2] * ui[2]);
        double rs[3], *w = v + SLUNGLOAD_V_OMEGA_R1 + 3 * i;
        for (j = 0; j < 3; ++j) rs[j] = ui[j] / norm;
        /* w* = r* x u_dot / |u|;  w = w* + k_r r x r* */
        w[0] = (rs[1] * udi[2] - rs[2] * udi[1]) / norm + k_r * (r[1] * rs[2] - r[2] * rs[1]);
        w[1] = (rs[2] * udi[0] - rs[0] * udi[2]) / norm + k_r * (r[2] * rs[0] - r[0] * rs[2]);
        w[2] = (rs[0] * udi[1] - rs[1] * udi[0]) / norm + k_r * (r[0] * rs[1] - r[1] * rs[0]);
        for (j = 0; j < 3; ++j) r_star[3 * i + j] = rs[j];
    }
    if (s == SLUNGLOAD_OK && slungload_all_finite(v, SLUNGLOAD_V_SIZE)) return s;
    slungload_fill_nan(v, SLUNGLOAD_V_SIZE);
    slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
    slungload_fill_nan(r_star, 2 * 3);
    return s == SLUNGLOAD_OK ? SLUNGLOAD_NOT_FINITE : s;
}
