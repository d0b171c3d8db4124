"""``make bench``: one table, measured in one run, on this machine.

1. Operation counts: ours (manifest), CasADi SX with cse on the same derived math, plain
   ``sympy.cse``.
2. C, no Python: ns per evaluation from a C harness (calls through a pointer, median of
   alternating rounds), ours beside CasADi's generated C, same compiler and flags.
3. From Python: µs per state, single call and a batch of 10⁴, for every public kernel on
   both backends, beside CasADi ``Function`` (single call with DM or NumPy arguments, ``map`` over 10⁴
   in CasADi's interpreter and compiled) and ``sympy.lambdify(cse=True)`` called once per state.
4. ``make derive`` wall time; the paper's 10 s simulation (and in C beside CasADi's natural loop,
   benchmarks/closed_loop.py, with ū in closed form and by the normal equations); 1,000 perturbed
   paper runs.
5. The MuJoCo loop.
6. The table of docs/speed.md: each figure against the strongest peer of this run.

Times are CPU time (the process's clock) over alternated rounds, except where threads run
(``simulate_batch``, wall time) and ``make derive`` (a subprocess, wall time).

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
         "closed_loop_input": "u_cl (closed_loop_input)", "input_transform_normal": "ū (nat.: normal equations)"}


def alternated(contestants: dict, rounds: int = 5) -> dict:
    """{label: CPU seconds per call}: every round runs each contestant ``number`` times in turn
    (label -> (fn, number)); the median of the rounds.  CPU time: other jobs on a shared machine
    slow the wall clock, not the process's own clock."""
    times = {label: [] for label in contestants}
    for label, (fn, number) in contestants.items():  # warm up (first-call costs, caches)
        fn()
    for _ in range(rounds):
        for label, (fn, number) in contestants.items():
            t0 = time.process_time()
            for _ in range(number):
                fn()
            times[label].append((time.process_time() - t0) / number)
    return {label: float(np.median(v)) for label, v in times.items()}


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
    for name in peers.PEER_KERNELS + (("input_transform_normal",) if nat else ()):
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
    print(f"\n3. From Python: µs per state — single call, and a batch of {BATCH} states (CPU time, median of "
          "alternated rounds)")
    head = (f"   {'kernel':<26}{'C 1':>7}{'C batch':>9}{'NumPy 1':>9}{'NumPy b.':>9}{'CasADi 1':>9}{'nat. 1':>8}"
            f"{'CasADi np':>10}{'map':>7}{'map cc':>8}{'nat. cc':>8}{'lmb. cse':>9}{'lmb.cse / C b.':>15}")
    print(head)
    lam_cse_ubar = c_batch_ubar = None
    python_rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in KERNELS:
            a = args[name]
            one = [np.ascontiguousarray(x[0]) for x in a]
            singles, batches = {}, {}
            for label, k in (("c", kc), ("numpy", knp)):
                f = getattr(k, name)
                singles[label + "1"] = ((lambda f=f: f(*one)), 300 if label == "c" else 30)
                batches[label + "b"] = (lambda f=f: f(*a)), 1
            if name in cas:
                F, names = cas[name]
                dm = [ca.DM(x) for x in one]
                singles["cas1"] = (lambda F=F, dm=dm: F(*dm)), 300  # arguments pre-converted to DM
                singles["casnp"] = (lambda F=F: F(*one)), 300  # NumPy arguments, as ours take
                dmb = [ca.DM(np.ascontiguousarray(x.T)) for x in a]
                Fm, Fc = F.map(BATCH), peers.compiled_map(F, BATCH, tmp)
                batches["casb"] = (lambda Fm=Fm, dmb=dmb: Fm(*dmb)), 1  # CasADi's interpreter over the map
                batches["casbc"] = (lambda Fc=Fc, dmb=dmb: Fc(*dmb)), 1  # the map's C, compiled (-O2)
            if name in nat:
                F, names = nat[name]
                dm = [ca.DM(x) for x in one]
                dmb = [ca.DM(np.ascontiguousarray(x.T)) for x in a]
                singles["nat1"] = (lambda F=F, dm=dm: F(*dm)), 300
                Fc = peers.compiled_map(F, BATCH, tmp)
                batches["natbc"] = (lambda Fc=Fc, dmb=dmb: Fc(*dmb)), 1
            g = lambdify_per_state(name, True)
            singles["lam_cse"] = (lambda g=g: g(*one)), 20
            row = {k: v * 1e6 for k, v in alternated(singles, rounds=5).items()}
            row.update({k: v / BATCH * 1e6 for k, v in alternated(batches, rounds=3).items()})
            python_rows[name] = row
            ratio = row["lam_cse"] / row["cb"]
            if name == "input_transform":
                lam_cse_ubar, c_batch_ubar = row["lam_cse"], row["cb"]
            print(f"   {name:<26}{row['c1']:>7.2f}{row['cb']:>9.3f}{row['numpy1']:>9.1f}{row['numpyb']:>9.3f}"
                  f"{fmt(row.get('cas1'), 9, 1)}{fmt(row.get('nat1'), 8, 1)}{fmt(row.get('casnp'), 10, 1)}"
                  f"{fmt(row.get('casb'), 7, 2)}{fmt(row.get('casbc'), 8, 3)}{fmt(row.get('natbc'), 8, 3)}"
                  f"{row['lam_cse']:>9.1f}{ratio:>14.0f}x")
    print("   (CasADi 1: a DM call of our math in CasADi; nat. 1: of CasADi written from docs/math.md; map: CasADi's "
          "interpreter over map(10⁴);\n    map cc, nat. cc: that map's generated C compiled with our flags, through "
          "casadi.external)")
    print(f"   -> input_transform: the C batch is {lam_cse_ubar / c_batch_ubar:.0f}x faster per state than a "
          "per-state sympy.lambdify(cse=True) + numpy.linalg.lstsq call")
    law = slc.PaperController(slc.Params(), backend="c")
    z_one = slc.paper_initial_state()
    t_law = alternated({"law": ((lambda: law(0.3, z_one)), 2000)}, rounds=5)["law"] * 1e6
    print(f"   -> ctrl(t, z) of PaperController (trajectory jets, manifold check, u_cl), one call: {t_law:.2f} µs")

    # 4. derive and simulations -----------------------------------------------------------------
    print("\n4. Wall times")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--quiet", "--out", tmp], cwd=ROOT, check=True)
        print(f"   make derive (python -m derive): {time.perf_counter() - t0:.1f} s")
    with tempfile.TemporaryDirectory() as tmp:  # the C library from nothing: its parts side by side
        from slungload_codegen.artifacts import generated_dir
        from slungload_codegen.kernels import build as c_build

        old, os.environ["SLUNGLOAD_CACHE_DIR"] = os.environ.get("SLUNGLOAD_CACHE_DIR"), tmp
        try:
            t0 = time.perf_counter()
            c_build.build(generated_dir())
            print(f"   the C library, built from nothing ({len(c_build.sources(generated_dir()))} translation units, "
                  f"{os.cpu_count()} compilers at once): {time.perf_counter() - t0:.1f} s wall")
        finally:
            os.environ.pop("SLUNGLOAD_CACHE_DIR")
            if old is not None:
                os.environ["SLUNGLOAD_CACHE_DIR"] = old
    import tracemalloc

    paper = slc.PaperController(slc.Params())
    slc.simulate(paper, slc.paper_initial_state(), t_final=1.0, dt=0.001, keep="summary")  # first-call costs
    tracemalloc.start()
    t0 = time.perf_counter()
    s = slc.simulate(paper, slc.paper_initial_state(), t_final=1000.0, dt=0.001, keep="summary")
    wall, peak = time.perf_counter() - t0, tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"   one run of 10^6 steps (1000 s, dt = 1 ms, rk4), keep='summary': {wall:.2f} s, peak "
          f"{peak / 2**20:.1f} MiB traced ({s.status.code.value}; keep='samples' would hold at least "
          f"{(s.n_valid * (18 + 6 + 2 + 30) * 8) / 2**20:.0f} MiB: z, u, T and the jets alone)")
    z0 = slc.paper_initial_state()
    ctrl = slc.PaperController(slc.Params(), backend="c")
    sims = {(engine, method): ((lambda engine=engine, method=method: slc.simulate(
        ctrl, z0, t_final=10.0, dt=0.01, method=method, engine=engine)), 1)
        for engine in ("c", "python") for method in ("rk4", "euler")}
    for (engine, method), t in alternated(sims, rounds=3).items():
        print(f"   paper simulation, 10 s, dt = 0.01, {method:<5} (C backend, {engine:>6} loop): {t * 1e3:9.2f} ms CPU")
    loops = {}
    if casadi_ok:
        import closed_loop

        jets = ctrl.jets(np.arange(2001) * 0.005)
        for normal in (False, True):
            loop = loops["normal" if normal else "closed"] = closed_loop.run(z0, ctrl.P, ctrl.G, jets, 1000, 0.01,
                                                                             normal=normal)
            how = "ū by the normal equations" if normal else "ū in closed form"
            print(f"   paper simulation, 10 s, dt = 0.01, rk4, in C, no Python (CPU): ours {loop['ours']:.2f} ms, "
                  f"CasADi natural ({how}; mapaccum of RK4 + projection) {loop['casadi']:.2f} ms: "
                  f"{loop['casadi'] / loop['ours']:.2f}x (final states agree to {loop['final_difference']:.1e})")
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

    if casadi_ok:
        summary(c_ns, n_ns, s_ns if symforce_ok else {}, python_rows, loops, t_law)
    return 0


