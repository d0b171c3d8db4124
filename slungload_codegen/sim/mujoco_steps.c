/* The MuJoCo plant's engine steps in C: the engine steps of one control period and the rigid
 * vehicles' inner loop, the C twin of slungload_codegen/sim/mujoco_engine.py's `advance` and
 * `_attitude_inputs` (read that module and slungload_codegen/sim/attitude_loop.py for the algorithm;
 * the tests hold the two to 1e-9 m over the paper run).  Per engine step: the inner attitude loop at
 * its rate (Lee et al.'s SO(3) controller or the thrust-direction + rate loop), the mixer, the rotors'
 * wrench at the motors' speeds, the external forces and the drag of the step's start, mj_step, the
 * motors' exact first-order lag, the cables' shortening, and the state for the sensor.
 *
 * Hand-written, not generated.  It is compiled at first use against the libmujoco that the mujoco
 * wheel ships, with the wheel's own headers (slungload_codegen/sim/mujoco_c.py), so it always matches
 * the mjModel and mjData of the Python bindings. */
#include <math.h>
#include <stddef.h>

#include <mujoco/mujoco.h>

/* One run's settings and its held sample; mirrored by ctypes in mujoco_c.py (beside this file). */
typedef struct {
    int rigid, motors, geometric, inner, substeps, width, has_forces, has_drag;
    int body[3];                 /* load, vehicle 1, vehicle 2 */
    int qp[2], qv[2], om[2];     /* vehicle i: qpos start of its position, qvel starts of velocity, body rates */
    double h, L[2];
    double J[6], k_omega, k_R, k_Omega, k_r, tau_max[3];
    double alloc[16], mix[16];   /* rotor thrusts -> (U, tau), and its inverse (row-major) */
    double k_f, f_min, f_max, decay; /* thrust range k_f w^2 at the speed limits; exp(-h / tau_m) */
    double drag[5];              /* c_xy1, c_xy2, c_z1, c_z2, load [N s/m] */
    /* the held sample */
    double thrust[2], w[6], r_star[6], r_k[6], u[6];
    int has_rs[2];
    /* the motors: speed commands and speeds [rad/s] */
    double command[8], speeds[8];
    int spun;
} slungload_mj;

static void cross(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* R^T a for a row-major R */
static void mul_t(const double *R, const double *a, double *out)
{
    int i;
    for (i = 0; i < 3; ++i) out[i] = R[i] * a[0] + R[3 + i] * a[1] + R[6 + i] * a[2];
}

static void mul(const double *R, const double *a, double *out)
{
    int i;
    for (i = 0; i < 3; ++i) out[i] = R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2];
}

/* exp(s S(w)) r (Rodrigues), attitude_loop.rotate_about */
static void rotate_about(const double *w, double s, const double *r, double *out)
{
    double rate = sqrt(dot(w, w)), k[3], kr[3], a, c, sn, kd;
    int i;
    if (rate * s < 1e-300) {
        for (i = 0; i < 3; ++i) out[i] = r[i];
        return;
    }
    for (i = 0; i < 3; ++i) k[i] = w[i] / rate;
    a = rate * s;
    c = cos(a);
    sn = sin(a);
    cross(k, r, kr);
    kd = dot(k, r);
    for (i = 0; i < 3; ++i) out[i] = r[i] * c + kr[i] * sn + k[i] * kd * (1.0 - c);
}

