"""Command line: ``slungload simulate --scenario paper --out DIR``.

Outputs are written into a temporary folder beside DIR and moved into place
only when complete, so DIR is either complete or absent; an existing DIR is
replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from .errors import SlungloadError
from .outputs.folder import MARKER, check_out_dir
from .params import PARAM_NAMES
from .studies.scenario import SCENARIOS, load_scenario
from .studies.spec import BACKENDS, GUST_KEYS, SCENARIO_KEYS, validate_scenario

__all__ = ["main", "load_scenario", "MARKER"]

DASK_CONNECT_TIMEOUT = "10s"  # how long `sweep --dask ADDRESS` waits for the scheduler


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {value}")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number; got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be finite; got {text}")
    return value


# argparse takes "-1e3" for an option (its own pattern knows only -1 and -1.5): every number is a value
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser for which any negative number, ``-1e3`` included, is a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or name not in PARAM_NAMES:
        raise argparse.ArgumentTypeError(f"must be NAME=VALUE with NAME one of {', '.join(PARAM_NAMES)}; got {text!r}")
    return name, _finite(value)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="slungload", description="Slung-load transportation with two aerial vehicles.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate a scenario and write trajectory, summary and Fig. 3 panels")
    sim.add_argument("--scenario", default="paper",
                     help=f"a scenario file (TOML, the keys of a sweep spec without [axes]) or a shipped one: "
                          f"{', '.join(SCENARIOS)} (default: paper); the flags below override it")
    sim.add_argument("--method", choices=("rk4", "euler"), help="integrator (default: the scenario's, rk4)")
    sim.add_argument("--dt", type=_finite, help="step [s] of continuous feedback (default: the scenario's, 0.01)")
    sim.add_argument("--control-rate", type=_finite, metavar="HZ",
                     help="sampled-data control: the controller at k/HZ only, its output held (zero-order hold) "
                          "while the plant integrates finer steps (instead of --dt)")
    sim.add_argument("--substeps", type=_positive_int,
                     help="plant steps per control period with --control-rate (default: plant step <= 1 ms)")
    sim.add_argument("--t-final", type=_finite, help="horizon [s] (default: the scenario's, 10)")
    sim.add_argument("--backend", choices=BACKENDS, help="kernel backend (default: the scenario's, c)")
    sim.add_argument("--out", type=Path, required=True, help="output folder")
    sim.add_argument("--force", action="store_true", help="replace --out if it exists")
    sim.add_argument("--no-figures", action="store_true", help="skip the Fig. 3 panels")
    sim.add_argument("--figure-format", choices=("png", "pdf", "svg"), default="png", help="of the panels (default png)")
    sim.add_argument("--animate", action="store_true", help="also write animation.mp4 and animation.gif (slow)")
    sim.add_argument("--attitude", action="store_true",
                     help="vehicles push only along their thrust directions r_i: the attitude loop of SPEC §8")
    sim.add_argument("--param", action="append", type=_param, metavar="NAME=VALUE", default=[],
                     help="a physical parameter (m, m1, m2, l1, l2, w1, w2, g; SPEC §1) of the system, for the "
                          "controller's model and the true plant alike; repeat for several (over the scenario's "
                          "[params])")
    pl = sim.add_argument_group("true plant (differs from the controller's model; defaults: none)")
    pl.add_argument("--load-mass-factor", type=_finite, help="true load mass = factor x the model's")
    pl.add_argument("--load-force", type=_finite, nargs=3, metavar=("FX", "FY", "FZ"),
                    help="a steady force on the load [N] (scenario: load_force_x, _y, _z under [fixed])")
    pl.add_argument("--wind", type=_finite, nargs=3, metavar=("FX", "FY", "FZ"),
                    help="the earlier name of --load-force: a force on the load [N], not a wind speed (that is "
                         "--mean-wind)")
    pl.add_argument("--mean-wind", type=_finite, nargs=3, metavar=("VX", "VY", "VZ"),
                    help="a steady wind [m/s], acting through drag on the vehicles and the load (under "
                         "--turbulence, if given)")
    pl.add_argument("--drag", choices=("on", "off"),
                    help="on (default): the airframe's drag, always on rigid vehicles and wherever the air moves; "
                         "off: none")
    pl.add_argument("--noise-std", type=_finite, help="std of the state measurement noise (the controller projects each measurement onto the manifold)")
    pl.add_argument("--seed", type=int, help="seed of the measurement noise (default: the scenario's, 0)")
    pl.add_argument("--thrust-limit", type=_finite, help="largest force magnitude of each vehicle [N]")
    pl.add_argument("--gust", type=_finite, nargs=5, metavar=("FX", "FY", "FZ", "START", "DURATION"),
                    help="a force [N] on the load from START for DURATION [s] (on top of --wind)")
    pl.add_argument("--plant", choices=("model", "mujoco"),
                    help="model: our model z' = Z(z, u) (default); mujoco: the MuJoCo engine, slack-capable cables "
                         "(needs --control-rate; pip install 'slungload-codegen[mujoco]'); writes model.xml")
    pl.add_argument("--cables", choices=("taut", "hybrid"),
                    help="on our model: taut (default, the paper's: a cable that would go slack ends the run) or "
                         "hybrid (cables go slack and snap taut again, events located inside the plant steps; "
                         "needs --control-rate)")
    pl.add_argument("--restitution", type=_finite,
                    help="with --cables hybrid: separation speed / closing speed at a re-tightening, in [0, 1] "
                         "(default 0: inelastic)")
    pl.add_argument("--turbulence", choices=("none", "dryden"),
                    help="dryden: Dryden turbulence (MIL-HDBK-1797, seeded by --seed) acting through linear drag on "
                         "the vehicles and the load (default none)")
    pl.add_argument("--turbulence-intensity", choices=("light", "moderate", "severe"),
                    help="the Dryden turbulence's intensity: W20 = 15, 30 or 45 kt (default light)")
    pl.add_argument("--sensor-rate", type=_finite, help="the sensor's readings per second [Hz] (default: one per "
                                                       "control sample; needs --control-rate)")
    pl.add_argument("--sensor-latency", type=_finite, help="how long after it is taken a reading reaches the "
                                                          "controller [s] (default 0; needs --control-rate)")
    pl.add_argument("--airframe", metavar="NAME|FILE",
                    help="on --vehicles rigid: the vehicles' airframe (masses, body, rotors, motors, drag): generic "
                         "(default: the paper's vehicles), hummingbird, or the path of an airframe .toml file")
    sim.add_argument("--rejection", choices=("none", "observer", "integral"),
                     help="the paper's law (none, default) or it with an estimate of the disturbances cancelled "
                          "outside its bounded position loop: observer (the derived disturbance observer) or "
                          "integral (integral action); needs --control-rate (docs/math.md §12)")
    pl.add_argument("--vehicles", choices=("point", "rigid"),
                    help="on --plant mujoco: point masses driven by forces (default), or rigid-body quadrotors with "
                         "an inner attitude loop, flown by the attitude controller (implies --attitude)")

    an = sub.add_parser("animate", help="an MP4 or GIF of a result folder written by simulate")
    an.add_argument("result", type=Path, help="a folder written by slungload simulate")
    an.add_argument("--format", choices=("mp4", "gif", "both"), default="mp4", help="(default mp4)")
    an.add_argument("--fps", type=_finite, help="frames per second (default 30 for mp4, 15 for gif)")
    an.add_argument("--renderer", choices=("scene", "mujoco"), default="scene",
                    help="scene: the viewer's scene drawn with Pillow (default); mujoco: a MuJoCo result through "
                         "MuJoCo's offscreen renderer (needs EGL or OSMesa)")

    sw = sub.add_parser("sweep", help="many runs over initial conditions, gains and perturbations (TOML spec)")
    sw.add_argument("--spec", type=Path, required=True, help="sweep spec (TOML); see slungload_codegen.studies.sweeps")
    sw.add_argument("--out", type=Path, required=True, help="output folder; rerun to resume")
    sw.add_argument("--workers", type=_positive_int, help="threads (default: one per CPU)")
    sw.add_argument("--backend", choices=("c", "numpy"), default="c",
                    help="kernel backend of every run (numpy: no C compiler needed; slower)")
    sw.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster: a scheduler address, or 'local'")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _with_flags(scenario: dict, args) -> dict:
    """The scenario with the command line's flags applied (a flag given wins over the file)."""
    out = dict(scenario, fixed=dict(scenario["fixed"]))
    for key, value in (("t_final", args.t_final), ("dt", args.dt), ("method", args.method), ("seed", args.seed)):
        if value is not None:
            out[key] = value
    if args.attitude:
        out["attitude"] = True
    for key in ("plant", "vehicles", "cables", "turbulence", "turbulence_intensity", "airframe", "backend",
                "rejection", "drag"):
        if getattr(args, key) is not None:
            out[key] = getattr(args, key)
    if args.vehicles == "rigid":
        out["attitude"] = True
    if args.turbulence_intensity is not None and out["turbulence"] != "dryden":
        raise SlungloadError(f"--turbulence-intensity {args.turbulence_intensity} is the Dryden turbulence's: give "
                             "--turbulence dryden too (or a scenario with turbulence = 'dryden')")
    out["params"] = {**scenario["params"], **dict(args.param)}
    fixed = out["fixed"]
    for key, value in (("load_mass_factor", args.load_mass_factor), ("noise_std", args.noise_std),
                       ("thrust_limit", args.thrust_limit), ("control_rate", args.control_rate),
                       ("substeps", args.substeps), ("restitution", args.restitution),
                       ("sensor_rate", args.sensor_rate), ("sensor_latency", args.sensor_latency)):
        if value is not None:
            fixed[key] = float(value)
    if args.wind is not None:
        print("slungload: --wind is a force on the load [N] (its new name: --load-force); a wind speed in m/s is "
              "--mean-wind", file=sys.stderr)
        if args.load_force is not None:
            raise SlungloadError("give --load-force or its earlier name --wind, not both")
    force = args.load_force if args.load_force is not None else args.wind
    if force is not None:
        for a in "xyz":  # one name for the force on the load: the flag's wins over the file's
            fixed.pop(f"wind_{a}", None)
            fixed.pop(f"load_force_{a}", None)
        fixed.update({f"load_force_{a}": float(v) for a, v in zip("xyz", force)})
    if args.mean_wind is not None:
        fixed.update({f"mean_wind_{a}": float(v) for a, v in zip("xyz", args.mean_wind)})
    if args.gust is not None:
        fixed.update(dict(zip(GUST_KEYS, map(float, args.gust))))
    if args.dt is not None and "control_rate" in fixed:
        raise SlungloadError(f"give --dt (continuous feedback) or a control rate, not both; got --dt {args.dt} and "
                             f"control_rate = {fixed['control_rate']}")
    if "substeps" in fixed and "control_rate" not in fixed:
        raise SlungloadError("--substeps is the plant's steps per control period: give --control-rate too")
    return validate_scenario({k: out[k] for k in SCENARIO_KEYS})


