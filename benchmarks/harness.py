"""A C harness that times generated kernels with no Python in the loop.

Every function is called through a pointer, over a fixed set of valid inputs,
in alternating rounds (ours, peer, ours, peer, ...), in CPU time (the process's clock); the
median per call is reported.  Our kernels and the peer's generated code (CasADi's C, or SymForce's
C++ through :mod:`natural_symforce`'s wrappers) are compiled with the same
compiler and optimization flags into one executable.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

from slungload_codegen.kernels.build import sources as c_sources

ROOT = Path(__file__).resolve().parent.parent
CFLAGS = ["-O2", "-std=c99", "-fno-math-errno"]

# kernel -> (C call of ours, inputs, outputs sizes)
OURS = {
    "vector_field": ("slungload_vector_field(in[0], in[1], in[2], out[0])", ("z", "u", "P"), (18,)),
    "R_affine": ("slungload_R_affine(in[0], in[1], out[0], out[1])", ("z", "P"), (8, 48)),
    "input_transform": ("slungload_input_transform(in[0], in[1], in[2], out[0])", ("z", "nu", "P"), (6,)),
    # ours again, beside a peer's second way to ū (the normal equations of B_R)
    "input_transform_normal": ("slungload_input_transform(in[0], in[1], in[2], out[0])", ("z", "nu", "P"), (6,)),
    "closed_loop_input": ("slungload_closed_loop_input(in[0], in[1], in[2], in[3], out[0])",
                          ("z", "jets", "P", "gains"), (6,)),
}

SOURCE = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "slungload_kernels.h"
{peer_include}

typedef void (*fn_t)(const double **in, double **out);
#define NSTATES {nstates}
#define ROUNDS {rounds}
static double *inputs[8];
static long sizes[8];

{wrappers}

static double now(void) {{ struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }}
static int cmp(const void *a, const void *b) {{ double x = *(const double *)a, y = *(const double *)b; return (x > y) - (x < y); }}

static double round_ns(fn_t volatile f, int nin, const int *which, double **out) {{
    const double *in[8];
    int i, k;
    double t0 = now();
    for (k = 0; k < NSTATES; ++k) {{
        for (i = 0; i < nin; ++i) in[i] = inputs[which[i]] + k * sizes[which[i]];
        f(in, out);
    }}
    return (now() - t0) / NSTATES * 1e9;
}}

int main(int argc, char **argv) {{
    FILE *fp = fopen(argv[1], "rb");
    int i, r;
    static double outbuf[4][64];
    double *out[4] = {{outbuf[0], outbuf[1], outbuf[2], outbuf[3]}};
    (void)argc;
    for (i = 0; i < {ninputs}; ++i) {{
        if (fread(&sizes[i], sizeof(long), 1, fp) != 1) return 1;
        inputs[i] = malloc(sizeof(double) * sizes[i] * NSTATES);
        if (fread(inputs[i], sizeof(double), sizes[i] * NSTATES, fp) != (size_t)(sizes[i] * NSTATES)) return 1;
    }}
    fclose(fp);
{cases}
    return 0;
}}
"""

CASE = r"""
    {{
        static double a[ROUNDS], b[ROUNDS];
        static const int which[] = {{{which}}};
        for (r = 0; r < ROUNDS; ++r) {{
            a[r] = round_ns(ours_{name}, {nin}, which, out);
            {peer_round}
        }}
        qsort(a, ROUNDS, sizeof(double), cmp);
        printf("{name} ours %.2f\n", a[ROUNDS / 2]);
        {peer_print}
    }}
"""


def _wrappers(peer_names, cxx_names=()):
    lines = []
    for name, (call, _, _) in OURS.items():
        lines.append(f"static void ours_{name}(const double **in, double **out) {{ {call}; }}")
    for name in cxx_names:  # defined in the C++ object (extern "C")
        lines.append(f"void peer_{name}(const double **in, double **out);")
    for name in peer_names:
        lines.append(
            f"static casadi_int iw_{name}[256]; static casadi_real w_{name}[65536];\n"
            f"static void peer_{name}(const double **in, double **out) {{ "
            f"cas_{name}(in, out, iw_{name}, w_{name}, 0); }}"
        )
    return "\n".join(lines)


