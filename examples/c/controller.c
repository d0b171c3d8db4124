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
 * solve is singular (then u is NaN).  Stops at the end of input or at a line it cannot read. */
#include <stdio.h>

#include "slungload_kernels.h"

int main(void)
{
    static const double P[SLUNGLOAD_P_SIZE] = SLUNGLOAD_DEFAULT_PARAMS;
    static const double gains[SLUNGLOAD_GAINS_SIZE] = SLUNGLOAD_DEFAULT_GAINS;
    double z[SLUNGLOAD_Z_SIZE], jets[SLUNGLOAD_JETS_WIDTH], u[SLUNGLOAD_U_SIZE];
    for (;;) {
        int j, status;
        for (j = 0; j < SLUNGLOAD_Z_SIZE; ++j)
            if (scanf("%lf", &z[j]) != 1) return j == 0 ? 0 : 1;
        for (j = 0; j < SLUNGLOAD_JETS_WIDTH; ++j)
            if (scanf("%lf", &jets[j]) != 1) return 1;
        status = slungload_closed_loop_input(z, jets, P, gains, u);
        printf("%d", status);
        for (j = 0; j < SLUNGLOAD_U_SIZE; ++j) printf(" %.17g", u[j]);
        printf("\n");
    }
}