def simulate_command(args) -> int:
    from .outputs.save import write_result
    from .sim.mujoco import MujocoPlant
    from .sim.simulate import simulate
    from .studies.runs import build_run, initial_state

    check_out_dir(args.out, args.force)  # before the run, not after it
    scenario = _with_flags(load_scenario(args.scenario), args)
    ctrl, x0, plant, sampling = build_run(scenario, {"run": 0, **scenario["fixed"]}, scenario["backend"],
                                          noise_seed=scenario["seed"])
    res = simulate(ctrl, initial_state(ctrl, x0), t_final=scenario["t_final"], method=scenario["method"],
                   plant=plant, **sampling)
    info = write_result(res, ctrl, args.out, scenario=scenario, argv=args.argv, plant=plant, force=args.force,
                        figures=not args.no_figures, figure_format=args.figure_format)
    # one run time everywhere (here, summary.json's wall_time_s, res.wall_time): the loop's own
    print(f"{scenario['name']}: {res.status} ({len(res.t)} samples, simulated in {res.wall_time:.3f} s)")
    if "intervals" in info["slack"]:
        rep = info["slack"]
        print("  slack cables: " + (", ".join(f"cable {i} {rep[f'cable{i}']['intervals']} time(s), "
                                              f"{rep[f'cable{i}']['total_s']:.3f} s in all"
                                              for i in (1, 2) if rep[f"cable{i}"]["intervals"]) or "none"))
        if rep["went_slack"]:
            again = rep["both_taut_again_s"]
            print("  " + (f"both taut again at {again:.4f} s" if again is not None else "a cable is slack at the end")
                  + (f"; largest re-tightening impulse {rep['max_impulse_Ns']:.4f} N s" if "max_impulse_Ns" in rep
                     else ""))
    if "final_position_error_m" in info:
        print(f"  final position error {info['final_position_error_m'] * 100:.3f} cm, "
              f"theta {info['final_theta_deg']:.3f} deg, psi {info['final_psi_deg']:.4f} deg, "
              f"tensions {min(info['min_tension_N']):.3f}..{max(info['max_tension_N']):.3f} N")
    print(f"  wrote {args.out}/ (trajectory.npz, summary.json, scenario.toml, viewer.html"
          f"{', model.xml' if isinstance(plant, MujocoPlant) else ''}"
          f"{'' if args.no_figures else f', fig3*.{args.figure_format}'})")
    if args.animate and not len(res.t):
        print("  no animation: the run stopped before its first sample")
    elif args.animate:  # from the folder just written, as `slungload animate` would
        for path in _animate(args.out, "both", None):
            print(f"  wrote {path}")
    return 0 if res.status.ok else 3


