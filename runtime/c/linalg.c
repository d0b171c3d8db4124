/* Three helpers of the runtime: two for arrays, one for the batches' lanes.  Hand-written; the
 * emitter copies this file verbatim into generated/slungload_kernels.c. */
#include "slungload_kernels.h"

#include <math.h>

/* Every entry finite: a - a is +0 for a finite a and NaN for inf or NaN, so the sum of those is 0
 * exactly when all are finite.  Four sums and no branch per entry: 4x faster than isfinite() entry by
 * entry on 48 entries (the checked kernels run it on their inputs and outputs).  Needs IEEE
 * arithmetic: -ffast-math would fold a - a to 0. */
int slungload_all_finite(const double *a, int n)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += a[i] - a[i];
        s1 += a[i + 1] - a[i + 1];
        s2 += a[i + 2] - a[i + 2];
        s3 += a[i + 3] - a[i + 3];
    }
    for (; i < n; ++i) s0 += a[i] - a[i];
    return (s0 + s1) + (s2 + s3) == 0.0;
}

void slungload_fill_nan(double *a, int n)
{
    int i;
    for (i = 0; i < n; ++i) a[i] = NAN;
}

/* 1 where the batches may use their AVX2 lanes (the CPU has AVX2), else 0 */
int slungload_lanes_available(void)
{
#if SLUNGLOAD_LANES_AVX
    return __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    return 0;
#endif
}
