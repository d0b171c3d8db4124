"""Command line: ``slungload simulate --scenario paper --out DIR``.

Outputs are written into a temporary folder beside DIR and moved into place
only when complete, so DIR is either complete or absent; an existing DIR is
replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ._process import pid_alive
from .errors import SlungloadError
from .layout import X, Z
from .sweep_spec import BACKENDS, GUST_KEYS, SCENARIO_KEYS

SCENARIOS = ("paper",)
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
    pl = sim.add_argument_group("true plant (differs from the controller's model; defaults: none)")
    pl.add_argument("--load-mass-factor", type=_finite, help="true load mass = factor x the model's")
    pl.add_argument("--wind", type=_finite, nargs=3, metavar=("FX", "FY", "FZ"), help="constant force on the load [N]")
    pl.add_argument("--noise-std", type=_finite, help="std of the state measurement noise (the controller projects each measurement onto the manifold)")
    pl.add_argument("--seed", type=int, help="seed of the measurement noise (default: the scenario's, 0)")
    pl.add_argument("--thrust-limit", type=_finite, help="largest force magnitude of each vehicle [N]")
    pl.add_argument("--gust", type=_finite, nargs=5, metavar=("FX", "FY", "FZ", "START", "DURATION"),
                    help="a force [N] on the load from START for DURATION [s] (on top of --wind)")
    pl.add_argument("--plant", choices=("model", "mujoco"),
                    help="model: our model z' = Z(z, u) (default); mujoco: the MuJoCo engine, slack-capable cables "
                         "(needs --control-rate; pip install 'slungload-codegen[mujoco]'); writes model.xml")
    pl.add_argument("--vehicles", choices=("point", "rigid"),
                    help="on --plant mujoco: point masses driven by forces (default), or rigid-body quadrotors with "
                         "an inner attitude loop, flown by the attitude controller (implies --attitude)")

    an = sub.add_parser("animate", help="an MP4 or GIF of a result folder written by simulate")
    an.add_argument("result", type=Path, help="a folder written by slungload simulate")
    an.add_argument("--format", choices=("mp4", "gif", "both"), default="mp4", help="(default mp4)")
    an.add_argument("--fps", type=_finite, help="frames per second (default 30 for mp4, 15 for gif)")

    sw = sub.add_parser("sweep", help="many runs over initial conditions, gains and perturbations (TOML spec)")
    sw.add_argument("--spec", type=Path, required=True, help="sweep spec (TOML); see slungload_codegen.sweeps")
    sw.add_argument("--out", type=Path, required=True, help="output folder; rerun to resume")
    sw.add_argument("--workers", type=_positive_int, help="threads (default: one per CPU)")
    sw.add_argument("--backend", choices=("c", "numpy"), default="c",
                    help="kernel backend of every run (numpy: no C compiler needed; slower)")
    sw.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster: a scheduler address, or 'local'")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def load_scenario(name_or_path) -> dict:
    """A scenario: a shipped one by name (``paper``) or a TOML file; checked (``validate_scenario``)."""
    import tomllib

    from .sweep_spec import validate_scenario

    text = str(name_or_path)
    if text in SCENARIOS:
        from importlib.resources import files

        data = tomllib.loads(files("slungload_codegen").joinpath(f"scenarios/{text}.toml").read_text())
    else:
        path = Path(text)
        if not path.is_file():
            raise SlungloadError(f"unknown scenario {text!r}: not a shipped one ({', '.join(SCENARIOS)}) nor a file")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise SlungloadError(f"--scenario {text}: not a readable TOML file ({exc})") from None
        except RecursionError:
            raise SlungloadError(f"--scenario {text}: its arrays or tables are nested too deeply to read "
                                 "(a scenario needs two levels: the top and [fixed])") from None
    return validate_scenario(data)


def _with_flags(scenario: dict, args) -> dict:
    """The scenario with the command line's flags applied (a flag given wins over the file)."""
    out = dict(scenario, fixed=dict(scenario["fixed"]))
    for key, value in (("t_final", args.t_final), ("dt", args.dt), ("method", args.method), ("seed", args.seed)):
        if value is not None:
            out[key] = value
    if args.attitude:
        out["attitude"] = True
    for key in ("plant", "vehicles", "backend"):
        if getattr(args, key) is not None:
            out[key] = getattr(args, key)
    if args.vehicles == "rigid":
        out["attitude"] = True
    fixed = out["fixed"]
    for key, value in (("load_mass_factor", args.load_mass_factor), ("noise_std", args.noise_std),
                       ("thrust_limit", args.thrust_limit), ("control_rate", args.control_rate),
                       ("substeps", args.substeps)):
        if value is not None:
            fixed[key] = float(value)
    if args.wind is not None:
        fixed.update({f"wind_{a}": float(v) for a, v in zip("xyz", args.wind)})
    if args.gust is not None:
        fixed.update(dict(zip(GUST_KEYS, map(float, args.gust))))
    if args.dt is not None and "control_rate" in fixed:
        raise SlungloadError(f"give --dt (continuous feedback) or a control rate, not both; got --dt {args.dt} and "
                             f"control_rate = {fixed['control_rate']}")
    if "substeps" in fixed and "control_rate" not in fixed:
        raise SlungloadError("--substeps is the plant's steps per control period: give --control-rate too")
    from .sweep_spec import validate_scenario

    return validate_scenario({k: out[k] for k in SCENARIO_KEYS})