def summary(c_ns, n_ns, s_ns, python_rows, loops, t_law):
    """The docs/speed.md table: each figure of ours against the strongest peer measured in this run
    (the one with the smallest peer/ours), within the harness that measured both."""
    print("\n6. Against the strongest peer of this run (peer / ours; above 1: ours is faster)")
    peers_c = {"casadi": "CasADi of our math", "nat": "CasADi natural", "symforce": "SymForce natural"}

    def strongest(name):
        cands = []
        for key, table in (("casadi", c_ns), ("nat", n_ns), ("symforce", s_ns)):
            row = table.get(name, {})
            peer = row.get("casadi", row.get("symforce"))
            if peer is not None:
                cands.append((peer / row["ours"], row["ours"], peer, peers_c[key]))
        return min(cands) if cands else None

    print(f"   {'':<44}{'ours':>10}{'peer':>10}{'ratio':>8}  peer")
    for name in peers.PEER_KERNELS:
        best_row = strongest(name)
        if best_row:
            ratio, ours, peer, who = best_row
            print(f"   {LABEL[name] + ': ns, C':<44}{ours:>10.1f}{peer:>10.1f}{ratio:>7.2f}x  {who}")
    for how, loop in loops.items():
        print(f"   {'10 s closed loop, RK4, in C: ms (' + how + ' ū)':<44}{loop['ours']:>10.2f}{loop['casadi']:>10.2f}"
              f"{loop['casadi'] / loop['ours']:>7.2f}x  CasADi natural, mapaccum")
    for name in peers.PEER_KERNELS:
        row = python_rows[name]
        dm = [(row[k], k) for k in ("cas1", "nat1") if k in row]
        if dm:
            peer, key = min(dm)
            print(f"   {name + ': checked single call, µs':<44}{row['c1']:>10.2f}{peer:>10.2f}{peer / row['c1']:>7.2f}x  "
                  f"CasADi DM call ({'natural' if key == 'nat1' else 'our math'})")
    for name in peers.PEER_KERNELS:
        row = python_rows[name]
        mapped = [(row[k], k) for k in ("casbc", "natbc") if k in row]
        if mapped:
            peer, key = min(mapped)
            print(f"   {name + ': batch of 10⁴, ns per state':<44}{row['cb'] * 1e3:>10.1f}{peer * 1e3:>10.1f}"
                  f"{peer / row['cb']:>7.2f}x  compiled CasADi map ({'natural' if key == 'natbc' else 'our math'})")
    dm_ucl = min(python_rows["closed_loop_input"][k] for k in ("cas1", "nat1"))
    print(f"   {'ctrl(t, z), µs':<44}{t_law:>10.2f}{dm_ucl:>10.2f}{dm_ucl / t_law:>7.2f}x  a CasADi DM call of u_cl")


if __name__ == "__main__":
    sys.exit(main())
