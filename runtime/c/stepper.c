/* Closed-loop simulation in C (SPEC sec. 9): one Euler/RK4 loop over the steps, with the stop
 * record, and the two controllers it runs (the fully actuated law on a perturbable plant, and the
 * attitude loop of SPEC sec. 8).  Hand-written; the emitter copies this file verbatim into
 * generated/slungload_kernels.c.  It only calls the kernels and runtime/c/domain.c. */
#include "slungload_kernels.h"

#include <math.h>
#include <stddef.h>

/* a sample's controller record: the fully actuated loop keeps (u, limited), the attitude loop
 * (v, u_cl, r_star) */
#define SLUNGLOAD_RECORD_SIZE (SLUNGLOAD_V_SIZE + 2 * SLUNGLOAD_U_SIZE)

/* What the loop needs from a controller and its plant. */
typedef struct slungload_loop slungload_loop;
struct slungload_loop {
    int width;       /* entries of the state */
    long jets_width; /* entries of a jets row */
    int record;      /* entries of the controller record */
    long substeps;   /* 0: continuous feedback; m >= 1: the record held over m plant steps per sample */
    /* SLUNGLOAD_OK when the sample state can be controlled (manifold, domain, finiteness) */
    int (*check)(const slungload_loop *L, const double *z);
    /* the controller's record at state z, jets row `jets`, during the step from sample k */
    int (*control)(const slungload_loop *L, const double *z, const double *jets, long k, double *record);
    /* the plant's rate at z under the record, with the external forces row (or NULL) */
    void (*field)(const slungload_loop *L, const double *z, const double *record, const double *forces, double *zdot);
    /* the tensions at a sample */
    void (*tensions)(const slungload_loop *L, const double *z, const double *record, const double *forces, double *T);
    /* keep sample k's record in the caller's arrays */
    void (*store)(const slungload_loop *L, long k, const double *record);
    /* the state after a step: znext put back on the manifold */
    void (*finish)(const slungload_loop *L, const double *znext, double *out);
    const double *P, *Pt, *gains, *forces, *noise;
    const slungload_plant *plant;
    double *u, *v, *u_cl, *r_star;
    unsigned char *saturated;
};

/* the arguments every stepper shares; SLUNGLOAD_SIM_BAD_ARGUMENT when one is unusable */
int slungload_check_run(long n_steps, double dt, int method, long jets_width, long expected_width)
{
    if (n_steps < 0 || !(dt > 0.0) || !isfinite(dt)) return SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (method != SLUNGLOAD_EULER && method != SLUNGLOAD_RK4) return SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (jets_width != expected_width) return SLUNGLOAD_SIM_BAD_ARGUMENT;
    return SLUNGLOAD_SIM_COMPLETED;
}

/* the stop record: where (sample `step`, or RK4 stage 2..4 of the step from it), why, at which state */
void slungload_record_stop(slungload_stop *stop, long step, int stage, int reason, const double *state, int width)
{
    int j;
    if (!stop) return;
    stop->step = step;
    stop->stage = stage;
    stop->substep = 0;
    stop->reason = reason;
    stop->tensions[0] = stop->tensions[1] = 0.0;
    for (j = 0; j < SLUNGLOAD_ZBAR_SIZE; ++j) stop->state[j] = j < width ? state[j] : 0.0;
}

/* the outcome of a check or kernel that failed at a state (outcome in slungload_codegen/sim/status.py) */
int slungload_sim_outcome(int kernel_status)
{
    if (kernel_status == SLUNGLOAD_NOT_FINITE) return SLUNGLOAD_SIM_NON_FINITE;
    if (kernel_status == SLUNGLOAD_ATTITUDE_UNDEFINED) return SLUNGLOAD_SIM_ATTITUDE_UNDEFINED;
    return SLUNGLOAD_SIM_LEFT_DOMAIN;
}

/* One Euler or RK4 step of h from z, whose rate k1 is known.  Continuous feedback (held == NULL):
 * the controller is evaluated at every RK4 stage, with the jets rows jmid, jend; sampled-data
 * control: the held record is used at every stage.  Fmid, Fend: the forces rows at the step's middle
 * and end (or NULL).  Returns SLUNGLOAD_OK, or the status of the stage that failed (then *failed =
 * 2..4 and zs holds its state). */