def _toml_string(text: str) -> str:
    """A TOML basic string of ``text``: quotes, backslashes and control characters escaped, every
    other character (an emoji, outside the Basic Multilingual Plane, included) as itself (the file is
    UTF-8; JSON's surrogate-pair escapes are not TOML)."""
    out = []
    for char in text:
        if char in '"\\':
            out.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, int):
        return str(v)
    v = float(v)
    return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


def scenario_toml(scenario: dict) -> str:
    """A scenario as the TOML file that reproduces it (``slungload simulate --scenario FILE``): every
    key of :data:`~slungload_codegen.sweep_spec.SCENARIO_KEYS`, read back by :func:`load_scenario` as
    the same scenario."""
    lines = ["# written by slungload simulate: `slungload simulate --scenario scenario.toml --out DIR` reruns it"]
    lines += [f"{k} = {_toml_value(scenario[k])}" for k in SCENARIO_KEYS if k != "fixed"]
    lines += ["", "[fixed]"] + [f"{_toml_string(k)} = {_toml_value(v)}" for k, v in sorted(scenario["fixed"].items())]
    return "\n".join(lines) + "\n"


def provenance(scenario: dict, ctrl, res, backend: str, argv) -> dict:
    """What produced a result: the scenario, the parameters, gains and trajectory the controller used,
    the plant, the integrator, the backend, the package version, the generated code and the command."""
    import hashlib
    from dataclasses import asdict

    from . import __version__
    from ._generated import generated_dir, manifest

    h = hashlib.sha256()
    for path in sorted(generated_dir().iterdir()):
        if path.suffix in (".c", ".h", ".py", ".json"):
            h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    fixed = scenario["fixed"]
    traj = {k[len("traj_"):]: v for k, v in fixed.items() if k.startswith("traj_")}
    plant = {k: v for k, v in fixed.items() if k in ("load_mass_factor", "wind_x", "wind_y", "wind_z", "noise_std",
                                                      "thrust_limit", *GUST_KEYS)}
    plant["engine"] = scenario["plant"]
    if scenario["plant"] == "mujoco":
        from .mujoco_plant import MUJOCO_VERSION

        plant.update(vehicles=scenario["vehicles"], mujoco_version=MUJOCO_VERSION,
                     engine_timestep_s=res.dt / res.substeps)  # substeps is at the top level
    if fixed.get("noise_std"):
        plant["seed"] = scenario["seed"]
    return {
        "scenario": {k: scenario[k] for k in SCENARIO_KEYS},
        "params": asdict(ctrl.params),
        "gains": asdict(ctrl.gains),
        "trajectory": {"name": "paper", **traj},  # trajectories.paper(**its parameters)
        "plant": plant,
        "controller": type(ctrl).__name__,
        "method": res.method, "dt": res.dt, "control_rate_hz": res.control_rate, "substeps": res.substeps,
        "backend": backend,
        "version": __version__,
        "generated": {"source_hash": manifest()["source_hash"], "files_sha256": h.hexdigest()},
        "command": ["slungload", *argv],
    }


