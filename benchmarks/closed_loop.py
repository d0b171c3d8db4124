"""The 10 s closed loop in C, ours beside CasADi written the way its users would write it.

CasADi's loop: one RK4 step of ż = Z(z, u_cl(t, z)) followed by the projection onto the manifold
(docs/math.md §9), built from :mod:`natural_casadi`'s model and law (ū in closed form, or by the
normal equations), and ``mapaccum``'ed over the
steps; each step reads the trajectory's jets at t, t + dt/2 and t + dt (the rows our C stepper
reads).  Both are compiled with the same compiler and flags into one executable and timed in
alternating rounds, in CPU time.  Ours (``slungload_simulate``) also checks Z̃, the manifold and the tensions at
every sample and writes u and the tensions; CasADi's writes the states only and checks nothing.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

from harness import CFLAGS, ROOT
from slungload_codegen.kernels.build import sources as c_sources

SOURCE = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "slungload_kernels.h"
#include "nat_loop.h"
#define ROUNDS {rounds}
#define N {n_steps}
static double now(void) {{ struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }}
static int cmp(const void *a, const void *b) {{ double x = *(const double *)a, y = *(const double *)b; return (x > y) - (x < y); }}
int main(int argc, char **argv) {{
    static double z0[18], P[8], G[15], jets[(2 * N + 1) * 15], J[45 * N], Ps[8 * N], Gs[15 * N];
    static double z[(N + 1) * 18], u[(N + 1) * 6], T[(N + 1) * 2], zc[18 * N];
    static double a[ROUNDS], b[ROUNDS];
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    const double **arg;
    double **res, *w;
    casadi_int *iw;
    long nv, k, i, r;
    FILE *fp = fopen(argv[1], "rb");
    (void)argc;
    if (fread(z0, 8, 18, fp) != 18 || fread(P, 8, 8, fp) != 8 || fread(G, 8, 15, fp) != 15 ||
        fread(jets, 8, (2 * N + 1) * 15, fp) != (size_t)((2 * N + 1) * 15)) return 1;
    fclose(fp);
    for (k = 0; k < N; ++k) {{
        for (i = 0; i < 45; ++i) J[45 * k + i] = jets[(2 * k) * 15 + i];  /* rows 2k, 2k+1, 2k+2 */
        for (i = 0; i < 8; ++i) Ps[8 * k + i] = P[i];
        for (i = 0; i < 15; ++i) Gs[15 * k + i] = G[i];
    }}
    nat_loop_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    arg = malloc(sizeof(double *) * (sz_arg + 1));  /* CasADi uses entries past the inputs as work space */
    res = malloc(sizeof(double *) * (sz_res + 1));
    iw = malloc(sizeof(casadi_int) * (sz_iw + 1));
    w = malloc(sizeof(double) * (sz_w + 1));
    arg[0] = z0; arg[1] = J; arg[2] = Ps; arg[3] = Gs;
    res[0] = zc;
    for (r = 0; r < ROUNDS; ++r) {{
        double t0 = now();
        slungload_simulate(N, {dt}, SLUNGLOAD_RK4, z0, jets, SLUNGLOAD_JETS_WIDTH, P, G, z, u, T, &nv, NULL);
        a[r] = now() - t0;
        t0 = now();
        nat_loop(arg, res, iw, w, 0);
        b[r] = now() - t0;
    }}
    {{
        double worst = 0.0;
        for (i = 0; i < 18; ++i) {{
            double d = z[N * 18 + i] - zc[(N - 1) * 18 + i];
            if (d < 0) d = -d;
            if (d > worst) worst = d;
        }}
        qsort(a, ROUNDS, sizeof(double), cmp);
        qsort(b, ROUNDS, sizeof(double), cmp);
        printf("%ld %.6f %.6f %.3e\n", nv, a[ROUNDS / 2] * 1e3, b[ROUNDS / 2] * 1e3, worst);
    }}
    return 0;
}}
"""


def natural_step(dt: float, normal: bool = False):
    """One RK4 step with projection, as a CasADi Function (z, J (45), P, gains) -> z_next; u_cl's ū in
    closed form, or with ``normal`` by the normal equations of B_R."""
    import casadi as ca

    import natural_casadi

    s = natural_casadi._model()
    z, P, gains = s["z"], s["P"], s["gains"]
    ucl = ca.Function("ucl", [z, s["jets"], P, gains], [s["ucl_normal" if normal else "ucl"]])
    field = ca.Function("field", [z, s["u"], P], [s["Z"]])
    J = ca.SX.sym("J", 45)

    def rate(state, j):
        return field(state, ucl(state, J[15 * j:15 * j + 15], P, gains), P)

    k1 = rate(z, 0)
    k2 = rate(z + dt / 2 * k1, 1)
    k3 = rate(z + dt / 2 * k2, 1)
    k4 = rate(z + dt * k3, 2)
    zn = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    p, v = zn[0:3], zn[9:12]
    out = [p]
    vel = [v]
    for i, length in ((1, P[3]), (2, P[4])):  # docs/math.md §9: keep p, v; put p_i, v_i back on the manifold
        d = zn[3 * i:3 * i + 3] - p
        dist = ca.norm_2(d)
        n = d / dist
        dv = zn[9 + 3 * i:12 + 3 * i] - v
        out.append(p + length * n)
        vel.append(v + (length / dist) * (dv - n * ca.dot(n, dv)))
    return ca.Function("step", [z, J, P, gains], [ca.vertcat(*out, *vel)], {"cse": True})


def run(z0, P, gains, jets, n_steps: int = 1000, dt: float = 0.01, rounds: int = 41, normal: bool = False) -> dict:
    """{"ours": ms, "casadi": ms, "final_difference": max |z_ours - z_casadi| at the end, "valid": n}
    (CPU time, medians of alternated rounds)."""
    import casadi as ca

    step = natural_step(dt, normal).mapaccum(n_steps)
    loop = ca.Function("nat_loop", step.mx_in(), step.call(step.mx_in()))  # a stable name for the C symbol
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cg = ca.CodeGenerator("nat_loop.c", {"with_header": True, "casadi_real": "double", "casadi_int": "long long"})
        cg.add(loop)
        cg.generate(str(tmp) + "/")
        (tmp / "loop.c").write_text(SOURCE.format(rounds=rounds, n_steps=n_steps, dt=repr(float(dt))))
        with open(tmp / "inputs.bin", "wb") as fh:
            for a in (z0, P, gains, jets):
                np.ascontiguousarray(a, dtype=np.float64).tofile(fh)
        exe = tmp / "loop"
        cmd = ["cc", *CFLAGS, f"-I{ROOT / 'generated'}", f"-I{tmp}", "-o", str(exe), str(tmp / "loop.c"),
               *map(str, c_sources(ROOT / "generated")), str(tmp / "nat_loop.c"), "-lm"]
        build = subprocess.run(cmd, capture_output=True, text=True)
        if build.returncode != 0:
            raise RuntimeError(f"compiling the closed-loop benchmark failed:\n{build.stderr[-3000:]}")
        out = subprocess.run([str(exe), str(tmp / "inputs.bin")], check=True, capture_output=True, text=True)
    nv, ours, theirs, diff = out.stdout.split()
    return {"valid": int(nv), "ours": float(ours), "casadi": float(theirs), "final_difference": float(diff)}


if __name__ == "__main__":
    import slungload_codegen as slc

    ctrl = slc.PaperController(slc.Params())
    n = 1000
    jets = ctrl.jets(np.arange(2 * n + 1) * 0.005)
    print(run(slc.paper_initial_state(), ctrl.P, ctrl.G, jets, n, 0.01))