static int slungload_step(const slungload_loop *L, const double *z, const double *k1, double h, int method,
                          const double *held, const double *jmid, const double *jend, long k, const double *Fmid,
                          const double *Fend, double *zs, double *znext, int *failed)
{
    double k2[SLUNGLOAD_ZBAR_SIZE], k3[SLUNGLOAD_ZBAR_SIZE], k4[SLUNGLOAD_ZBAR_SIZE], rec_s[SLUNGLOAD_RECORD_SIZE];
    const double *stage_jets[3], *stage_F[3], *prev = k1;
    double *stage_k[3];
    const int w = L->width;
    int j, st, s;
    if (method == SLUNGLOAD_EULER) {
        for (j = 0; j < w; ++j) znext[j] = z[j] + h * k1[j];
        return SLUNGLOAD_OK;
    }
    stage_jets[0] = stage_jets[1] = jmid;
    stage_jets[2] = jend;
    stage_F[0] = stage_F[1] = Fmid;
    stage_F[2] = Fend;
    stage_k[0] = k2;
    stage_k[1] = k3;
    stage_k[2] = k4;
    for (st = 0; st < 3; ++st) {
        const double c = st < 2 ? 0.5 * h : h;
        for (j = 0; j < w; ++j) zs[j] = z[j] + c * prev[j];
        if (held) {
            L->field(L, zs, held, stage_F[st], stage_k[st]);
        } else {
            s = L->control(L, zs, stage_jets[st], k, rec_s);
            if (s != SLUNGLOAD_OK) {
                *failed = st + 2;
                return s;
            }
            L->field(L, zs, rec_s, stage_F[st], stage_k[st]);
        }
        prev = stage_k[st];
    }
    for (j = 0; j < w; ++j) znext[j] = z[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    return SLUNGLOAD_OK;
}

/* The loop: samples k = 0..n_steps, each checked, controlled and stored, then the step to the next
 * sample.  Continuous feedback (L->substeps == 0): one Euler or RK4 step of dt, the controller
 * evaluated at every stage, and the projection.  Sampled-data control (L->substeps = m >= 1): the
 * sample's record is held (zero-order hold) over m steps of dt/m, each projected; the tensions are
 * checked after each of them too (a cable that goes slack between samples stops the run there). */
static int slungload_run(const slungload_loop *L, long n_steps, double dt, int method, const double *z0,
                         const double *jets, double *z, double *T, long *n_valid, slungload_stop *stop)
{
    const int w = L->width;
    const long jw = L->jets_width, m = L->substeps > 0 ? L->substeps : 1;
    const double h = dt / (double)m;
    long k, sub;
    int j, s, st = 0, status = SLUNGLOAD_SIM_COMPLETED;
    double zs[SLUNGLOAD_ZBAR_SIZE], k1[SLUNGLOAD_ZBAR_SIZE], znext[SLUNGLOAD_ZBAR_SIZE], zc[SLUNGLOAD_ZBAR_SIZE],
        Tc[2], rec[SLUNGLOAD_RECORD_SIZE];
    slungload_record_stop(stop, n_steps, 0, SLUNGLOAD_OK, NULL, 0);
    for (j = 0; j < w; ++j) z[j] = z0[j];
    for (k = 0; k <= n_steps; ++k) {
        double *zk = z + w * k, *Tk = T + 2 * k;
        const double *jk = jets + jw * (2 * k);
        const double *Fk = L->forces ? L->forces + SLUNGLOAD_F_SIZE * (2 * k * m) : NULL;
        s = L->check(L, zk);
        if (s == SLUNGLOAD_OK) s = L->control(L, zk, jk, k, rec);
        if (s != SLUNGLOAD_OK) {
            status = slungload_sim_outcome(s);
            slungload_record_stop(stop, k, 0, s, zk, w);
            break;
        }
        L->store(L, k, rec);
        L->tensions(L, zk, rec, Fk, Tk);
        if (!slungload_all_finite(rec, L->record) || !slungload_all_finite(Tk, 2)) {
            status = SLUNGLOAD_SIM_NON_FINITE;
            slungload_record_stop(stop, k, 0, SLUNGLOAD_NOT_FINITE, zk, w);
            break;
        }
        if (!(Tk[0] > 0.0 && Tk[1] > 0.0)) {
            status = SLUNGLOAD_SIM_SLACK_CABLE;
            slungload_record_stop(stop, k, 0, SLUNGLOAD_OK, zk, w);
            break;
        }
        *n_valid = k + 1;
        if (k == n_steps) break;
        L->field(L, zk, rec, Fk, k1);
        if (L->substeps == 0) {
            s = slungload_step(L, zk, k1, dt, method, NULL, jk + jw, jk + 2 * jw, k, Fk ? Fk + SLUNGLOAD_F_SIZE : NULL,
                               Fk ? Fk + 2 * SLUNGLOAD_F_SIZE : NULL, zs, znext, &st);
            if (s != SLUNGLOAD_OK) {
                status = slungload_sim_outcome(s);
                slungload_record_stop(stop, k, st, s, zs, w);
                break;
            }
            L->finish(L, znext, zk + w);
            continue;
        }
        for (j = 0; j < w; ++j) zc[j] = zk[j];
        for (sub = 0; sub < m; ++sub) {
            const double *Fs = L->forces ? L->forces + SLUNGLOAD_F_SIZE * (2 * (k * m + sub)) : NULL;
            if (sub > 0) L->field(L, zc, rec, Fs, k1);
            slungload_step(L, zc, k1, h, method, rec, NULL, NULL, k, Fs ? Fs + SLUNGLOAD_F_SIZE : NULL,
                           Fs ? Fs + 2 * SLUNGLOAD_F_SIZE : NULL, zs, znext, &st);
            if (sub == m - 1) {
                L->finish(L, znext, zk + w);
                break;
            }
            L->finish(L, znext, zc);
            L->tensions(L, zc, rec, Fs ? Fs + 2 * SLUNGLOAD_F_SIZE : NULL, Tc);
            if (!slungload_all_finite(zc, w) || !slungload_all_finite(Tc, 2) || !(Tc[0] > 0.0 && Tc[1] > 0.0)) {
                const int finite = slungload_all_finite(zc, w) && slungload_all_finite(Tc, 2);
                status = finite ? SLUNGLOAD_SIM_SLACK_CABLE : SLUNGLOAD_SIM_NON_FINITE;
                slungload_record_stop(stop, k, 0, finite ? SLUNGLOAD_OK : SLUNGLOAD_NOT_FINITE, zc, w);
                if (stop) {
                    stop->substep = (int)(sub + 1);
                    stop->tensions[0] = Tc[0];
                    stop->tensions[1] = Tc[1];
                }
                break;
            }
        }
        if (status != SLUNGLOAD_SIM_COMPLETED) break;
    }
    return status;
}

/* ---- the fully actuated law on a (perturbable) plant -------------------------------------------- */

/* u_i <- u_i * min(1, limit_i/|u_i|); returns 1 if either vehicle was limited */
int slungload_limit_thrust(double *u, const slungload_plant *plant)
{
    int i, j, active = 0;
    if (!plant) return 0;
    for (i = 0; i < 2; ++i) {
        double *ui = u + SLUNGLOAD_U_U1 + 3 * i;
        const double n = sqrt(ui[0] * ui[0] + ui[1] * ui[1] + ui[2] * ui[2]);
        if (n > plant->thrust_limit[i]) {
            for (j = 0; j < 3; ++j) ui[j] *= plant->thrust_limit[i] / n;
            active = 1;
        }
    }
    return active;
}

static int slungload_fa_check(const slungload_loop *L, const double *z)
{
    return slungload_check_state(z, L->Pt);
}

/* the controller's input at a state; with noise, at the measured state z + noise projected onto the
 * manifold (the controller computes n_i, theta, psi with the cable lengths l_i, so it must see a
 * state on the manifold); limited by the plant.  record = (u, limited) */
static int slungload_fa_control(const slungload_loop *L, const double *z, const double *jets, long k, double *record)
{
    double zm[SLUNGLOAD_Z_SIZE], zp[SLUNGLOAD_Z_SIZE];
    int j, s;
    if (L->noise) {
        const double *nk = L->noise + SLUNGLOAD_Z_SIZE * k; /* held over the step */
        for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) zm[j] = z[j] + nk[j];
        slungload_project(zm, L->P, zp);
        s = slungload_closed_loop_input(zp, jets, L->P, L->gains, record);
    } else {
        s = slungload_closed_loop_input(z, jets, L->P, L->gains, record);
    }
    record[SLUNGLOAD_U_SIZE] = s == SLUNGLOAD_OK ? (double)slungload_limit_thrust(record, L->plant) : 0.0;
    return s;
}

