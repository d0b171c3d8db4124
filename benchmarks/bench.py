"""``make bench``: one table, measured in one run, on this machine.

1. Operation counts: ours (manifest), CasADi SX with cse on the same derived math, plain
   ``sympy.cse``.
2. C, no Python: ns per evaluation from a C harness (calls through a pointer, median of
   alternating rounds), ours beside CasADi's generated C, same compiler and flags.
3. From Python: µs per state, single call and a batch of 10⁴, for every public kernel on
   both backends, beside CasADi ``Function`` (single call with DM or NumPy arguments, ``map`` over 10⁴) and
   ``sympy.lambdify`` called once per state (naive, and with ``cse=True``).
4. ``make derive`` wall time; the paper's 10 s simulation (and in C beside CasADi's natural loop,
   benchmarks/closed_loop.py); 1,000 perturbed paper runs.

CasADi is optional (``pip install -e '.[bench]'``); without it its columns say so.
The machine is shared and noisy: read the figures as ratios within this run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks"), str(ROOT / "tests")]

import harness  # noqa: E402
import natural_casadi  # noqa: E402
import natural_symforce  # noqa: E402
import peers  # noqa: E402
from test_backends import _random_args  # noqa: E402

import slungload_codegen as slc  # noqa: E402

BATCH = 10_000
KERNELS = ("tensions", "vector_field", "vector_field_affine", "R_affine", "input_transform", "state_transform",
           "state_transform_inverse", "nu_cl", "closed_loop_input")
LABEL = {"vector_field": "Z (vector_field)", "R_affine": "A_R, B_R (R_affine)", "input_transform": "ū (input_transform)",
         "closed_loop_input": "u_cl (closed_loop_input)"}


def best(fn, repeat=5, number=1):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def lambdified(name, cse):
    spec = peers.specs()[name]
    syms = [s for a in spec.inputs for s in a.symbols]
    return sp.lambdify(syms, spec.expanded_outputs(), modules="numpy", cse=cse)


def lambdify_per_state(name, cse):
    """A per-state callable from sympy.lambdify, as a user would write it (ū: lambdify + lstsq)."""
    if name == "input_transform":
        fR, fn = lambdified("R_affine", cse), lambdified("nu_bar", cse)

        def ubar(z, nu, P):
            r = fR(*z, *P)
            A, B = np.array(r[:8]), np.array(r[8:]).reshape(8, 6)
            return np.linalg.lstsq(B, np.array(fn(*z, *nu, *P)) - A, rcond=None)[0]

        return ubar
    if name == "closed_loop_input":
        fg, fnu, ubar = lambdified("state_transform", cse), lambdified("nu_cl", cse), lambdify_per_state(
            "input_transform", cse)

        def ucl(z, jets, P, gains):
            x = fg(*z, *P)
            return ubar(z, np.array(fnu(*x, *jets, *P, *gains)), P)

        return ucl
    f = lambdified(name, cse)
    return lambda *args: f(*np.concatenate(args))


def _chained_ops(manifest, name):
    """Operations of a composite kernel: those of the generated kernels it chains, recursively."""
    return sum(manifest[u]["ops"] if not manifest[u]["composite"] else _chained_ops(manifest, u)
               for u in manifest[name]["uses"])


def fmt(v, width, digits=2):
    return f"{v:>{width}.{digits}f}" if isinstance(v, float) else f"{(v if v is not None else '-'):>{width}}"


def main() -> int:
    rng = np.random.default_rng(0)
    kc, knp = slc.load_kernels("c"), slc.load_kernels("numpy")
    manifest = {k["name"]: k for k in kc.manifest["kernels"]}
    args = {name: _random_args(manifest[name], rng, BATCH) for name in KERNELS}
    casadi_ok = peers.have_casadi()
    print(f"slungload-codegen benchmark — {os.cpu_count()} CPUs; one run; read as ratios\n")
    if casadi_ok:
        import casadi as ca

        t0 = time.perf_counter()
        cas = peers.casadi_functions()
        print(f"(CasADi {ca.__version__}: functions built from our derived math in {time.perf_counter() - t0:.0f} s)")
        nat = natural_casadi.natural_functions()
        zc = _random_args(manifest["closed_loop_input"], rng, 1)
        gap = natural_casadi.check(nat, kc, zc[0][0], rng.normal(0, 10, 6), rng.normal(0, 3, 6), zc[2][0], zc[1][0],
                                   zc[3][0])
        print(f"(CasADi natural: written from docs/math.md with CasADi's AD, not from our expressions; it agrees with "
              f"ours to {gap:.1e} relative)")
    else:
        cas, nat = {}, {}
        print("(CasADi is not installed: its columns are skipped. pip install -e '.[bench]' adds it.)")
    symforce_ok = natural_symforce.available()
    if symforce_ok:
        zc = _random_args(manifest["closed_loop_input"], rng, 1)
        gap = natural_symforce.check(kc, zc[0][0], rng.normal(0, 10, 6), zc[2][0])
        print(f"(SymForce {natural_symforce.version()} natural: Z and A_R, B_R written from docs/math.md with "
              f"SymForce's jacobian, its own C++; it agrees with ours to {gap:.1e} relative)")
    else:
        print("(SymForce, or the Eigen headers CasADi's wheel carries, is not installed: its row is skipped. "
              "pip install -r requirements-bench.txt adds both.)")

    # 1. operation counts ------------------------------------------------------------------
    print("\n1. Operations (CSE'd expression DAG; composites: the sum of the kernels they chain, for ours)")
    print(f"   {'function':<28}{'ours':>8}{'CasADi':>9}{'CasADi nat.':>12}{'plain sympy':>13}")
    for name in peers.PEER_KERNELS:
        ours = manifest[name]["ops"] if not manifest[name]["composite"] else _chained_ops(manifest, name)
        plain = peers.plain_sympy_ops(name) if not manifest[name]["composite"] else None
        natural = peers.casadi_ops(nat[name][0]) if name in nat else None
        print(f"   {LABEL[name]:<28}{fmt(ours, 8)}{fmt(peers.casadi_ops(cas[name][0]) if cas else None, 9)}"
              f"{fmt(natural, 12)}{fmt(plain, 13)}")

    # 2. C harness ----------------------------------------------------------------------------------
    inputs = {n: None for n in ("z", "u", "nu", "P", "jets", "gains")}
    sample = _random_args(manifest["closed_loop_input"], rng, 1000)
    inputs.update(z=sample[0], jets=sample[1], P=sample[2], gains=sample[3], u=rng.normal(0, 10, (1000, 6)),
                  nu=rng.normal(0, 3, (1000, 6)))
    c_ns = harness.run(inputs, cas)
    n_ns = harness.run(inputs, nat) if nat else {}  # its own harness: ours measured again beside it
    print("\n2. C, no Python: ns per evaluation (gcc -O2, through a pointer, median of alternating rounds)")
    print(f"   {'function':<28}{'ours':>9}{'CasADi':>9}{'CasADi/ours':>13}{'ours':>9}{'CasADi nat.':>12}"
          f"{'nat./ours':>11}")
    for name in peers.PEER_KERNELS:
        r, q = c_ns[name], n_ns.get(name, {})
        ratio = f"{r['casadi'] / r['ours']:>12.1f}x" if "casadi" in r else fmt(None, 13)
        nratio = f"{q['casadi'] / q['ours']:>10.2f}x" if "casadi" in q else fmt(None, 11)
        print(f"   {LABEL[name]:<28}{r['ours']:>9.1f}{fmt(r.get('casadi'), 9, 1)}{ratio}"
              f"{fmt(q.get('ours'), 9, 1)}{fmt(q.get('casadi'), 12, 1)}{nratio}")

    if symforce_ok:
        s_ns = harness.run(inputs, symforce=True)  # its own harness too
        print("   SymForce natural (its C++ on Eigen matrices, the same flags, C++14):")
        print(f"   {'function':<28}{'ours':>9}{'SymForce':>9}{'SymF./ours':>13}")
        for name in natural_symforce.SYMFORCE_KERNELS:
            q = s_ns[name]
            print(f"   {LABEL[name]:<28}{q['ours']:>9.1f}{q['symforce']:>9.1f}{q['symforce'] / q['ours']:>12.2f}x")

    # 3. Python -------------------------------------------------------------------------------------
    print(f"\n3. From Python: µs per state — single call, and a batch of {BATCH} states")
    head = (f"   {'kernel':<26}{'C 1':>8}{'C batch':>9}{'NumPy 1':>9}{'NumPy b.':>10}{'CasADi 1':>10}{'CasADi np':>10}"
            f"{'CasADi map':>11}{'lambdify':>10}{'lmb. cse':>10}{'lmb.cse / C batch':>19}")
    print(head)
    lam_cse_ubar = c_batch_ubar = None
    for name in KERNELS:
        a = args[name]
        one = [np.ascontiguousarray(x[0]) for x in a]
        row = {}
        for label, k in (("c", kc), ("numpy", knp)):
            f = getattr(k, name)
            row[label + "1"] = best(lambda: f(*one), repeat=3, number=300) * 1e6
            row[label + "b"] = best(lambda: f(*a), repeat=3) / BATCH * 1e6
        if name in cas:
            F, names = cas[name]
            dm = [ca.DM(x) for x in one]
            row["cas1"] = best(lambda: F(*dm), repeat=3, number=300) * 1e6  # arguments pre-converted to DM
            row["casnp"] = best(lambda: F(*one), repeat=3, number=300) * 1e6  # NumPy arguments, as ours take
            Fm = F.map(BATCH)
            dmb = [ca.DM(np.ascontiguousarray(x.T)) for x in a]
            row["casb"] = best(lambda: Fm(*dmb), repeat=2) / BATCH * 1e6
        for cse in (False, True):
            if name == "closed_loop_input" and not cse:
                continue  # ~10 ms a call: see the nu_cl row
            g = lambdify_per_state(name, cse)
            row["lam_cse" if cse else "lam"] = best(lambda: g(*one), repeat=3, number=50) * 1e6
        ratio = row["lam_cse"] / row["cb"]
        if name == "input_transform":
            lam_cse_ubar, c_batch_ubar = row["lam_cse"], row["cb"]
        print(f"   {name:<26}{row['c1']:>8.2f}{row['cb']:>9.3f}{row['numpy1']:>9.1f}{row['numpyb']:>10.3f}"
              f"{fmt(row.get('cas1'), 10, 1)}{fmt(row.get('casnp'), 10, 1)}{fmt(row.get('casb'), 11, 2)}"
              f"{fmt(row.get('lam'), 10, 1)}"
              f"{row['lam_cse']:>10.1f}{ratio:>18.0f}x")
    print(f"   -> input_transform: the C batch is {lam_cse_ubar / c_batch_ubar:.0f}x faster per state than a "
          "per-state sympy.lambdify(cse=True) + numpy.linalg.lstsq call")
    law = slc.PaperController(slc.Params(), backend="c")
    z_one = slc.paper_initial_state()
    t_law = best(lambda: law(0.3, z_one), repeat=3, number=2000) * 1e6
    print(f"   -> ctrl(t, z) of PaperController (trajectory jets, manifold check, u_cl), one call: {t_law:.2f} µs")

    # 4. derive and simulations -----------------------------------------------------------------
    print("\n4. Wall times")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--quiet", "--out", tmp], cwd=ROOT, check=True)
        print(f"   make derive (python -m derive): {time.perf_counter() - t0:.1f} s")
    z0 = slc.paper_initial_state()
    ctrl = slc.PaperController(slc.Params(), backend="c")
    for engine in ("c", "python"):
        for method in ("rk4", "euler"):
            t = best(lambda: slc.simulate(ctrl, z0, t_final=10.0, dt=0.01, method=method, engine=engine), repeat=3)
            print(f"   paper simulation, 10 s, dt = 0.01, {method:<5} (C backend, {engine:>6} loop): {t * 1e3:9.2f} ms")
    if casadi_ok:
        import closed_loop

        loop = closed_loop.run(z0, ctrl.P, ctrl.G, ctrl.jets(np.arange(2001) * 0.005), 1000, 0.01)
        print(f"   paper simulation, 10 s, dt = 0.01, rk4, in C, no Python: ours {loop['ours']:.2f} ms, CasADi natural "
              f"(mapaccum of RK4 + projection) {loop['casadi']:.2f} ms: {loop['casadi'] / loop['ours']:.2f}x "
              f"(final states agree to {loop['final_difference']:.1e})")
    else:
        print("   (the closed loop beside CasADi is skipped: CasADi is not installed)")
    cnp = slc.PaperController(slc.Params(), backend="numpy")
    t = best(lambda: slc.simulate(cnp, z0, t_final=10.0, dt=0.01, method="rk4"), repeat=1)
    print(f"   paper simulation, 10 s, dt = 0.01, rk4   (NumPy backend, python loop): {t * 1e3:9.2f} ms")
    x = np.tile(ctrl.kernels.state_transform(z0, ctrl.P), (1000, 1))
    x[:, 0:3] += rng.normal(0, 0.2, (1000, 3))
    x[:, 12] += rng.uniform(-0.15, 0.15, 1000)
    x[:, 14] += rng.uniform(-0.5, 0.5, 1000)
    z0s = ctrl.kernels.state_transform_inverse(x, ctrl.P)
    for workers in (1, os.cpu_count()):
        t0 = time.perf_counter()
        res = slc.simulate_batch(ctrl, z0s, t_final=10.0, dt=0.01, method="rk4", workers=workers)
        wall = time.perf_counter() - t0
        done = int(sum(s.ok for s in res.status))
        print(f"   1000 perturbed paper simulations, rk4, {workers} thread(s): {wall:6.2f} s ({done} completed)")

    # 5. the MuJoCo loop ------------------------------------------------------------------------
    print("\n5. The MuJoCo loop (ratios to the Python loop at 0.1 ms in the same air)")
    import mujoco_loop

    mujoco_loop.main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
