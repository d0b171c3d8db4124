/* Hybrid cables in C (SPEC sec. 11): the fully actuated law, sampled, on our model
 * with slack-capable cables; events located inside the plant steps, an impulse at each
 * re-tightening.  The C twin of slungload_codegen/sim/hybrid.py, step for step (the two agree to
 * 1e-12; read that module's docstring for the algorithm and the rule).  Hand-written; the emitter
 * copies it verbatim into generated/slungload_kernels.c; it shares stepper.c's helpers through the header. */
#include "slungload_kernels.h"

#include <math.h>
#include <stddef.h>

typedef struct {
    const double *P, *Pt, *gains, *forces, *noise;
    const slungload_plant *plant;
    const slungload_cables *cables;
    int method;
    double h, L[2];
    double u[SLUNGLOAD_U_SIZE + 1]; /* the held input (and its limited flag) */
    double taut[2];                 /* the mode: 1 taut, 0 slack */
    double no_forces[SLUNGLOAD_F_SIZE]; /* the forces row of a plant without external forces */
    double shortening[2];           /* per slack cable: the most it has shortened in its interval */
    slungload_cable_event *events;
    long max_events, n_events;
} slungload_hybrid;

static const double *slungload_hy_forces(const slungload_hybrid *H, long row)
{
    return H->forces ? H->forces + SLUNGLOAD_F_SIZE * row : H->no_forces;
}

static void slungload_hy_field(const slungload_hybrid *H, const double *z, long row, double *zdot)
{
    slungload_hybrid_vector_field(z, H->u, slungload_hy_forces(H, row), H->taut, H->Pt, zdot);
}

static void slungload_hy_tensions(const slungload_hybrid *H, const double *z, long row, double *T)
{
    slungload_hybrid_tensions(z, H->u, slungload_hy_forces(H, row), H->taut, H->Pt, T);
}