static void slungload_fa_field(const slungload_loop *L, const double *z, const double *record, const double *forces,
                               double *zdot)
{
    if (forces)
        slungload_forced_vector_field(z, record, forces, L->Pt, zdot);
    else
        slungload_vector_field(z, record, L->Pt, zdot);
}

static void slungload_fa_tensions(const slungload_loop *L, const double *z, const double *record,
                                  const double *forces, double *T)
{
    if (forces)
        slungload_forced_tensions(z, record, forces, L->Pt, T);
    else
        slungload_tensions(z, record, L->Pt, T);
}

static void slungload_fa_store(const slungload_loop *L, long k, const double *record)
{
    int j;
    for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) L->u[SLUNGLOAD_U_SIZE * k + j] = record[j];
    if (L->saturated) L->saturated[k] = (unsigned char)(record[SLUNGLOAD_U_SIZE] != 0.0);
}

static void slungload_fa_finish(const slungload_loop *L, const double *znext, double *out)
{
    slungload_project(znext, L->Pt, out);
}

int slungload_simulate_plant(long n_steps, double dt, int method, const double *z0, const double *jets,
                             long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                             double *z, double *u, double *T, unsigned char *saturated, long *n_valid,
                             slungload_stop *stop)
{
    slungload_loop L;
    int status;
    if (n_valid) *n_valid = 0;
    status = slungload_check_run(n_steps, dt, method, jets_width, SLUNGLOAD_JETS_WIDTH);
    if (!z0 || !jets || !P || !gains || !z || !u || !T || !n_valid) status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (plant && (!(plant->thrust_limit[0] > 0.0 && plant->thrust_limit[1] > 0.0) || plant->substeps < 0))
        status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (status != SLUNGLOAD_SIM_COMPLETED) {
        slungload_record_stop(stop, 0, 0, SLUNGLOAD_OK, NULL, 0);
        return status;
    }
    L.width = SLUNGLOAD_Z_SIZE;
    L.jets_width = SLUNGLOAD_JETS_WIDTH;
    L.record = SLUNGLOAD_U_SIZE + 1;
    L.substeps = plant ? plant->substeps : 0;
    L.check = slungload_fa_check;
    L.control = slungload_fa_control;
    L.field = slungload_fa_field;
    L.tensions = slungload_fa_tensions;
    L.store = slungload_fa_store;
    L.finish = slungload_fa_finish;
    L.P = P;
    L.Pt = plant && plant->P ? plant->P : P;
    L.gains = gains;
    L.forces = plant ? plant->forces : NULL;
    L.noise = plant ? plant->noise : NULL;
    L.plant = plant;
    L.u = u;
    L.v = L.u_cl = L.r_star = NULL;
    L.saturated = saturated;
    return slungload_run(&L, n_steps, dt, method, z0, jets, z, T, n_valid, stop);
}

