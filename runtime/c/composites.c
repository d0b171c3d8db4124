/* The composite kernels: chains of generated kernels and the rank check of ubar (SPEC sec. 5, 7, 8).
 * Hand-written; the emitter copies this file verbatim into generated/slungload_kernels.c.  Their
 * prototypes, documentation and batch versions are generated from the IR (derive/kernels.py, whose
 * `uses` lists the kernels each one chains). */
#include "slungload_kernels.h"

#include <math.h>
#include <stddef.h>

/* The rank check of the closed-form solve: B_R is singular where the rows of either 2 x 2 block are
 * parallel to within SLUNGLOAD_RANK_TOL (rank_margin = sin^2 of their angle), or the solution is not
 * finite (SPEC sec. 5). */
static int rank_ok(const double *margin, const double *u)
{
    const double tol = SLUNGLOAD_RANK_TOL * SLUNGLOAD_RANK_TOL;
    return margin[0] > tol && margin[1] > tol && slungload_all_finite(u, SLUNGLOAD_U_SIZE);
}

/* rank_ok, and u_dot (NULL: none) finite: SLUNGLOAD_OK, else SLUNGLOAD_SINGULAR with u, u_dot NaN */
static int rank_checked(const double *margin, double *u, double *u_dot)
{
    if (rank_ok(margin, u) && (u_dot == NULL || slungload_all_finite(u_dot, SLUNGLOAD_U_SIZE))) return SLUNGLOAD_OK;
    slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
    if (u_dot != NULL) slungload_fill_nan(u_dot, SLUNGLOAD_U_SIZE);
    return SLUNGLOAD_SINGULAR;
}

/* u = ubar(z, nu), the solution of B_R u = nu_bar - A_R (SPEC sec. 5) */
int slungload_input_transform(const double *z, const double *nu, const double *P, double *u)
{
    double margin[2];
    const int s = slungload_check_domain(z, P);
    if (s != SLUNGLOAD_OK) {
        slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
        return s;
    }
    slungload_input_transform_closed_form(z, nu, P, u, margin);
    return rank_checked(margin, u, NULL);
}

/* u_cl(t, z) = ubar(z, nu_cl(t, g(z))) (SPEC sec. 7), the three in one generated closed form */
int slungload_closed_loop_input(const double *z, const double *jets, const double *P, const double *gains, double *u)
{
    double margin[2];
    const int s = slungload_check_domain(z, P);
    if (s != SLUNGLOAD_OK) {
        slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
        return s;
    }
    slungload_closed_loop_input_closed_form(z, jets, P, gains, u, margin);
    return rank_checked(margin, u, NULL);
}

#if SLUNGLOAD_LANES_AVX
/* The two composites at SLUNGLOAD_LANES points (their batches' AVX2 path; strides as the batches'):
 * Z~ point by point, the generated kernels' lanes, the rank check point by point.  SLUNGLOAD_OK when
 * every lane is; otherwise the batch redoes the block point by point, which records the failure. */
static int lanes_in_domain(const double *z, long z_stride, const double *P, long P_stride)
{
    int j;
    for (j = 0; j < SLUNGLOAD_LANES; ++j)
        if (slungload_check_domain(z + j * z_stride, P + j * P_stride) != SLUNGLOAD_OK) return 0;
    return 1;
}

static int lanes_rank_ok(const double *margin, const double *u)
{
    int j;
    for (j = 0; j < SLUNGLOAD_LANES; ++j)
        if (!rank_ok(margin + 2 * j, u + SLUNGLOAD_U_SIZE * j)) return 0;
    return 1;
}

