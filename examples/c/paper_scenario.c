/* The paper's simulation (SPEC sec. 9) with nothing but the generated C and libm.
 *
 *   make example-c
 *   cc -std=c99 -O2 -Igenerated examples/c/paper_scenario.c generated/slungload_*.c -lm
 *
 * It fills the trajectory jets of p*(t) = (2 cos(pi t/5), 2 sin(pi t/5), 0.5 + 0.3 sin(pi t/2.5)),
 * runs slungload_simulate (RK4, dt = 0.01, 10 s) from the paper's initial state, and prints the
 * final tracking error and the smallest tensions.  Usage: paper_scenario [rk4|euler] [dt] [t_final]
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slungload_kernels.h"

#define PI 3.14159265358979323846

/* d^k/dt^k of A cos(w t) is A w^k cos(w t + k pi/2); likewise for sin. */
static void paper_jets(double t, double *jets)
{
    const double w1 = PI / 5.0, w2 = PI / 2.5;
    int k;
    for (k = 0; k < 5; ++k) {
        const double s1 = pow(w1, k), s2 = pow(w2, k), ph = k * PI / 2.0;
        double *d = jets + SLUNGLOAD_JETS_D0 + 3 * k; /* d^k p* / dt^k */
        d[0] = 2.0 * s1 * cos(w1 * t + ph);
        d[1] = 2.0 * s1 * sin(w1 * t + ph);
        d[2] = 0.3 * s2 * sin(w2 * t + ph);
    }
    jets[SLUNGLOAD_JETS_D0 + 2] += 0.5;
}

/* a finite number from the whole of `text`, or 0 (and a message) */
static int parse_number(const char *text, const char *name, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(*value)) {
        fprintf(stderr, "paper_scenario: %s must be a finite number; got '%s'\n", name, text);
        return 0;
    }
    return 1;
}

/* n(a, b) = (cos b sin a, sin b, cos a cos b) */
static void direction(double a, double b, double *n)
{
    n[0] = cos(b) * sin(a);
    n[1] = sin(b);
    n[2] = cos(a) * cos(b);
}

