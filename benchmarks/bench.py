"""``make bench``: one table, measured in one run, on this machine.

For every public kernel and both backends: µs per state for a batch of 10⁴
states and for single calls through the checked Python API, beside
``sympy.lambdify`` of the same derived expressions called once per state
(naive, and with ``cse=True``).  Then the wall time of ``make derive`` and of
the paper's 10 s simulation.  Figures are only comparable within one run:
the machine is shared, so read them as ratios.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import slungload_codegen as slc  # noqa: E402
from derive.kernels import all_kernels  # noqa: E402
from test_backends import _random_args  # noqa: E402

BATCH = 10_000


def best(fn, repeat=5, number=1):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def lambdified(spec, cse):
    syms = [s for a in spec.inputs for s in a.symbols]
    exprs = [e for o in spec.outputs for e in o.exprs]
    return sp.lambdify(syms, exprs, modules="numpy", cse=cse)


def lambdify_input_transform(specs, cse):
    """ū per state as a user would write it from the derived expressions: lambdify + lstsq."""
    fR = lambdified(specs["R_affine"], cse)
    fn = lambdified(specs["nu_bar"], cse)

    def ubar(z, nu, P):
        r = fR(*z, *P)
        A, B = np.array(r[:8]), np.array(r[8:]).reshape(8, 6)
        nb = np.array(fn(*z, *nu, *P))
        return np.linalg.lstsq(B, nb - A, rcond=None)[0]

    return ubar


def main() -> int:
    rng = np.random.default_rng(0)
    kc, knp = slc.load_kernels("c"), slc.load_kernels("numpy")
    specs = {s.name: s for s in all_kernels()}
    names = ["tensions", "vector_field", "vector_field_affine", "R_affine", "input_transform", "state_transform",
             "state_transform_inverse", "nu_cl", "closed_loop_input"]
    rows = []
    for name in names:
        meta = next(k for k in kc.manifest["kernels"] if k["name"] == name)
        args = _random_args(meta, rng, BATCH)
        one = [a[0] for a in args]
        row = {"kernel": name, "ops": meta["ops"] if not meta["composite"] else None}
        for label, k in (("c", kc), ("numpy", knp)):
            f = getattr(k, name)
            row[f"{label}_batch"] = best(lambda: f(*args), repeat=3) / BATCH * 1e6
            row[f"{label}_single"] = best(lambda: f(*one), repeat=3, number=300) * 1e6
        if name == "input_transform":
            flat = [np.asarray(a, float) for a in one]
            for cse in (False, True):
                g = lambdify_input_transform(specs, cse)
                row[f"lambdify{'_cse' if cse else ''}"] = best(lambda: g(*flat), repeat=3, number=100) * 1e6
        elif name != "closed_loop_input":
            flat = np.concatenate(one)
            for cse in (False, True):
                g = lambdified(specs[name], cse)
                row[f"lambdify{'_cse' if cse else ''}"] = best(lambda: g(*flat), repeat=3, number=100) * 1e6
        rows.append(row)

    print(f"slungload-codegen benchmark (batch of {BATCH} states; µs per state; best of repeats)\n")
    head = (f"{'kernel':<24}{'ops':>6}  {'C batch':>9}{'C single':>10}  {'NumPy batch':>12}{'NumPy single':>13}"
            f"  {'lambdify':>9}{'lambdify cse':>13}  {'lambdify/C batch':>17}")
    print(head)
    print("-" * len(head))

    def fmt(v, w):
        return f"{v:>{w}.3f}" if v is not None else f"{'-':>{w}}"

    for r in rows:
        lam = r.get("lambdify_cse")
        ratio = f"{lam / r['c_batch']:>16.0f}x" if lam else f"{'-':>17}"
        print(f"{r['kernel']:<24}{(r['ops'] or '-'):>6}  {fmt(r['c_batch'], 9)}{fmt(r['c_single'], 10)}  "
              f"{fmt(r['numpy_batch'], 12)}{fmt(r['numpy_single'], 13)}  {fmt(r.get('lambdify'), 9)}"
              f"{fmt(lam, 13)}  {ratio}")

    ubar = next(r for r in rows if r["kernel"] == "input_transform")
    print(f"\ninput_transform: C batch is {ubar['lambdify_cse'] / ubar['c_batch']:.0f}x faster per state than a "
          f"per-state sympy.lambdify(cse=True) + numpy.linalg.lstsq call")

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--quiet", "--out", tmp], cwd=ROOT, check=True)
        print(f"make derive (python -m derive): {time.perf_counter() - t0:.1f} s wall")

    for backend in ("c", "numpy"):
        ctrl = slc.PaperController(slc.Params(), backend=backend)
        z0 = slc.paper_initial_state()
        for method in ("rk4", "euler"):
            t = best(lambda: slc.simulate(ctrl, z0, t_final=10.0, dt=0.01, method=method), repeat=3)
            print(f"paper simulation, 10 s, dt = 0.01, {method:<5} [{backend:>5}]: {t * 1e3:8.1f} ms wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