/* a step of s from z in the current mode, with the forces of the plant step's middle (row j + 1) */
static void slungload_hy_partial(const slungload_hybrid *H, const double *z, double s, long j, double *out)
{
    double k1[SLUNGLOAD_Z_SIZE], k2[SLUNGLOAD_Z_SIZE], k3[SLUNGLOAD_Z_SIZE], k4[SLUNGLOAD_Z_SIZE], zs[SLUNGLOAD_Z_SIZE];
    int i;
    slungload_hy_field(H, z, j + 1, k1);
    if (H->method == SLUNGLOAD_EULER) {
        for (i = 0; i < SLUNGLOAD_Z_SIZE; ++i) out[i] = z[i] + s * k1[i];
        return;
    }
    for (i = 0; i < SLUNGLOAD_Z_SIZE; ++i) zs[i] = z[i] + (0.5 * s) * k1[i];
    slungload_hy_field(H, zs, j + 1, k2);
    for (i = 0; i < SLUNGLOAD_Z_SIZE; ++i) zs[i] = z[i] + (0.5 * s) * k2[i];
    slungload_hy_field(H, zs, j + 1, k3);
    for (i = 0; i < SLUNGLOAD_Z_SIZE; ++i) zs[i] = z[i] + s * k3[i];
    slungload_hy_field(H, zs, j + 1, k4);
    for (i = 0; i < SLUNGLOAD_Z_SIZE; ++i) out[i] = z[i] + (s / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double slungload_hy_distance(const double *z, int i)
{
    double r[3];
    int j;
    for (j = 0; j < 3; ++j) r[j] = z[SLUNGLOAD_Z_P1 + 3 * i + j] - z[SLUNGLOAD_Z_P + j];
    return sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

/* the event functions at z (positive: the event has happened), forces row `row` */
static void slungload_hy_events(const slungload_hybrid *H, const double *z, long row, double *q)
{
    double T[2] = {0.0, 0.0};
    int i;
    if (H->taut[0] != 0.0 || H->taut[1] != 0.0) slungload_hy_tensions(H, z, row, T);
    for (i = 0; i < 2; ++i)
        q[i] = H->taut[i] != 0.0 ? -T[i] : slungload_hy_distance(z, i) / H->L[i] - (1.0 + SLUNGLOAD_HYBRID_EVENT_TOL);
}

static void slungload_hy_log(slungload_hybrid *H, double t, int cable, int kind, double impulse, double other,
                             double speed, double shortening)
{
    if (H->n_events < H->max_events) {
        slungload_cable_event *e = H->events + H->n_events;
        e->t = t;
        e->cable = cable;
        e->kind = kind;
        e->impulse = impulse;
        e->other_impulse = other;
        e->speed = speed;
        e->shortening = shortening;
    }
    H->n_events++;
}

static void slungload_hy_release(slungload_hybrid *H, int i, double t)
{
    H->taut[i] = 0.0;
    H->shortening[i] = 0.0;
    slungload_hy_log(H, t, i + 1, SLUNGLOAD_EVENT_SLACK, 0.0, 0.0, 0.0, 0.0);
}

static void slungload_hy_shortening(slungload_hybrid *H, const double *z)
{
    int i;
    for (i = 0; i < 2; ++i)
        if (H->taut[i] == 0.0) {
            const double d = H->L[i] - slungload_hy_distance(z, i);
            if (d > H->shortening[i]) H->shortening[i] = d;
        }
}

/* the mode at z: taut cables with negative tensions go slack, the most negative first; T: the tensions */
static void slungload_hy_select(slungload_hybrid *H, const double *z, long row, double t, double *T)
{
    for (;;) {
        int i, worst = -1;
        slungload_hy_tensions(H, z, row, T);
        for (i = 0; i < 2; ++i)
            if (H->taut[i] != 0.0 && T[i] < 0.0 && (worst < 0 || T[i] < T[worst])) worst = i;
        if (worst < 0) return;
        slungload_hy_release(H, worst, t);
    }
}

/* the root in (0, rem] of event i along the rest of the plant step from z; zb: the state there */
static double slungload_hy_locate(const slungload_hybrid *H, const double *z, double rem, long j, int i,
                                  double q_end, double *zb)
{
    double q[2], a = 0.0, fa, b = rem, fb = q_end, zc[SLUNGLOAD_Z_SIZE];
    int it, side = 0, have_b = 0, k;
    slungload_hy_events(H, z, j + 1, q);
    fa = q[i];
    if (fa > 0.0) {
        for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zb[k] = z[k];
        return 0.0;
    }
    for (it = 0; it < SLUNGLOAD_HYBRID_LOCATE_ITERATIONS; ++it) {
        double c, fc;
        if (b - a <= SLUNGLOAD_HYBRID_LOCATE_TOL * H->h) break;
        c = b - fb * (b - a) / (fb - fa);
        if (!(a < c && c < b)) c = 0.5 * (a + b);
        slungload_hy_partial(H, z, c, j, zc);
        slungload_hy_events(H, zc, j + 1, q);
        fc = q[i];
        if (fc > 0.0) {
            b = c;
            fb = fc;
            for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zb[k] = zc[k];
            have_b = 1;
            if (side == 1) fa *= 0.5;
            side = 1;
        } else {
            a = c;
            fa = fc;
            if (side == -1) fb *= 0.5;
            side = -1;
        }
    }
    if (!have_b) slungload_hy_partial(H, z, b, j, zb);
    return b;
}

/* cable i reaches its length at z (time t), forces row `row`: the re-tightening rule; z becomes the state after.
 * Under the stick rule the closure is Moreau's over the plant step: each held cable transmits J + T h (its
 * impact's impulse and its both-taut tension's over the step), logged as its impulse; a cable whose J + T h
 * would be compressive goes slack, as above the stick speed one whose J is. */
static void slungload_hy_impact(slungload_hybrid *H, double *z, int i, double t, int count, long row)
{
    double n[3], dist, s = 0.0, target[2] = {0.0, 0.0}, both[2], za[SLUNGLOAD_Z_SIZE], J[2], T[2], short_i;
    double pull[2] = {0.0, 0.0};
    int j, kind, other = 1 - i;
    double *pi = z + SLUNGLOAD_Z_P1 + 3 * i, *vi = z + SLUNGLOAD_Z_V1 + 3 * i;
    for (j = 0; j < 3; ++j) n[j] = pi[j] - z[SLUNGLOAD_Z_P + j];
    dist = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (j = 0; j < 3; ++j) n[j] = n[j] / dist;
    for (j = 0; j < 3; ++j) pi[j] = z[SLUNGLOAD_Z_P + j] + H->L[i] * n[j];
    for (j = 0; j < 3; ++j) s += n[j] * (vi[j] - z[SLUNGLOAD_Z_V + j]);
    short_i = H->shortening[i];
    both[0] = H->taut[0];
    both[1] = H->taut[1];
    both[i] = 1.0;
    if (s < H->cables->stick_speed || count >= SLUNGLOAD_HYBRID_STICK_AFTER) {
        kind = SLUNGLOAD_EVENT_STICK;
    } else {
        kind = SLUNGLOAD_EVENT_TAUT;
        target[i] = -H->cables->restitution * s;
    }
    slungload_cable_impulse(z, target, both, H->Pt, za, J);
    if (kind == SLUNGLOAD_EVENT_STICK) {
        slungload_hybrid_tensions(za, H->u, slungload_hy_forces(H, row), both, H->Pt, T);
        for (j = 0; j < 2; ++j) pull[j] = both[j] != 0.0 ? T[j] * H->h : 0.0;
    }
    if (both[other] != 0.0 && J[other] + pull[other] < 0.0) { /* the taut cable would push: slack, cable i alone */
        slungload_hy_release(H, other, t);
        both[other] = 0.0;
        slungload_cable_impulse(z, target, both, H->Pt, za, J);
        if (kind == SLUNGLOAD_EVENT_STICK) {
            slungload_hybrid_tensions(za, H->u, slungload_hy_forces(H, row), both, H->Pt, T);
            pull[i] = T[i] * H->h;
            pull[other] = 0.0;
        }
    }
    H->taut[0] = both[0];
    H->taut[1] = both[1];
    slungload_hy_log(H, t, i + 1, kind, J[i] + pull[i], J[other] + pull[other], s, short_i);
    if (kind == SLUNGLOAD_EVENT_TAUT && H->cables->restitution > 0.0) slungload_hy_release(H, i, t);
    for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) z[j] = za[j];
}

/* one plant step of h from z (in place), forces row j + 1 (its middle), starting at t0: SLUNGLOAD_SIM_COMPLETED,
 * SLUNGLOAD_SIM_NON_FINITE or SLUNGLOAD_SIM_SLACK_CABLE (more than MAX_EVENTS events) */
static int slungload_hy_plant_step(slungload_hybrid *H, double *z, long j, double t0)
{
    double zc[SLUNGLOAD_Z_SIZE], zend[SLUNGLOAD_Z_SIZE], zs[SLUNGLOAD_Z_SIZE], zloc[SLUNGLOAD_Z_SIZE], q[2], T[2];
    double rem = H->h;
    int count = 0, k;
    for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zc[k] = z[k];
    for (;;) {
        double s = 0.0, t;
        int i, best = -1;
        slungload_hy_partial(H, zc, rem, j, zend);
        slungload_hy_events(H, zend, j + 1, q);
        if (!slungload_all_finite(zend, SLUNGLOAD_Z_SIZE)) return SLUNGLOAD_SIM_NON_FINITE;
        if (!(q[0] > 0.0) && !(q[1] > 0.0)) {
            for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zc[k] = zend[k];
            break;
        }
        for (i = 0; i < 2; ++i) {
            double si;
            if (!(q[i] > 0.0)) continue;
            si = slungload_hy_locate(H, zc, rem, j, i, q[i], zloc);
            if (best < 0 || si < s) {
                best = i;
                s = si;
                for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zs[k] = zloc[k];
            }
        }
        t = t0 + (H->h - rem) + s;
        rem = rem - s;
        slungload_hy_shortening(H, zs);
        count++;
        if (count > SLUNGLOAD_HYBRID_MAX_EVENTS) return SLUNGLOAD_SIM_SLACK_CABLE;
        if (H->taut[best] != 0.0)
            slungload_hy_release(H, best, t);
        else
            slungload_hy_impact(H, zs, best, t, count, j + 1);
        for (k = 0; k < SLUNGLOAD_Z_SIZE; ++k) zc[k] = zs[k];
        slungload_hy_select(H, zc, j + 1, t, T);
        if (rem <= 0.0) break;
    }
    slungload_project_cables(zc, H->Pt, H->taut, z); /* the taut cables only */
    slungload_hy_shortening(H, z);
    return SLUNGLOAD_SIM_COMPLETED;
}

static void slungload_hy_stop(slungload_stop *stop, long step, int stage, int substep, int reason, const double *state)
{
    slungload_record_stop(stop, step, stage, reason, state, state ? SLUNGLOAD_Z_SIZE : 0);
    if (stop) stop->substep = substep;
}

int slungload_simulate_hybrid(long n_steps, double dt, int method, const double *z0, const double *jets,
                              long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                              const slungload_cables *cables, double *z, double *u, double *T,
                              unsigned char *saturated, unsigned char *taut, slungload_cable_event *events,
                              long max_events, long *n_events, double *open_shortening, long *n_valid,
                              slungload_stop *stop)
{
    slungload_hybrid H;
    double zm[SLUNGLOAD_Z_SIZE], zp[SLUNGLOAD_Z_SIZE];
    long k, sub, m;
    int j, s, status;
    if (n_valid) *n_valid = 0;
    if (n_events) *n_events = 0;
    status = slungload_check_run(n_steps, dt, method, jets_width, SLUNGLOAD_JETS_WIDTH);
    if (!z0 || !jets || !P || !gains || !plant || !cables || !z || !u || !T || !saturated || !taut || !n_valid ||
        !n_events || !open_shortening || (max_events > 0 && !events) || max_events < 0)
        status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (status == SLUNGLOAD_SIM_COMPLETED &&
        (!(plant->thrust_limit[0] > 0.0 && plant->thrust_limit[1] > 0.0) || plant->substeps < 1 ||
         !(cables->restitution >= 0.0 && cables->restitution <= 1.0) || !(cables->stick_speed >= 0.0) ||
         !isfinite(cables->stick_speed)))
        status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (status != SLUNGLOAD_SIM_COMPLETED) {
        slungload_record_stop(stop, 0, 0, SLUNGLOAD_OK, NULL, 0);
        return status;
    }
    m = plant->substeps;
    H.P = P;
    H.Pt = plant->P ? plant->P : P;
    H.gains = gains;
    H.forces = plant->forces;
    H.noise = plant->noise;
    H.plant = plant;
    H.cables = cables;
    H.method = method;
    H.h = dt / (double)m;
    H.L[0] = H.Pt[SLUNGLOAD_P_L1];
    H.L[1] = H.Pt[SLUNGLOAD_P_L2];
    H.taut[0] = H.taut[1] = 1.0;
    for (j = 0; j < SLUNGLOAD_F_SIZE; ++j) H.no_forces[j] = 0.0;
    H.shortening[0] = H.shortening[1] = 0.0;
    H.events = events;
    H.max_events = max_events;
    H.n_events = 0;
    status = SLUNGLOAD_SIM_COMPLETED;
    slungload_record_stop(stop, n_steps, 0, SLUNGLOAD_OK, NULL, 0);
    for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) z[j] = z0[j];
    for (k = 0; k <= n_steps; ++k) {
        double *zk = z + SLUNGLOAD_Z_SIZE * k;
        const double *zc = zk;
        taut[2 * k] = (unsigned char)(H.taut[0] != 0.0);
        taut[2 * k + 1] = (unsigned char)(H.taut[1] != 0.0);
        if (!slungload_all_finite(zk, SLUNGLOAD_Z_SIZE)) {
            status = SLUNGLOAD_SIM_NON_FINITE;
            slungload_hy_stop(stop, k, 0, 0, SLUNGLOAD_NOT_FINITE, zk);
            break;
        }
        /* the measured state: the true one while both cables are taut and there is no noise, else its
         * projection (a slack cable's state is off the manifold: refused by a controller that refuses) */
        if (H.taut[0] == 0.0 || H.taut[1] == 0.0 || H.noise) {
            if (cables->refuse_slack && (H.taut[0] == 0.0 || H.taut[1] == 0.0)) {
                status = SLUNGLOAD_SIM_LEFT_DOMAIN;
                slungload_hy_stop(stop, k, 0, 0, SLUNGLOAD_OFF_MANIFOLD, zk);
                break;
            }
            for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) zm[j] = zk[j] + (H.noise ? H.noise[SLUNGLOAD_Z_SIZE * k + j] : 0.0);
            slungload_project(H.noise ? zm : zk, P, zp);
            zc = zp;
        }
        s = slungload_check_state(zc, P);
        if (s != SLUNGLOAD_OK) {
            status = slungload_sim_outcome(s);
            slungload_hy_stop(stop, k, 1, 0, s, zc);
            break;
        }
        s = slungload_closed_loop_input(zc, jets + jets_width * (2 * k), P, gains, H.u);
        if (s != SLUNGLOAD_OK) {
            status = slungload_sim_outcome(s);
            slungload_hy_stop(stop, k, 0, 0, s, zk);
            break;
        }
        H.u[SLUNGLOAD_U_SIZE] = (double)slungload_limit_thrust(H.u, plant);
        if (!slungload_all_finite(H.u, SLUNGLOAD_U_SIZE)) {
            status = SLUNGLOAD_SIM_NON_FINITE;
            slungload_hy_stop(stop, k, 0, 0, SLUNGLOAD_NOT_FINITE, zk);
            break;
        }
        slungload_hy_select(&H, zk, 2 * k * m, (double)k * dt, T + 2 * k); /* the forces at the sample */
        taut[2 * k] = (unsigned char)(H.taut[0] != 0.0);
        taut[2 * k + 1] = (unsigned char)(H.taut[1] != 0.0);
        if (!slungload_all_finite(T + 2 * k, 2)) {
            status = SLUNGLOAD_SIM_NON_FINITE;
            slungload_hy_stop(stop, k, 0, 0, SLUNGLOAD_NOT_FINITE, zk);
            break;
        }
        for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) u[SLUNGLOAD_U_SIZE * k + j] = H.u[j];
        saturated[k] = (unsigned char)(H.u[SLUNGLOAD_U_SIZE] != 0.0);
        *n_valid = k + 1;
        if (k == n_steps) break;
        for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) zk[SLUNGLOAD_Z_SIZE + j] = zk[j];
        for (sub = 0; sub < m; ++sub) {
            const long row = 2 * (k * m + sub);
            const double t0 = (double)(k * m + sub) * H.h;
            double Ts[2];
            slungload_hy_select(&H, zk + SLUNGLOAD_Z_SIZE, row + 1, t0, Ts);
            s = slungload_hy_plant_step(&H, zk + SLUNGLOAD_Z_SIZE, row, t0);
            if (s != SLUNGLOAD_SIM_COMPLETED) {
                status = s;
                slungload_hy_stop(stop, k, 0, (int)(sub + 1), s == SLUNGLOAD_SIM_NON_FINITE ? SLUNGLOAD_NOT_FINITE
                                  : SLUNGLOAD_OK, NULL);
                break;
            }
        }
        if (status != SLUNGLOAD_SIM_COMPLETED) break;
    }
    *n_events = H.n_events;
    open_shortening[0] = H.taut[0] == 0.0 ? H.shortening[0] : 0.0;
    open_shortening[1] = H.taut[1] == 0.0 ? H.shortening[1] : 0.0;
    return status;
}