def summary(res, ctrl) -> dict:
    """The numbers of ``summary.json`` for a run."""
    from .results import AttitudeSimulationResult

    n = len(res.t)
    out = {"status": res.status.code.value, "status_message": str(res.status), "method": res.method,
           "dt": res.dt, "samples": n, "t_end": float(res.t[-1]) if n else 0.0, "wall_time_s": res.wall_time,
           "plant": res.plant}
    out["slack"] = slack_report(res)
    if n:
        err = res.z[:, Z.p] - ctrl.trajectory.position(res.t)
        thrust = np.linalg.norm(res.u.reshape(n, 2, 3), axis=2)
        out.update(
            final_position_error_m=float(np.linalg.norm(err[-1])),
            final_theta_deg=float(np.degrees(res.x[-1, X.theta])),
            final_psi_deg=float(np.degrees(res.x[-1, X.psi])),
            min_tension_N=[float(v) for v in res.tensions.min(axis=0)],
            max_tension_N=[float(v) for v in res.tensions.max(axis=0)],
            min_thrust_norm_N=[float(v) for v in thrust.min(axis=0)],
            max_thrust_norm_N=[float(v) for v in thrust.max(axis=0)],
        )
        if isinstance(res, AttitudeSimulationResult):
            after = res.t >= 3.0
            out.update(
                final_gamma_deg=[float(v) for v in np.degrees(res.gamma[-1])],
                max_gamma_after_3s_deg=float(np.degrees(res.gamma[after]).max()) if after.any() else None,
                min_thrust_N=[float(v) for v in res.thrust.min(axis=0)],
                max_thrust_N=[float(v) for v in res.thrust.max(axis=0)],
            )
    return out


def slack_report(res) -> dict:
    """summary.json's slack report: on MuJoCo, per cable how often, from when to when, for how long in
    all and the worst shortening, and every interval; on our model, where a slack cable ends the run
    (status ``slack_cable``), whether it did."""
    if res.slack is None:
        return {"went_slack": res.status.code.value == "slack_cable", "ends_the_run": True,
                "at_s": res.status.time if res.status.code.value == "slack_cable" else None}
    intervals = res.slack
    cables = {}
    for i in (1, 2):
        mine = [s for s in intervals if s.cable == i]
        cables[f"cable{i}"] = {
            "intervals": len(mine), "first_s": mine[0].start if mine else None, "last_s": mine[-1].end if mine else None,
            "total_s": float(sum(s.duration for s in mine)),
            "max_shortening_m": float(max((s.max_shortening for s in mine), default=0.0))}
    return {"went_slack": bool(intervals), "ends_the_run": False, **cables,
            "intervals": [s.as_dict() for s in intervals]}


MARKER = ".slungload-result"  # written into every folder this tool writes; --force replaces only those


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _clean_stale(parent: Path, name: str) -> None:
    """Remove ``.NAME.tmp-PID-*`` / ``.NAME.old-PID-*`` folders left by a run that was killed (PID is gone)."""
    for kind in ("tmp", "old"):
        for stale in parent.glob(f".{name}.{kind}-*"):
            pid = stale.name[len(f".{name}.{kind}-"):].split("-")[0]
            if not (pid.isdigit() and pid_alive(int(pid))):
                shutil.rmtree(stale, ignore_errors=True)


def check_out_dir(out: Path, force: bool) -> Path:
    """Refuse an ``--out`` that cannot hold a result: a file, a dangling symlink, a folder this tool did
    not write (even with ``--force``), or an existing result without ``--force``."""
    out = Path(out)
    if out.is_symlink() and not out.exists():
        raise SlungloadError(f"--out {out} is a dangling symbolic link (to {os.readlink(out)}); remove it or "
                             "choose another folder")
    if out.exists() and not out.is_dir():
        raise SlungloadError(f"--out {out} is a file, not a folder")
    resolved = out.resolve()
    if resolved in (Path.cwd().resolve(), Path.home().resolve(), Path(resolved.anchor)):
        raise SlungloadError(f"--out {out} is the current, home or root folder; write the result into a folder "
                             "of its own")
    if out.exists():
        if not force:
            raise SlungloadError(f"{out} exists; pass --force to replace it")
        if any(out.iterdir()) and not (out / MARKER).exists():
            raise SlungloadError(f"{out} exists and was not written by slungload (it has no {MARKER} file): "
                                 "refusing to replace it, even with --force; choose another folder")
    return out