/* attitude_loop.geometric_moment: Lee, Leok & McClamroch (2010) eq. 12, heading the world x axis */
static void geometric_moment(const double *R, const double *Om, const double *J, const double *rs,
                             const double *ws, double s, double k_R, double k_Om, double *tau)
{
    static const double b1c[3] = {1.0, 0.0, 0.0};
    double b3[3], n, b2[3], b1[3], Rd[9], wp[3], Om_d[3], A[9], eR[3], RdOd[3], q[3], eOm[3], JOm[3], c1[3], c2[3];
    double wb;
    int i, j, l;
    rotate_about(ws, s, rs, b3);
    n = sqrt(dot(b3, b3));
    for (i = 0; i < 3; ++i) b3[i] /= n;
    cross(b3, b1c, b2);
    n = sqrt(dot(b2, b2));
    for (i = 0; i < 3; ++i) b2[i] /= n;
    cross(b2, b3, b1);
    for (i = 0; i < 3; ++i) {
        Rd[3 * i] = b1[i];
        Rd[3 * i + 1] = b2[i];
        Rd[3 * i + 2] = b3[i];
    }
    wb = dot(ws, b3);
    for (i = 0; i < 3; ++i) wp[i] = ws[i] - wb * b3[i];
    mul_t(Rd, wp, Om_d);
    /* A = Rd^T R - R^T Rd, e_R = vee(A) / 2 */
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            double x = 0.0, y = 0.0;
            for (l = 0; l < 3; ++l) {
                x += Rd[3 * l + i] * R[3 * l + j];
                y += R[3 * l + i] * Rd[3 * l + j];
            }
            A[3 * i + j] = x - y;
        }
    eR[0] = 0.5 * A[7];
    eR[1] = 0.5 * A[2];
    eR[2] = 0.5 * A[3];
    mul(Rd, Om_d, RdOd);
    mul_t(R, RdOd, q); /* R^T Rd Om_d */
    for (i = 0; i < 3; ++i) {
        eOm[i] = Om[i] - q[i];
        JOm[i] = J[i] * Om[i];
    }
    cross(Om, JOm, c1);
    cross(Om, q, c2);
    for (i = 0; i < 3; ++i) tau[i] = -J[i] * (k_R * eR[i] + k_Om * eOm[i]) + (c1[i] - J[i] * c2[i]);
}

static void rotor_wrench(const slungload_mj *S, mjData *d)
{
    int i, a, b;
    for (i = 0; i < 2; ++i)
        for (a = 0; a < 4; ++a) {
            double x = 0.0;
            for (b = 0; b < 4; ++b) x += S->alloc[4 * a + b] * (S->k_f * (S->speeds[4 * i + b] * S->speeds[4 * i + b]));
            d->ctrl[4 * i + a] = x;
        }
}

/* The inner loop s seconds after the sample (MujocoEngine._attitude_inputs); 1 where a limit was active. */
int slungload_mj_attitude(const mjModel *m, mjData *d, slungload_mj *S, double s)
{
    int active = 0, i, a, b;
    (void)m;
    for (i = 0; i < 2; ++i) {
        const double *R = d->xmat + 9 * S->body[1 + i], *Om = d->qvel + S->om[i], *J = S->J + 3 * i;
        const double *rs = S->r_star + 3 * i, *rk = S->r_k + 3 * i;
        double w[3], tau[3], clipped[3], b3[3], c[3], JOm[3], Om_d[3];
        for (a = 0; a < 3; ++a) w[a] = S->w[3 * i + a];
        if (S->geometric && S->has_rs[i]) {
            double ws[3];
            cross(rk, rs, c);
            for (a = 0; a < 3; ++a) ws[a] = w[a] - S->k_r * c[a];
            geometric_moment(R, Om, J, rs, ws, s, S->k_R, S->k_Omega, tau);
        } else {
            if (S->has_rs[i]) {
                double db[3];
                for (a = 0; a < 3; ++a) {
                    b3[a] = R[3 * a + 2];
                    db[a] = b3[a] - rk[a];
                }
                cross(db, rs, c);
                for (a = 0; a < 3; ++a) w[a] = w[a] + S->k_r * c[a];
            }
            mul_t(R, w, Om_d);
            Om_d[2] = 0.0;
            for (a = 0; a < 3; ++a) JOm[a] = J[a] * Om[a];
            cross(Om, JOm, c);
            for (a = 0; a < 3; ++a) tau[a] = J[a] * (S->k_omega * (Om_d[a] - Om[a])) + c[a];
        }
        for (a = 0; a < 3; ++a) {
            clipped[a] = tau[a] < -S->tau_max[a] ? -S->tau_max[a] : (tau[a] > S->tau_max[a] ? S->tau_max[a] : tau[a]);
            active |= clipped[a] != tau[a];
        }
        if (S->motors) { /* the mixer: rotor thrusts in their range, their speed commands */
            double want[4] = {S->thrust[i], clipped[0], clipped[1], clipped[2]}, f[4], worst = 0.0;
            for (a = 0; a < 4; ++a) {
                double x = 0.0;
                for (b = 0; b < 4; ++b) x += S->mix[4 * a + b] * want[b];
                f[a] = x < S->f_min ? S->f_min : (x > S->f_max ? S->f_max : x);
                S->command[4 * i + a] = sqrt(f[a] / S->k_f);
            }
            for (a = 0; a < 4; ++a) {
                double x = 0.0, err;
                for (b = 0; b < 4; ++b) {
                    double cmd = S->command[4 * i + b];
                    x += S->alloc[4 * a + b] * (S->k_f * (cmd * cmd));
                }
                err = fabs(x - want[a]);
                worst = err > worst ? err : worst;
            }
            active |= worst > 1e-9;
            continue;
        }
        d->ctrl[4 * i] = S->thrust[i];
        for (a = 0; a < 3; ++a) d->ctrl[4 * i + 1 + a] = clipped[a];
    }
    if (S->motors) {
        if (!S->spun) { /* spun up to the first commands */
            for (a = 0; a < 8; ++a) S->speeds[a] = S->command[a];
            S->spun = 1;
        }
        rotor_wrench(S, d);
    }
    return active;
}