int main(int argc, char **argv)
{
    /* P = (m, m1, m2, l1, l2, w1, w2, g) and the gains (SPEC sec. 7), filled by name below */
    double P[SLUNGLOAD_P_SIZE], gains[SLUNGLOAD_GAINS_SIZE];
    /* the most samples this example allocates for (about 1 GB in all) */
    const long max_steps = 4000000L;
    int method = SLUNGLOAD_RK4;
    double dt = 0.01, t_final = 10.0, steps;
    long n_steps;
    double z0[SLUNGLOAD_Z_SIZE] = {0}, n1[3], n2[3], *jets, *z, *u, *T, err[3], tmin[2], final_jets[SLUNGLOAD_JETS_WIDTH];
    long k, n_valid = 0;
    int i, status;
    static const char *names[] = {[SLUNGLOAD_SIM_COMPLETED] = "completed", [SLUNGLOAD_SIM_LEFT_DOMAIN] = "left_domain",
                                  [SLUNGLOAD_SIM_SLACK_CABLE] = "slack_cable", [SLUNGLOAD_SIM_NON_FINITE] = "non_finite",
                                  [SLUNGLOAD_SIM_ATTITUDE_UNDEFINED] = "attitude_undefined",
                                  [SLUNGLOAD_SIM_BAD_ARGUMENT] = "bad_argument"};

    P[SLUNGLOAD_P_M] = 0.5;
    P[SLUNGLOAD_P_M1] = 1.4;
    P[SLUNGLOAD_P_M2] = 2.0;
    P[SLUNGLOAD_P_L1] = 0.5;
    P[SLUNGLOAD_P_L2] = 0.7;
    P[SLUNGLOAD_P_W1] = 0.4;
    P[SLUNGLOAD_P_W2] = 0.6;
    P[SLUNGLOAD_P_G] = 9.81;
    gains[SLUNGLOAD_GAINS_THETA_STAR] = PI / 6.0;
    gains[SLUNGLOAD_GAINS_K_THETA] = 1.21;
    gains[SLUNGLOAD_GAINS_K_OMEGA_THETA] = 2.2;
    gains[SLUNGLOAD_GAINS_K_PSI] = 1.44;
    gains[SLUNGLOAD_GAINS_K_OMEGA_PSI] = 1.92;
    gains[SLUNGLOAD_GAINS_K_P] = 1.5;
    gains[SLUNGLOAD_GAINS_K_V] = sqrt(2.0) * sqrt(1.5);
    gains[SLUNGLOAD_GAINS_S_P] = 0.6;
    gains[SLUNGLOAD_GAINS_S_V] = 0.6;
    gains[SLUNGLOAD_GAINS_BETA] = 0.1;
    gains[SLUNGLOAD_GAINS_K_A] = 3.0;
    gains[SLUNGLOAD_GAINS_K_D] = sqrt(2.0) * sqrt(3.0);
    gains[SLUNGLOAD_GAINS_K_VP] = 100.0;
    gains[SLUNGLOAD_GAINS_K_VD] = 200.0;
    gains[SLUNGLOAD_GAINS_K_R] = 2.5;
    if (argc > 4) {
        fprintf(stderr, "usage: paper_scenario [rk4|euler] [dt] [t_final]\n");
        return 2;
    }
    if (argc > 1) {
        if (strcmp(argv[1], "euler") == 0) {
            method = SLUNGLOAD_EULER;
        } else if (strcmp(argv[1], "rk4") != 0) {
            fprintf(stderr, "paper_scenario: the method must be rk4 or euler; got '%s'\n", argv[1]);
            return 2;
        }
    }
    if (argc > 2 && !parse_number(argv[2], "dt", &dt)) return 2;
    if (argc > 3 && !parse_number(argv[3], "t_final", &t_final)) return 2;
    if (!(dt > 0.0) || !(t_final >= 0.0)) {
        fprintf(stderr, "paper_scenario: dt must be > 0 and t_final >= 0; got dt = %g, t_final = %g\n", dt, t_final);
        return 2;
    }
    steps = floor(t_final / dt + 0.5);
    if (!(steps <= (double)max_steps)) { /* also keeps the malloc sizes below from overflowing */
        fprintf(stderr, "paper_scenario: t_final/dt = %g steps; this example runs at most %ld\n", steps, max_steps);
        return 2;
    }
    n_steps = (long)steps;
    direction(0.1, 0.15, n1);
    direction(-0.1, -0.15, n2);
    for (i = 0; i < 3; ++i) {
        z0[SLUNGLOAD_Z_P1 + i] = P[SLUNGLOAD_P_L1] * n1[i];
        z0[SLUNGLOAD_Z_P2 + i] = P[SLUNGLOAD_P_L2] * n2[i];
    }
    if (slungload_check_state(z0, P) != SLUNGLOAD_OK) {
        fprintf(stderr, "the initial state is not in the domain\n");
        return 2;
    }
    jets = malloc(sizeof(double) * SLUNGLOAD_JETS_WIDTH * (2 * n_steps + 1));
    z = malloc(sizeof(double) * SLUNGLOAD_Z_SIZE * (n_steps + 1));
    u = malloc(sizeof(double) * SLUNGLOAD_U_SIZE * (n_steps + 1));
    T = malloc(sizeof(double) * 2 * (n_steps + 1));
    if (!jets || !z || !u || !T) return 3;
    for (k = 0; k <= 2 * n_steps; ++k) paper_jets(k * (0.5 * dt), jets + SLUNGLOAD_JETS_WIDTH * k);

    status = slungload_simulate(n_steps, dt, method, z0, jets, SLUNGLOAD_JETS_WIDTH, P, gains, z, u, T, &n_valid,
                                NULL);
    if (status == SLUNGLOAD_SIM_BAD_ARGUMENT || n_valid < 1) {
        fprintf(stderr, "paper_scenario: slungload_simulate returned %s with %ld samples\n", names[status], n_valid);
        return 2;
    }

    tmin[0] = tmin[1] = HUGE_VAL;
    for (k = 0; k < n_valid; ++k)
        for (i = 0; i < 2; ++i)
            if (T[2 * k + i] < tmin[i]) tmin[i] = T[2 * k + i];
    paper_jets((n_valid - 1) * dt, final_jets);
    for (i = 0; i < 3; ++i)
        err[i] = z[SLUNGLOAD_Z_SIZE * (n_valid - 1) + SLUNGLOAD_Z_P + i] - final_jets[SLUNGLOAD_JETS_D0 + i];
    printf("status %s\n", names[status]);
    printf("samples %ld\n", n_valid);
    printf("final_time %.12e\n", (n_valid - 1) * dt);
    printf("final_position_error %.12e\n", sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2]));
    printf("min_tension_1 %.12e\n", tmin[0]);
    printf("min_tension_2 %.12e\n", tmin[1]);
    free(jets);
    free(z);
    free(u);
    free(T);
    return status == SLUNGLOAD_SIM_COMPLETED ? 0 : 1;
}
