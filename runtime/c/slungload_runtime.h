/* Hand-written part of the C API (runtime/c/slungload_runtime.h): the checks, the projection and
 * the closed-loop steppers of SPEC sec. 9.  The emitter copies it verbatim into
 * generated/slungload_kernels.h, after the generated kernels and the layout constants it uses. */

/* Where and why a run stopped (the steppers' last argument; NULL if not wanted).
 *   step     the run stopped at sample `step` (stage 0, substep 0), or during the step from t_step
 *   stage    0: the sample itself failed; 2, 3, 4: that RK4 stage of the step from t_step failed
 *   substep  sampled-data control only: j >= 1 when the plant failed (a slack cable, a value that is
 *            not finite) after its j-th substep of the step from t_step, at t_step + j dt/m
 *   reason   the SLUNGLOAD_* status of the check or kernel that failed at `state` (SLUNGLOAD_OK for a
 *            completed run, a slack cable or a bad argument)
 *   state    the state at which it failed: the sample, the RK4 stage state or the substep's state
 *            (SLUNGLOAD_Z_SIZE entries; SLUNGLOAD_ZBAR_SIZE for the attitude loop; the rest 0)
 *   tensions the tensions at that substep (substep >= 1 only) */
typedef struct {
    long step;
    int stage;
    int substep;
    int reason;
    double state[SLUNGLOAD_ZBAR_SIZE];
    double tensions[2];
} slungload_stop;

/* The true plant, where it differs from the controller's model (robustness studies), and how the
 * controller is sampled.
 *   P             true parameters (SLUNGLOAD_P_SIZE); NULL: the controller's
 *   forces        (2 n_steps + 1) x SLUNGLOAD_F_SIZE external forces (F on the load, F1, F2 on the
 *                 vehicles) [N] at t = j dt/2; NULL: none
 *   noise         (n_steps + 1) x SLUNGLOAD_Z_SIZE added to the state the controller sees at t_k
 *                 (held over the step); the measured state is projected onto the manifold before the
 *                 controller uses it (slungload_project); NULL: none
 *   thrust_limit  |u_i| <= thrust_limit[i] (> 0), direction kept; HUGE_VAL: no limit
 *   substeps      0: continuous feedback (the controller at every RK4 stage).  m >= 1: sampled-data
 *                 control: the controller is evaluated at the samples t_k = k dt only and its output
 *                 held (zero-order hold) while the plant integrates m steps of dt/m (Euler or RK4,
 *                 each projected); `forces` then has 2 n_steps m + 1 rows, at t = j dt/(2m) */
typedef struct {
    const double *P;
    const double *forces;
    const double *noise;
    double thrust_limit[2];
    long substeps;
} slungload_plant;

/* slungload_check_domain: is z in the controller domain Z~ (SPEC sec. 4), with the cable
 * directions taken as (p_i - p)/|p_i - p|?  The manifold is not checked.  Returns SLUNGLOAD_OK,
 * SLUNGLOAD_OUTSIDE_DOMAIN or SLUNGLOAD_NOT_FINITE.  slungload_input_transform and
 * slungload_closed_loop_input start with this check and return its status (outputs NaN). */
int slungload_check_domain(const double *z, const double *P);

/* slungload_check_transformed: is the transformed state x in X~ (SPEC sec. 6): |n| = 1 (to
 * SLUNGLOAD_MANIFOLD_TOL, less a relative 1e-9, so that it never accepts what the Python check
 * refuses) and 0 < theta < theta_max (pi, or pi/4 where the cable-angle law lives)?
 * Returns SLUNGLOAD_OK or SLUNGLOAD_OUTSIDE_DOMAIN; x must be finite. */
int slungload_check_transformed(const double *x, double theta_max);

/* slungload_check_state: is z on the constraint manifold (relative tolerance
 * SLUNGLOAD_MANIFOLD_TOL) and in the controller domain Z~?
 * Returns SLUNGLOAD_OK, SLUNGLOAD_OFF_MANIFOLD, SLUNGLOAD_OUTSIDE_DOMAIN or SLUNGLOAD_NOT_FINITE. */
int slungload_check_state(const double *z, const double *P);

/* slungload_project: out = z projected onto the manifold: keep p and v;
 * p_i <- p + l_i (p_i - p)/|p_i - p|;  v_i <- v + (l_i/|p_i - p|) Pi(n_i) (v_i - v).
 * out may not alias z. */
void slungload_project(const double *z, const double *P, double *out);

