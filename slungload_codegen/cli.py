"""Command line: ``slungload simulate --scenario paper --out DIR``.

Outputs are written into a temporary folder beside DIR and moved into place
only when complete, so DIR is either complete or absent; an existing DIR is
replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .errors import SlungloadError

SCENARIOS = ("paper",)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="slungload", description="Slung-load transportation with two aerial vehicles.")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="simulate a scenario and write trajectory, summary and Fig. 3 panels")
    sim.add_argument("--scenario", default="paper", help=f"scenario name: {', '.join(SCENARIOS)} (default: paper)")
    sim.add_argument("--method", choices=("rk4", "euler"), default="rk4")
    sim.add_argument("--dt", type=float, default=0.01, help="step [s] (default 0.01)")
    sim.add_argument("--t-final", type=float, default=10.0, help="horizon [s] (default 10)")
    sim.add_argument("--backend", choices=("c", "numpy"), default="c")
    sim.add_argument("--out", type=Path, required=True, help="output folder")
    sim.add_argument("--force", action="store_true", help="replace --out if it exists")
    sim.add_argument("--no-figures", action="store_true", help="skip the PNG panels")
    sim.add_argument("--attitude", action="store_true",
                     help="vehicles push only along their thrust directions r_i: the attitude loop of SPEC §8")
    pl = sim.add_argument_group("true plant (differs from the controller's model; defaults: none)")
    pl.add_argument("--load-mass-factor", type=float, help="true load mass = factor x the model's")
    pl.add_argument("--wind", type=float, nargs=3, metavar=("FX", "FY", "FZ"), help="constant force on the load [N]")
    pl.add_argument("--noise-std", type=float, default=0.0, help="std of the state measurement noise (the controller projects each measurement onto the manifold)")
    pl.add_argument("--seed", type=int, default=0, help="seed of the measurement noise")
    pl.add_argument("--thrust-limit", type=float, help="largest force magnitude of each vehicle [N]")

    sw = sub.add_parser("sweep", help="many runs over initial conditions, gains and perturbations (TOML spec)")
    sw.add_argument("--spec", type=Path, required=True, help="sweep spec (TOML); see slungload_codegen.sweeps")
    sw.add_argument("--out", type=Path, required=True, help="output folder; rerun to resume")
    sw.add_argument("--workers", type=int, help="threads (default: one per CPU)")
    sw.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster: a scheduler address, or 'local'")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _scenario(name: str, backend: str, attitude: bool = False, off_manifold: str = "refuse"):
    from . import trajectories
    from .control import AttitudeController, PaperController, paper_initial_state
    from .params import Gains, Params

    if name not in SCENARIOS:
        raise SlungloadError(f"unknown scenario {name!r}; known scenarios: {', '.join(SCENARIOS)}")
    P = Params()
    cls = AttitudeController if attitude else PaperController
    ctrl = cls(P, gains=Gains(), trajectory=trajectories.paper(), backend=backend, off_manifold=off_manifold)
    return ctrl, paper_initial_state(P, attitude=attitude)


def _plant(args):
    from .params import Params
    from .plant import Plant

    P = Params()
    return Plant(
        params=Params(m=P.m * args.load_mass_factor) if args.load_mass_factor is not None else None,
        force=list(args.wind) + [0.0] * 6 if args.wind is not None else None,
        noise_std=args.noise_std,
        seed=args.seed,
        thrust_limit=args.thrust_limit if args.thrust_limit is not None else float("inf"),
    )


def summary(res, ctrl) -> dict:
    """The numbers of ``summary.json`` for a run."""
    n = len(res.t)
    out = {"status": res.status.code.value, "status_message": str(res.status), "method": res.method,
           "dt": res.dt, "samples": n, "t_end": float(res.t[-1]) if n else 0.0, "wall_time_s": res.wall_time}
    if n:
        err = res.z[:, 0:3] - ctrl.trajectory.position(res.t)
        thrust = np.linalg.norm(res.u.reshape(n, 2, 3), axis=2)
        out.update(
            final_position_error_m=float(np.linalg.norm(err[-1])),
            final_theta_deg=float(np.degrees(res.x[-1, 12])),
            final_psi_deg=float(np.degrees(res.x[-1, 14])),
            min_tension_N=[float(v) for v in res.tensions.min(axis=0)],
            max_tension_N=[float(v) for v in res.tensions.max(axis=0)],
            min_thrust_norm_N=[float(v) for v in thrust.min(axis=0)],
            max_thrust_norm_N=[float(v) for v in thrust.max(axis=0)],
        )
        if res.gamma is not None:
            after = res.t >= 3.0
            out.update(
                final_gamma_deg=[float(v) for v in np.degrees(res.gamma[-1])],
                max_gamma_after_3s_deg=float(np.degrees(res.gamma[after]).max()) if after.any() else None,
                min_thrust_N=[float(v) for v in res.thrust.min(axis=0)],
                max_thrust_N=[float(v) for v in res.thrust.max(axis=0)],
            )
    return out


def write_outputs(out: Path, force: bool, write) -> None:
    """Call ``write(tmp_dir)`` and move tmp_dir to ``out`` once it is complete."""
    out = Path(out)
    if out.exists() and not force:
        raise SlungloadError(f"{out} exists; pass --force to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        write(tmp)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, old / "x")
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def simulate_command(args) -> int:
    from .plots import attitude_panels, fig3_panels
    from .simulate import simulate

    if args.out.exists() and not args.force:
        raise SlungloadError(f"{args.out} exists; pass --force to replace it")
    # noisy measurements are off the manifold: the controller projects each one first (see Plant)
    ctrl, z0 = _scenario(args.scenario, args.backend, args.attitude,
                         off_manifold="project" if args.noise_std else "refuse")
    plant = _plant(args)
    start = time.perf_counter()
    res = simulate(ctrl, z0, t_final=args.t_final, dt=args.dt, method=args.method, plant=plant)
    total = time.perf_counter() - start
    info = summary(res, ctrl)
    info["scenario"] = args.scenario
    info["backend"] = args.backend
    info["attitude"] = args.attitude
    if res.saturated is not None:
        info["saturated_samples"] = int(res.saturated.sum())

    def write(tmp: Path):
        arrays = dict(t=res.t, z=res.z, u=res.u, tensions=res.tensions, x=res.x)
        if args.attitude:
            arrays.update(zbar=res.zbar, thrust=res.thrust, omega_r=res.omega_r, gamma=res.gamma, u_cl=res.u_cl)
        np.savez(tmp / "trajectory.npz", **arrays)
        if not args.no_figures:
            fig3_panels(res, ctrl, tmp)
            if args.attitude:
                attitude_panels(res, tmp)
        (tmp / "summary.json").write_text(json.dumps(info, indent=2) + "\n")

    write_outputs(args.out, args.force, write)
    print(f"{args.scenario}: {res.status} ({len(res.t)} samples, simulated in {total:.3f} s)")
    if "final_position_error_m" in info:
        print(f"  final position error {info['final_position_error_m'] * 100:.3f} cm, "
              f"theta {info['final_theta_deg']:.3f} deg, psi {info['final_psi_deg']:.4f} deg, "
              f"tensions {min(info['min_tension_N']):.3f}..{max(info['max_tension_N']):.3f} N")
    print(f"  wrote {args.out}/ (trajectory.npz, summary.json{'' if args.no_figures else ', fig3*.png'})")
    return 0 if res.status.ok else 3


def sweep_command(args) -> int:
    from concurrent.futures import ThreadPoolExecutor

    from .sweeps import load_spec, summary as sweep_summary, sweep

    spec = load_spec(args.spec)  # checked before anything runs
    client = cluster = executor = None
    if args.dask:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise SlungloadError("--dask needs Dask: pip install -e '.[cluster]'") from None
        if args.dask == "local":
            cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True)
            client = Client(cluster)
        else:
            client = Client(args.dask)
        executor = client.get_executor()
    elif args.workers:
        executor = ThreadPoolExecutor(max_workers=args.workers)
    try:
        res = sweep(spec, out_dir=args.out, executor=executor, progress=not args.no_progress)
    finally:
        if executor is not None and client is None:
            executor.shutdown()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    info = sweep_summary(res)
    print(f"{info['name']}: {info['runs']} runs ({res.computed} computed now), outcomes {info['status_counts']}")
    print(f"  wrote {args.out}/ (runs.csv, results.csv, summary.json, maps)")
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "simulate":
            return simulate_command(args)
        if args.command == "sweep":
            return sweep_command(args)
    except SlungloadError as exc:
        print(f"slungload: error: {exc}", file=sys.stderr)
        return 2
    return 1


if __name__ == "__main__":
    sys.exit(main())