/* The forces of half-step row `row` on the bodies' centres (MujocoEngine._apply). */
void slungload_mj_apply(mjData *d, const slungload_mj *S, const double *forces, const double *wind, long row)
{
    double F[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int i, a;
    if (S->has_forces)
        for (a = 0; a < 9; ++a) F[a] = forces[9 * row + a];
    if (S->has_drag) {
        const double *wv = wind + 3 * row, *v = d->qvel;
        for (a = 0; a < 3; ++a) F[a] = F[a] + (-S->drag[4] * (v[a] - wv[a]));
        for (i = 0; i < 2; ++i) {
            const double D[3] = {S->drag[i], S->drag[i], S->drag[2 + i]}; /* vehicle i: c_xy_i, c_xy_i, c_z_i */
            for (a = 0; a < 3; ++a) F[3 + 3 * i + a] = F[3 + 3 * i + a] + (-D[a] * (d->qvel[S->qv[i] + a] - wv[a]));
        }
    }
    for (a = 0; a < 3; ++a) {
        d->xfrc_applied[6 * S->body[0] + a] = F[a];
        d->xfrc_applied[6 * S->body[1] + a] = F[3 + a] + (S->rigid ? 0.0 : S->u[a]);
        d->xfrc_applied[6 * S->body[2] + a] = F[6 + a] + (S->rigid ? 0.0 : S->u[3 + a]);
    }
}

/* The state in the project's coordinates (MujocoEngine._z): z (18), and the body z axes on rigid vehicles. */
static void state_of(const mjData *d, const slungload_mj *S, double *z)
{
    int i, a;
    for (a = 0; a < 3; ++a) {
        z[a] = d->qpos[a];
        z[9 + a] = d->qvel[a];
    }
    for (i = 0; i < 2; ++i)
        for (a = 0; a < 3; ++a) {
            z[3 + 3 * i + a] = d->qpos[S->qp[i] + a];
            z[12 + 3 * i + a] = d->qvel[S->qv[i] + a];
        }
    if (S->rigid)
        for (i = 0; i < 2; ++i)
            for (a = 0; a < 3; ++a) z[18 + 3 * i + a] = d->xmat[9 * S->body[1 + i] + 3 * a + 2];
}

/* The engine steps of sample k (MujocoEngine.advance): `shortening` gets (substeps, 2) rows,
 * `states` (substeps, width) rows where not NULL.  Returns 0, or 1 where the state is not finite. */
int slungload_mj_advance(const mjModel *m, mjData *d, slungload_mj *S, long k, const double *forces,
                         const double *wind, double *shortening, double *states)
{
    int j, a;
    for (j = 0; j < S->substeps; ++j) {
        if (S->rigid && j && j % S->inner == 0) slungload_mj_attitude(m, d, S, j * S->h);
        if (S->motors) rotor_wrench(S, d);
        if (j && (S->has_forces || S->has_drag)) slungload_mj_apply(d, S, forces, wind, 2 * (k * S->substeps + j));
        mj_step(m, d);
        if (S->motors)
            for (a = 0; a < 8; ++a) S->speeds[a] = S->command[a] + (S->speeds[a] - S->command[a]) * S->decay;
        shortening[2 * j] = S->L[0] - d->ten_length[0];
        shortening[2 * j + 1] = S->L[1] - d->ten_length[1];
        if (states) state_of(d, S, states + (size_t)S->width * (size_t)j);
    }
    for (a = 0; a < m->nq; ++a)
        if (!isfinite(d->qpos[a])) return 1;
    return 0;
}