def write_outputs(out: Path, force: bool, write) -> None:
    """Call ``write(tmp_dir)`` and move tmp_dir to ``out`` once it is complete.

    ``out`` is refused as :func:`check_out_dir` says; the new folder gets the umask's mode (not
    mkdtemp's 0700) and a :data:`MARKER` file.  Folders left behind by a killed run are removed on
    the next run; a write that fails (a full disk, a read-only folder) raises SlungloadError."""
    out = check_out_dir(out, force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        _clean_stale(out.parent, out.name)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=out.parent))
    except OSError as exc:
        raise SlungloadError(f"cannot write into {out.parent}: {exc.strerror or exc}") from None
    try:
        write(tmp)
        (tmp / MARKER).write_text("written by slungload; `slungload simulate --force` may replace this folder\n")
        os.chmod(tmp, 0o777 & ~_umask())
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent))
            os.replace(out, old / "x")
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except OSError as exc:
        raise SlungloadError(f"cannot write the result to {out}: {exc.strerror or exc}"
                             + (f" ({exc.filename})" if exc.filename else "")) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def simulate_command(args) -> int:
    from .mujoco_plant import MujocoPlant
    from .plots import attitude_panels, fig3_panels
    from .simulation import simulate
    from .viewer import write_viewer

    from .sweeps import build_run, initial_state

    check_out_dir(args.out, args.force)  # before the run, not after it
    scenario = _with_flags(load_scenario(args.scenario), args)
    ctrl, x0, plant, sampling = build_run(scenario, {"run": 0, **scenario["fixed"]}, scenario["backend"],
                                          noise_seed=scenario["seed"])
    start = time.perf_counter()
    res = simulate(ctrl, initial_state(ctrl, x0), t_final=scenario["t_final"], method=scenario["method"],
                   plant=plant, **sampling)
    total = time.perf_counter() - start
    info = summary(res, ctrl)
    info["provenance"] = provenance(scenario, ctrl, res, scenario["backend"], args.argv)
    info["scenario"] = scenario["name"]
    info["backend"] = scenario["backend"]
    info["attitude"] = scenario["attitude"]
    info["control_rate_hz"] = res.control_rate
    info["substeps"] = res.substeps
    if res.saturated is not None:
        info["saturated_samples"] = int(res.saturated.sum())

    attitude = scenario["attitude"]

    def write(tmp: Path):
        arrays = dict(t=res.t, z=res.z, u=res.u, tensions=res.tensions, x=res.x,
                      p_star=ctrl.trajectory.position(res.t) if len(res.t) else np.zeros((0, 3)),
                      state_labels=np.array(res.state_labels), input_labels=np.array(res.input_labels),
                      transformed_labels=np.array(res.transformed_labels),
                      provenance=np.array(json.dumps(info["provenance"])))
        if attitude:
            arrays.update(zbar=res.zbar, thrust=res.thrust, omega_r=res.omega_r, gamma=res.gamma, u_cl=res.u_cl)
        np.savez(tmp / "trajectory.npz", **arrays)
        (tmp / "scenario.toml").write_text(scenario_toml(scenario), encoding="utf-8")
        if isinstance(plant, MujocoPlant):  # the engine's model, to open in MuJoCo's own viewer
            (tmp / "model.xml").write_text(plant.mjcf(ctrl.P, res.dt / res.substeps))
        write_viewer(res, tmp / "viewer.html", ctrl.trajectory, title=f"slungload: {scenario['name']}")
        if not args.no_figures:
            fig3_panels(res, ctrl, tmp, args.figure_format)
            if attitude:
                attitude_panels(res, tmp, args.figure_format)
        (tmp / "summary.json").write_text(json.dumps(info, indent=2) + "\n")

    write_outputs(args.out, args.force, write)
    print(f"{scenario['name']}: {res.status} ({len(res.t)} samples, simulated in {total:.3f} s)")
    if "intervals" in info["slack"]:
        rep = info["slack"]
        print("  slack cables: " + (", ".join(f"cable {i} {rep[f'cable{i}']['intervals']} time(s), "
                                              f"{rep[f'cable{i}']['total_s']:.3f} s in all"
                                              for i in (1, 2) if rep[f"cable{i}"]["intervals"]) or "none"))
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


def _animate(folder: Path, fmt: str, fps: float | None) -> list[Path]:
    from .animation import animate

    formats = ("mp4", "gif") if fmt == "both" else (fmt,)
    return [animate(folder, fmt=f, fps=fps if fps is not None else (30.0 if f == "mp4" else 15.0)) for f in formats]


def animate_command(args) -> int:
    for path in _animate(args.result, args.format, args.fps):
        print(f"wrote {path}")
    return 0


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