int slungload_simulate(long n_steps, double dt, int method, const double *z0, const double *jets, long jets_width,
                       const double *P, const double *gains, double *z, double *u, double *T, long *n_valid,
                       slungload_stop *stop)
{
    return slungload_simulate_plant(n_steps, dt, method, z0, jets, jets_width, P, gains, NULL, z, u, T, NULL,
                                    n_valid, stop);
}

/* ---- the attitude loop (SPEC sec. 8) -------------------------------------------------------------- */

#define SLUNGLOAD_REC_U_CL SLUNGLOAD_V_SIZE                        /* record = (v, u_cl, r_star) */
#define SLUNGLOAD_REC_R_STAR (SLUNGLOAD_V_SIZE + SLUNGLOAD_U_SIZE)

static int slungload_att_check(const slungload_loop *L, const double *zbar)
{
    int s = slungload_check_state(zbar, L->P);
    if (s == SLUNGLOAD_OK && !slungload_all_finite(zbar + SLUNGLOAD_ZBAR_R1, 6)) s = SLUNGLOAD_NOT_FINITE;
    return s;
}

static int slungload_att_control(const slungload_loop *L, const double *zbar, const double *jets, long k,
                                 double *record)
{
    (void)k;
    return slungload_attitude_input(zbar, jets, L->P, L->gains, record, record + SLUNGLOAD_REC_U_CL,
                                    record + SLUNGLOAD_REC_R_STAR);
}