def _animate(folder: Path, fmt: str, fps: float | None, renderer: str = "scene") -> list[Path]:
    """One pass of frames for every format asked for (``both``: the MP4 and, from every other frame, the GIF)."""
    from .outputs.animation import animate_all

    return animate_all(folder, ("mp4", "gif") if fmt == "both" else (fmt,), fps, renderer=renderer)


def animate_command(args) -> int:
    for path in _animate(args.result, args.format, args.fps, args.renderer):
        print(f"wrote {path}")
    return 0


def sweep_command(args) -> int:
    from concurrent.futures import ThreadPoolExecutor

    from .studies.sweeps import load_spec, sweep
    from .studies.sweeps import summary as sweep_summary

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
            try:
                client = Client(args.dask, timeout=DASK_CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise SlungloadError(f"cannot reach the Dask scheduler at {args.dask}: {exc}") from None
        executor = client.get_executor()
    elif args.workers:
        executor = ThreadPoolExecutor(max_workers=args.workers)
    try:
        res = sweep(spec, out_dir=args.out, executor=executor, progress=not args.no_progress, backend=args.backend)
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
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    args.argv = argv
    try:
        if args.command == "simulate":
            return simulate_command(args)
        if args.command == "sweep":
            return sweep_command(args)
        if args.command == "animate":
            return animate_command(args)
    except SlungloadError as exc:
        print(f"slungload: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the disk, the network (a Dask scheduler), permissions
        print(f"slungload: error: {exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else ""),
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("slungload: interrupted (a sweep resumes where it stopped: rerun the same command)", file=sys.stderr)
        return 130
    return 1


if __name__ == "__main__":
    sys.exit(main())