def run(inputs: dict, peer_functions: dict | None = None, nstates: int = 1000, rounds: int = 41,
        symforce: bool = False) -> dict:
    """Compile the harness and return {kernel: {"ours": ns, "casadi": ns}} per call; with
    ``symforce``, the peer is SymForce's C++ of :mod:`natural_symforce` instead of CasADi."""
    order = ["z", "u", "nu", "P", "jets", "gains"]
    peer_functions = peer_functions or {}
    cxx_names = ()
    if symforce:
        import natural_symforce

        cxx_names = natural_symforce.SYMFORCE_KERNELS
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        peer_include = ""
        peer_src = []
        if peer_functions:
            import casadi as ca

            cg = ca.CodeGenerator("peers.c", {"with_header": True, "casadi_real": "double", "casadi_int": "long long"})
            for f, _ in peer_functions.values():
                cg.add(f)
            cg.generate(str(tmp) + "/")
            peer_include = '#include "peers.h"'
            peer_src = [str(tmp / "peers.c")]
            for name, (f, _) in peer_functions.items():
                assert f.sz_iw() <= 256 and f.sz_w() <= 65536 and f.sz_arg() <= 8 and f.sz_res() <= 4, name
        objects = []
        if symforce:
            objects.append(str(natural_symforce.compile_object(tmp, [f for f in CFLAGS if not f.startswith("-std")])))
        cases = []
        who = "symforce" if symforce else "casadi"
        for name, (_, names, _) in OURS.items():
            which = ", ".join(str(order.index(n)) for n in names)
            peer = name in peer_functions or name in cxx_names
            cases.append(CASE.format(
                name=name, which=which, nin=len(names),
                peer_round=f"b[r] = round_ns(peer_{name}, {len(names)}, which, out);" if peer else "",
                peer_print=(f'qsort(b, ROUNDS, sizeof(double), cmp); printf("{name} {who} %.2f\\n", b[ROUNDS / 2]);'
                            if peer else ""),
            ))
        src = SOURCE.format(peer_include=peer_include, nstates=nstates, rounds=rounds,
                            wrappers=_wrappers(list(peer_functions), cxx_names), ninputs=len(order),
                            cases="".join(cases))
        (tmp / "harness.c").write_text(src)
        with open(tmp / "inputs.bin", "wb") as fh:
            for n in order:
                arr = np.ascontiguousarray(inputs[n], dtype=np.float64)
                np.array([arr.shape[1]], dtype=np.int64).tofile(fh)
                arr.tofile(fh)
        exe = tmp / "harness"
        sources = [str(tmp / "harness.c"), *map(str, c_sources(ROOT / "generated")), *peer_src]
        c_objects = []
        for src in sources:  # C objects in tmp, linked by c++ when there is a C++ peer
            c_objects.append(str(tmp / (Path(src).name + ".o")))
            cmd = ["cc", *CFLAGS, f"-I{ROOT / 'generated'}", f"-I{tmp}", "-c", src, "-o", c_objects[-1]]
            build = subprocess.run(cmd, capture_output=True, text=True)
            if build.returncode != 0:
                raise RuntimeError(f"compiling the benchmark harness failed:\n{build.stderr[-3000:]}")
        link = ["c++" if objects else "cc", "-o", str(exe), *c_objects, *objects, "-lm"]
        build = subprocess.run(link, capture_output=True, text=True)
        if build.returncode != 0:
            raise RuntimeError(f"linking the benchmark harness failed:\n{build.stderr[-3000:]}")
        out = subprocess.run([str(exe), str(tmp / "inputs.bin")], check=True, capture_output=True, text=True).stdout
    result: dict = {}
    for line in out.splitlines():
        name, who, ns = line.split()
        result.setdefault(name, {})[who] = float(ns)
    return result