static void slungload_att_field(const slungload_loop *L, const double *zbar, const double *record,
                                const double *forces, double *zdot)
{
    (void)forces;
    slungload_attitude_vector_field(zbar, record, L->P, zdot);
}

/* the forces of vehicles pushing along r_i: u_i = U_i r_i */
static void slungload_att_tensions(const slungload_loop *L, const double *zbar, const double *record,
                                   const double *forces_row, double *T)
{
    double forces[SLUNGLOAD_U_SIZE];
    int i, j;
    (void)forces_row;
    for (i = 0; i < 2; ++i)
        for (j = 0; j < 3; ++j)
            forces[SLUNGLOAD_U_U1 + 3 * i + j] = record[SLUNGLOAD_V_U1 + i] * zbar[SLUNGLOAD_ZBAR_R1 + 3 * i + j];
    slungload_tensions(zbar, forces, L->P, T);
}

static void slungload_att_store(const slungload_loop *L, long k, const double *record)
{
    int j;
    for (j = 0; j < SLUNGLOAD_V_SIZE; ++j) L->v[SLUNGLOAD_V_SIZE * k + j] = record[j];
    for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) L->u_cl[SLUNGLOAD_U_SIZE * k + j] = record[SLUNGLOAD_REC_U_CL + j];
    for (j = 0; j < 6; ++j) L->r_star[6 * k + j] = record[SLUNGLOAD_REC_R_STAR + j];
}

/* z projected, r_i normalised */
static void slungload_att_finish(const slungload_loop *L, const double *znext, double *out)
{
    int i, j;
    slungload_project(znext, L->P, out);
    for (j = SLUNGLOAD_ZBAR_R1; j < SLUNGLOAD_ZBAR_SIZE; ++j) out[j] = znext[j];
    for (i = 0; i < 2; ++i) {
        double *r = out + SLUNGLOAD_ZBAR_R1 + 3 * i;
        const double norm = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        for (j = 0; j < 3; ++j) r[j] /= norm;
    }
}

int slungload_simulate_attitude(long n_steps, double dt, int method, const double *zbar0, const double *jets,
                                long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                                double *zbar, double *v, double *u_cl, double *r_star, double *T, long *n_valid,
                                slungload_stop *stop)
{
    slungload_loop L;
    int status;
    if (n_valid) *n_valid = 0;
    status = slungload_check_run(n_steps, dt, method, jets_width, SLUNGLOAD_ATTITUDE_JETS_WIDTH);
    if (!zbar0 || !jets || !P || !gains || !zbar || !v || !u_cl || !r_star || !T || !n_valid)
        status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    /* the attitude loop takes the plant's sampling only: no other parameters, forces, noise or limits */
    if (plant && (plant->P || plant->forces || plant->noise || plant->substeps < 0 || !isinf(plant->thrust_limit[0]) ||
                  !isinf(plant->thrust_limit[1])))
        status = SLUNGLOAD_SIM_BAD_ARGUMENT;
    if (status != SLUNGLOAD_SIM_COMPLETED) {
        slungload_record_stop(stop, 0, 0, SLUNGLOAD_OK, NULL, 0);
        return status;
    }
    L.width = SLUNGLOAD_ZBAR_SIZE;
    L.jets_width = SLUNGLOAD_ATTITUDE_JETS_WIDTH;
    L.record = SLUNGLOAD_RECORD_SIZE;
    L.substeps = plant ? plant->substeps : 0;
    L.check = slungload_att_check;
    L.control = slungload_att_control;
    L.field = slungload_att_field;
    L.tensions = slungload_att_tensions;
    L.store = slungload_att_store;
    L.finish = slungload_att_finish;
    L.P = L.Pt = P;
    L.gains = gains;
    L.forces = L.noise = NULL;
    L.plant = NULL;
    L.u = NULL;
    L.v = v;
    L.u_cl = u_cl;
    L.r_star = r_star;
    L.saturated = NULL;
    return slungload_run(&L, n_steps, dt, method, zbar0, jets, zbar, T, n_valid, stop);
}
