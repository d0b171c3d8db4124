/* The batch kernels' lanes: SLUNGLOAD_LANES points as one vector (GCC/Clang vector extensions),
 * compiled for AVX2 and chosen at run time (slungload_lanes_available).  The operators act lane by
 * lane, the square root is the vector instruction and the other math functions call libm per lane;
 * no FMA, so every lane rounds as the one-point kernel does.  Hand-written; the emitter copies this
 * file verbatim into generated/slungload_kernels.c before the kernels, whose lanes
 * (derive/printing.py, LaneCPrinter) call these helpers: one for each math function that printer
 * writes. */
#include "slungload_kernels.h"

#include <math.h>

#if SLUNGLOAD_LANES_AVX
#define SLUNGLOAD_LANES_TARGET __attribute__((target("avx2")))
typedef double slungload_v4d __attribute__((vector_size(SLUNGLOAD_LANES * sizeof(double))));

SLUNGLOAD_LANES_TARGET static inline slungload_v4d slungload_v_sqrt(slungload_v4d a)
{
    return __builtin_ia32_sqrtpd256(a);
}
#define SLUNGLOAD_V_LIBM1(f)                                                            \
    SLUNGLOAD_LANES_TARGET static inline slungload_v4d slungload_v_##f(slungload_v4d a) \
    {                                                                                   \
        slungload_v4d r;                                                                \
        int j;                                                                          \
        for (j = 0; j < SLUNGLOAD_LANES; ++j) r[j] = f(a[j]);                           \
        return r;                                                                       \
    }
#define SLUNGLOAD_V_LIBM2(f)                                                                             \
    SLUNGLOAD_LANES_TARGET static inline slungload_v4d slungload_v_##f(slungload_v4d a, slungload_v4d b) \
    {                                                                                                    \
        slungload_v4d r;                                                                                 \
        int j;                                                                                           \
        for (j = 0; j < SLUNGLOAD_LANES; ++j) r[j] = f(a[j], b[j]);                                      \
        return r;                                                                                        \
    }
SLUNGLOAD_V_LIBM1(acos)
SLUNGLOAD_V_LIBM1(asin)
SLUNGLOAD_V_LIBM1(atan)
SLUNGLOAD_V_LIBM1(cos)
SLUNGLOAD_V_LIBM1(sin)
SLUNGLOAD_V_LIBM1(tan)
SLUNGLOAD_V_LIBM1(exp)
SLUNGLOAD_V_LIBM1(log)
SLUNGLOAD_V_LIBM1(fabs)
SLUNGLOAD_V_LIBM2(atan2)
SLUNGLOAD_V_LIBM2(pow)
#endif

typedef int slungload_lanes_unit; /* ISO C: a translation unit must declare something, lanes or not */