/* slungload_project_cables: slungload_project of the cables whose flag in cables (2) is nonzero only
 * (the hybrid cables' taut ones, SPEC sec. 11); the others are copied as they are. */
void slungload_project_cables(const double *z, const double *P, const double *cables, double *out);

/* slungload_simulate: the closed loop zdot = Z(z, u_cl(t, z)) from z0, n_steps >= 0 steps of dt [s].
 *   method  SLUNGLOAD_EULER: z_{k+1} = project(z_k + dt Z(z_k, u_cl(t_k, z_k)))
 *           SLUNGLOAD_RK4:   classical RK4, then the same projection.  The RK4 stage states are off
 *           the manifold by O(dt^2); u_cl there is the smooth extension of the generated formulas
 *   jets    (2 n_steps + 1) x jets_width: the trajectory jets (see slungload_nu_cl) at t = j dt/2,
 *           j = 0 .. 2 n_steps (Euler reads the even rows only); jets_width must be
 *           SLUNGLOAD_JETS_WIDTH
 *   P, gains as for slungload_closed_loop_input
 *   z  (n_steps + 1) x SLUNGLOAD_Z_SIZE, u (n_steps + 1) x SLUNGLOAD_U_SIZE, T (n_steps + 1) x 2:
 *           the samples at t_k = k dt, u_k = u_cl(t_k, z_k), T_k = tensions(z_k, u_k)
 *   n_valid number of valid samples written.  The run stops at the first sample k that is not
 *           finite, leaves Z~ (or the manifold), has u_cl undefined or a tension <= 0 (then
 *           n_valid = k and row k of z holds that state), or during the step from sample k when
 *           u_cl is undefined at one of its RK4 stages (then n_valid = k + 1: sample k is valid).
 *   stop    where and why it stopped (see slungload_stop); may be NULL
 * Returns SLUNGLOAD_SIM_COMPLETED, SLUNGLOAD_SIM_LEFT_DOMAIN, SLUNGLOAD_SIM_SLACK_CABLE,
 * SLUNGLOAD_SIM_NON_FINITE or SLUNGLOAD_SIM_BAD_ARGUMENT.  No allocation; thread-safe. */
int slungload_simulate(long n_steps, double dt, int method, const double *z0, const double *jets, long jets_width,
                       const double *P, const double *gains, double *z, double *u, double *T, long *n_valid,
                       slungload_stop *stop);

/* slungload_simulate_plant: slungload_simulate with the true plant `plant` (NULL: the model itself,
 * exactly slungload_simulate).  saturated (n_steps + 1, or NULL) flags the samples where a thrust
 * limit was active. */
int slungload_simulate_plant(long n_steps, double dt, int method, const double *z0, const double *jets,
                             long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                             double *z, double *u, double *T, unsigned char *saturated, long *n_valid,
                             slungload_stop *stop);

/* slungload_simulate_attitude: the attitude loop of SPEC sec. 8 from zbar0 = (z, r1, r2).
 *   plant   NULL, or only its `substeps` (sampled-data control; P, forces, noise NULL, limits HUGE_VAL)
 *   Euler: z <- project(z + dt Z(z, (U1 r1, U2 r2))), r_i <- normalise(r_i + dt w_ri x r_i);
 *   RK4: classical RK4 on zbar, then the same projection and normalisation.
 *   jets    (2 n_steps + 1) x jets_width: (p*, ..., p*^(5)) at t = j dt/2 (the law needs p*^(5));
 *           jets_width must be SLUNGLOAD_ATTITUDE_JETS_WIDTH
 *   zbar (n_steps + 1) x SLUNGLOAD_ZBAR_SIZE, v x SLUNGLOAD_V_SIZE (U1, U2, w_r1, w_r2),
 *           u_cl x SLUNGLOAD_U_SIZE, r_star x 6, T x 2: the samples.
 * Stops like slungload_simulate, and with SLUNGLOAD_SIM_ATTITUDE_UNDEFINED where the law is
 * undefined (at a sample or an RK4 stage).  No allocation; thread-safe. */
int slungload_simulate_attitude(long n_steps, double dt, int method, const double *zbar0, const double *jets,
                                long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                                double *zbar, double *v, double *u_cl, double *r_star, double *T, long *n_valid,
                                slungload_stop *stop);

