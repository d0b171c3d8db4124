/* The controller alone, as it would be embedded on a vehicle's computer: u_cl(t, z) of SPEC sec. 7
 * (paper eq. 9) at the paper's parameters and gains, with nothing but the generated C and libm.
 *
 *   make example-controller
 *   cc -std=c99 -O2 -ffunction-sections -fdata-sections -Igenerated examples/c/controller.c \
 *      generated/slungload_*.c -Wl,--gc-sections -lm
 *
 * With --gc-sections the linker keeps only what slungload_closed_loop_input reaches (the domain
 * check, g, nu_cl and the closed-form ubar): none of the steppers, rates or batches.  The
 * parameters and gains are the header's SLUNGLOAD_DEFAULT_PARAMS and SLUNGLOAD_DEFAULT_GAINS
 * (the defaults of slungload_codegen.params).
 *
 * Reads lines of 33 numbers from stdin: the state z (18, in the order of SLUNGLOAD_Z_*) and the
 * jets row (15: p*, p*', ..., p*^(4)); writes for each the status and u_cl = (u1, u2) [N]:
 *   status u1x u1y u1z u2x u2y u2z
 * A status other than SLUNGLOAD_OK (0) means the state is outside the controller's domain or the
 * solve is singular (then u is NaN).  Stops at the end of input (exit 0), or at a number it cannot read
 * (exit 2, saying which on stderr). */
#include <stdio.h>

#include "slungload_kernels.h"

/* A line that is not 33 numbers, or that ends early: say so on stderr and exit 2 (not 0). */
static int unreadable(const char *what, int j)
{
    fprintf(stderr, "controller: could not read %s[%d] as a number (or the input ended inside a line)\n", what, j);
    return 2;
}

int main(void)
{
    static const double P[SLUNGLOAD_P_SIZE] = SLUNGLOAD_DEFAULT_PARAMS;
    static const double gains[SLUNGLOAD_GAINS_SIZE] = SLUNGLOAD_DEFAULT_GAINS;
    double z[SLUNGLOAD_Z_SIZE], jets[SLUNGLOAD_JETS_WIDTH], u[SLUNGLOAD_U_SIZE];
    for (;;) {
        int j, status;
        for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j) {
            int read = scanf("%lf", &z[j]);
            if (read == EOF && j == 0) return 0; /* the end of the input, between two lines */
            if (read != 1) return unreadable("z", j);
        }
        for (j = 0; j < SLUNGLOAD_JETS_WIDTH; ++j)
            if (scanf("%lf", &jets[j]) != 1) return unreadable("jets", j);
        status = slungload_closed_loop_input(z, jets, P, gains, u);
        printf("%d", status);
        for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) printf(" %.17g", u[j]);
        printf("\n");
    }
}