int slungload_input_transform_lanes(const double *z, long z_stride, const double *nu, long nu_stride, const double *P,
                                    long P_stride, double *u)
{
    double margin[2 * SLUNGLOAD_LANES];
    if (!lanes_in_domain(z, z_stride, P, P_stride)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    slungload_input_transform_closed_form_lanes(z, z_stride, nu, nu_stride, P, P_stride, u, margin);
    return lanes_rank_ok(margin, u) ? SLUNGLOAD_OK : SLUNGLOAD_SINGULAR;
}

int slungload_closed_loop_input_lanes(const double *z, long z_stride, const double *jets, long jets_stride,
                                      const double *P, long P_stride, const double *gains, long gains_stride,
                                      double *u)
{
    double margin[2 * SLUNGLOAD_LANES];
    if (!lanes_in_domain(z, z_stride, P, P_stride)) return SLUNGLOAD_OUTSIDE_DOMAIN;
    slungload_closed_loop_input_closed_form_lanes(z, z_stride, jets, jets_stride, P, P_stride, gains, gains_stride, u,
                                                  margin);
    return lanes_rank_ok(margin, u) ? SLUNGLOAD_OK : SLUNGLOAD_SINGULAR;
}
#endif

/* the rejecting law u(t, z, dhat) = ubar(z, nu_rejecting(t, g(z), dhat)) (docs/math.md sec. 12), one closed form */
int slungload_closed_loop_input_rejecting(const double *z, const double *jets, const double *dhat,
                                          const double *dhat_rate, const double *dhat_acc, const double *P,
                                          const double *gains, double *u)
{
    double margin[2];
    const int s = slungload_check_domain(z, P);
    if (s != SLUNGLOAD_OK) {
        slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
        return s;
    }
    slungload_closed_loop_input_rejecting_closed_form(z, jets, dhat, dhat_rate, dhat_acc, P, gains, u, margin);
    return rank_checked(margin, u, NULL);
}

/* u_cl (dhat NULL) or the rejecting law (d the observer's d + r t + s t^2/2: dhat, dhat_rate, dhat_acc) and its
 * rate along zdot: the forward-mode rate of the closed-form ubar along (zdot, nu_dot), nu_dot the rate of the
 * law along (Dg zdot, the trajectory's rate, d's rates) */
static int law_rate(const double *z, const double *zdot, const double *jets, const double *dhat,
                    const double *dhat_rate, const double *dhat_acc, const double *P, const double *gains, double *u,
                    double *u_dot)
{
    double x[SLUNGLOAD_X_SIZE], xd[SLUNGLOAD_X_SIZE], nu[SLUNGLOAD_NU_SIZE], nud[SLUNGLOAD_NU_SIZE], margin[2];
    const int s = slungload_check_domain(z, P);
    if (s != SLUNGLOAD_OK) {
        slungload_fill_nan(u, SLUNGLOAD_U_SIZE);
        slungload_fill_nan(u_dot, SLUNGLOAD_U_SIZE);
        return s;
    }
    slungload_state_transform_rate(z, zdot, P, x, xd);
    /* the law reads (p*, ..., p*^(4)); its rate along time reads (p*^(1), ..., p*^(5)) */
    if (dhat == NULL)
        slungload_nu_cl_rate(x, xd, jets, jets + SLUNGLOAD_JETS_D1, P, gains, nu, nud);
    else
        slungload_nu_rejecting_rate(x, xd, jets, jets + SLUNGLOAD_JETS_D1, dhat, dhat_rate, dhat_acc, P, gains, nu,
                                    nud);
    slungload_input_transform_closed_form_rate(z, zdot, nu, nud, P, u, margin, u_dot);
    return rank_checked(margin, u, u_dot);
}

/* u_cl and its rate along zdot (SPEC sec. 8) */
int slungload_closed_loop_input_rate(const double *z, const double *zdot, const double *jets, const double *P,
                                     const double *gains, double *u, double *u_dot)
{
    return law_rate(z, zdot, jets, NULL, NULL, NULL, P, gains, u, u_dot);
}

/* the rejecting law and its rate along zdot, d d + r t + s t^2/2 (dhat, dhat_rate, dhat_acc) (docs/math.md sec. 12) */
int slungload_closed_loop_input_rejecting_rate(const double *z, const double *zdot, const double *jets,
                                               const double *dhat, const double *dhat_rate, const double *dhat_acc, const double *P,
                                               const double *gains, double *u, double *u_dot)
{
    return law_rate(z, zdot, jets, dhat, dhat_rate, dhat_acc, P, gains, u, u_dot);
}

/* The attitude loop (SPEC sec. 8): throttle U_i = n_i.u_cl,i / n_i.r_i and
 * w_ri = w_ri* + k_r r_i x r_i*, with r_i* = u_cl,i/|u_cl,i| and w_ri* = r_i* x u_cl,i_dot/|u_cl,i|
 * from the exact rate of u_cl along the actual flow zdot = Z(z, (U1 r1, U2 r2)); u_cl the paper's law
 * (dhat NULL) or the rejecting one (d the observer's d + r t + s t^2/2: dhat, dhat_rate, dhat_acc). */
static int attitude_law(const double *zbar, const double *jets, const double *dhat, const double *dhat_rate,
                        const double *dhat_acc, const double *P, const double *gains, double *v, double *u,
                        double *r_star)
{
    double ua[SLUNGLOAD_U_SIZE], zd[SLUNGLOAD_Z_SIZE], ud[SLUNGLOAD_U_SIZE];
    int i, j, s = dhat == NULL ? slungload_closed_loop_input(zbar, jets, P, gains, u)
                               : slungload_closed_loop_input_rejecting(zbar, jets, dhat, dhat_rate, dhat_acc, P,
                                                                       gains, u);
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
        slungload_vector_field(zbar, ua, P, zd); /* the actual flow ... */
        if (dhat != NULL) {                       /* ... with the estimated disturbance's accelerations */
            double dz[SLUNGLOAD_Z_SIZE];
            slungload_rejection_flow(zbar, dhat, P, dz);
            for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) zd[j] += dz[j];
        }
        s = law_rate(zbar, zd, jets, dhat, dhat_rate, dhat_acc, P, gains, u, ud);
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

int slungload_attitude_input(const double *zbar, const double *jets, const double *P, const double *gains, double *v,
                             double *u, double *r_star)
{
    return attitude_law(zbar, jets, NULL, NULL, NULL, P, gains, v, u, r_star);
}

int slungload_attitude_input_rejecting(const double *zbar, const double *jets, const double *dhat,
                                       const double *dhat_rate, const double *dhat_acc, const double *P, const double *gains, double *v,
                                       double *u, double *r_star)
{
    return attitude_law(zbar, jets, dhat, dhat_rate, dhat_acc, P, gains, v, u, r_star);
}