/* Hybrid cables (SPEC sec. 11): the re-tightening rule.
 *   restitution   e in [0, 1]: the separation speed after a re-tightening is e times the closing speed
 *   stick_speed   [m/s] >= 0: a re-tightening slower than this is plastic and held taut (with the other
 *                 cable if it is taut): the rule that ends accumulating impacts
 *   refuse_slack  1: a sample with a slack cable stops the run (SLUNGLOAD_SIM_LEFT_DOMAIN, reason
 *                 SLUNGLOAD_OFF_MANIFOLD): the controller refuses states off the manifold; 0: it acts
 *                 on their projection */
typedef struct {
    double restitution;
    double stick_speed;
    int refuse_slack;
} slungload_cables;

/* One event of a hybrid run's cable log.
 *   t           when [s], located inside the plant step
 *   cable       1 or 2
 *   kind        SLUNGLOAD_EVENT_SLACK (went slack), SLUNGLOAD_EVENT_TAUT (snapped taut, restitution rule) or
 *               SLUNGLOAD_EVENT_STICK (snapped taut slower than the stick speed)
 *   impulse     [N s] along the cable (taut and stick events)
 *   other_impulse  [N s] along the other cable, taut and held with it (0 if it was slack or released)
 *   speed       the closing speed n_i.(v_i - v) before [m/s] (taut and stick events)
 *   shortening  the most |p_i - p| fell below l_i in the slack interval this event ends [m] */
typedef struct {
    double t;
    int cable;
    int kind;
    double impulse;
    double other_impulse;
    double speed;
    double shortening;
} slungload_cable_event;

/* slungload_simulate_hybrid: the fully actuated law, sampled (plant->substeps = m >= 1), on our model
 * with slack-capable cables: each plant step locates the events inside it (a taut cable's tension
 * crossing zero, a slack cable reaching its length) and applies them (slack; an impulse by the rule of
 * `cables`).  The algorithm and the rule: slungload_codegen/sim/hybrid.py, which this function mirrors.
 *   plant    as for slungload_simulate_plant (not NULL)
 *   z, u, T  the samples as for slungload_simulate (T: the tensions of the sample's cable mode, 0 on a
 *            slack cable); saturated (n_steps + 1); taut (n_steps + 1) x 2: the cable modes (1 taut)
 *   events   the cable log, max_events entries; *n_events: how many events the run had (more than
 *            max_events: the log holds the first max_events, run again with a larger one)
 *   open_shortening  (2): the most each cable still slack at the end has shortened in its interval
 *   stop     as for slungload_simulate; stage 1: the measured state failed its check (state holds it)
 * Stops where the measured state cannot be controlled, with SLUNGLOAD_SIM_SLACK_CABLE after more than
 * SLUNGLOAD_HYBRID_MAX_EVENTS events in one plant step (substep names it), SLUNGLOAD_SIM_NON_FINITE,
 * or SLUNGLOAD_SIM_BAD_ARGUMENT.  No allocation; thread-safe. */
int slungload_simulate_hybrid(long n_steps, double dt, int method, const double *z0, const double *jets,
                              long jets_width, const double *P, const double *gains, const slungload_plant *plant,
                              const slungload_cables *cables, double *z, double *u, double *T,
                              unsigned char *saturated, unsigned char *taut, slungload_cable_event *events,
                              long max_events, long *n_events, double *open_shortening, long *n_valid,
                              slungload_stop *stop);

/* Internal helpers shared by the runtime files (not a stable API). */
int slungload_all_finite(const double *a, int n);
void slungload_fill_nan(double *a, int n);
/* the steppers' (runtime/c/stepper.c): the shared argument checks, the stop record, the outcome of a
 * failed check, the thrust limit (1 where it was active) */
int slungload_check_run(long n_steps, double dt, int method, long jets_width, long expected_width);
void slungload_record_stop(slungload_stop *stop, long step, int stage, int reason, const double *state, int width);
int slungload_sim_outcome(int kernel_status);
int slungload_limit_thrust(double *u, const slungload_plant *plant);

/* Batches (slungload_NAME_batch, ..._batch_checked) evaluate SLUNGLOAD_LANES points at a time,
 * vectorized across the points, where the compiler and the CPU allow it: GCC or Clang on x86-64,
 * with AVX2 detected at run time (slungload_lanes_available); elsewhere, or compiled with
 * -DSLUNGLOAD_NO_LANES, one point at a time.  The lanes do the one-point kernel's operations in its
 * order, without FMA, so both give the same bits. */
#define SLUNGLOAD_LANES 4
#if !defined(SLUNGLOAD_NO_LANES) && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SLUNGLOAD_LANES_AVX 1
#else
#define SLUNGLOAD_LANES_AVX 0
#endif
int slungload_lanes_available(void);
