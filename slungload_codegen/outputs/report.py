"""What ``summary.json`` says of a run: its numbers, its slack report and its provenance."""

from __future__ import annotations

import hashlib
import sys
from dataclasses import asdict

import numpy as np

from ..artifacts import generated_dir, manifest
from ..layout import X, Z
from ..sim.airframes import airframe
from ..sim.control import describe
from ..sim.mujoco import MUJOCO_VERSION
from ..sim.slack import slack_summary
from ..sim.turbulence import dryden_scales
from ..studies.spec import GUST_KEYS, SCENARIO_KEYS
from ..version import __version__

__all__ = ["summary", "slack_report", "provenance"]


def provenance(scenario: dict | None, ctrl, res, backend: str, argv, plant=None) -> dict:
    """What produced a result: the scenario, the parameters, gains and trajectory the controller used,
    the plant (its cables, air and motors read off ``plant``, the Plant that ran, where given), the
    integrator, the backend, the package version, the generated code and the command.  A run from
    Python (``res.save``, ``scenario`` None) records no scenario, and its command is the
    interpreter's (``sys.argv``)."""
    h = hashlib.sha256()
    for path in sorted(generated_dir().iterdir()):
        if path.suffix in (".c", ".h", ".py", ".json"):
            h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    fixed = scenario["fixed"] if scenario else {}
    traj = {k[len("traj_"):]: v for k, v in fixed.items() if k.startswith("traj_")}
    record = {k: v for k, v in fixed.items() if k in ("load_mass_factor", "vehicle_mass_factor", "wind_x", "wind_y",
                                                       "wind_z", "load_force_x",
                                                       "load_force_y", "load_force_z", "noise_std", "thrust_limit",
                                                       "sensor_rate", "sensor_latency", *GUST_KEYS)}
    record["engine"] = scenario["plant"] if scenario else res.plant
    if plant is not None:
        record.update(_plant_record(plant))
    elif res.retightenings is not None:
        record["cables"] = "hybrid"
    if scenario is not None:
        if scenario["plant"] == "mujoco":
            record.update(vehicles=scenario["vehicles"], mujoco_version=MUJOCO_VERSION,
                          engine_timestep_s=res.dt / res.substeps)  # substeps is at the top level
        if fixed.get("noise_std"):
            record["seed"] = scenario["seed"]
        if "sensor_rate" in fixed or "sensor_latency" in fixed:
            record["sensor"] = {"rate_hz": fixed.get("sensor_rate"), "latency_s": fixed.get("sensor_latency", 0.0)}
    spec = describe(ctrl)
    params, gains = spec.params, spec.gains
    return {
        "scenario": {k: scenario[k] for k in SCENARIO_KEYS} if scenario else None,
        "params": asdict(params) if params is not None else None,
        "gains": asdict(gains) if gains is not None else None,
        "trajectory": {"name": "paper", **traj} if scenario else None,  # trajectories.paper(**its parameters)
        "plant": record,
        "controller": type(ctrl).__name__,
        "rejection": _rejection_record(spec),
        "method": res.method, "dt": res.dt, "control_rate_hz": res.control_rate, "substeps": res.substeps,
        "backend": backend,
        "version": __version__,
        "generated": {"source_hash": manifest()["source_hash"], "files_sha256": h.hexdigest()},
        "command": ["slungload", *argv] if scenario else list(sys.argv if argv is None else argv),
    }


def _rejection_record(spec) -> dict | None:
    """The rejecting law's estimator and its gains (docs/math.md §12), None for the paper's law."""
    if spec.rejection is None:
        return None
    limit = spec.thrust_limit
    return {"estimator": spec.rejection, "gains": asdict(spec.rejection_gains),
            "thrust_limit_N": None if limit is None or not np.isfinite(limit).all() else np.asarray(limit).tolist()}


def _plant_record(plant) -> dict:
    """What the Plant that ran had of cables, air and motors: our model's cables (and the hybrid
    rule), the turbulence and its scales, the drag the wind acts through, the rigid vehicles' motors."""
    out = {}
    if plant.engine == "model":
        out["cables"] = plant.cables
        if plant.cables == "hybrid":
            out.update(restitution=plant.restitution, stick_speed_m_s=plant.stick_speed)
    d = plant.turbulence
    if d is not None:
        sigma, lengths = dryden_scales(d.altitude, d.intensity)
        out["turbulence"] = {"model": "dryden (MIL-HDBK-1797, low altitude)", "intensity": d.intensity,
                             "altitude_m": d.altitude, "airspeed_m_s": d.airspeed, "sigma_m_s": sigma.tolist(),
                             "lengths_m": lengths.tolist(), "seed": d.seed}
    if plant.drag_model() is not None:
        out["drag"] = plant.drag_model().record()
    if np.any(plant.mean_wind):
        out["mean_wind_m_s"] = [float(v) for v in plant.mean_wind]
    if plant.engine == "mujoco" and plant.vehicles == "rigid":
        q = plant.quadrotor
        gains = {"k_R": q.k_R, "k_Omega": q.k_Omega} if q.loop == "geometric" else {"k_omega": q.k_omega}
        source = q.airframe_source or (airframe("generic").source if q.airframe == "generic" else "")
        out["airframe"] = {"name": q.airframe, **({"source": source} if source else {})}
        out["inner_loop"] = {"loop": q.loop, "rate_hz": q.attitude_rate, **gains,
                             "torque_limit_Nm": np.broadcast_to(np.asarray(q.torque_limit, dtype=float), (3,)).tolist()}
        if q.motors is not None:
            out["motors"] = asdict(q.motors)
    return out


def summary(res, ctrl) -> dict:
    """The numbers of ``summary.json`` for a run."""
    n = len(res.t)
    out = {"status": res.status.code.value, "status_message": str(res.status), "method": res.method,
           "dt": res.dt, "samples": n, "t_end": float(res.t[-1]) if n else 0.0, "wall_time_s": res.wall_time,
           "plant": res.plant}
    out["slack"] = slack_report(res)
    trajectory = describe(ctrl).trajectory  # a foreign law may follow none we know
    if n and trajectory is not None:
        out["final_position_error_m"] = float(np.linalg.norm(res.z[-1, Z.p] - trajectory.position(res.t[-1:])[0]))
    if n:
        thrust = np.linalg.norm(res.u.reshape(n, 2, 3), axis=2)
        out.update(
            final_theta_deg=float(np.degrees(res.x[-1, X.theta])),
            final_psi_deg=float(np.degrees(res.x[-1, X.psi])),
            min_tension_N=[float(v) for v in res.tensions.min(axis=0)],
            max_tension_N=[float(v) for v in res.tensions.max(axis=0)],
            min_thrust_norm_N=[float(v) for v in thrust.min(axis=0)],
            max_thrust_norm_N=[float(v) for v in thrust.max(axis=0)],
        )
        if hasattr(res, "gamma"):  # an attitude run
            after = res.t >= 3.0
            out.update(
                final_gamma_deg=[float(v) for v in np.degrees(res.gamma[-1])],
                max_gamma_after_3s_deg=float(np.degrees(res.gamma[after]).max()) if after.any() else None,
                min_thrust_N=[float(v) for v in res.thrust.min(axis=0)],
                max_thrust_N=[float(v) for v in res.thrust.max(axis=0)],
            )
    return out


def slack_report(res) -> dict:
    """summary.json's slack report: on MuJoCo and on the hybrid model (``cables="hybrid"``), per cable
    how often (deep and shallow episodes), from when to when, for how long in all and the worst
    shortening, when both were taut again, every interval, and on the hybrid model each
    re-tightening's impulse (:func:`~slungload_codegen.sim.slack.slack_summary`); on our model with
    taut cables, where a slack cable ends the run (status ``slack_cable``), whether it did."""
    if res.slack is None:
        return {"went_slack": res.status.code.value == "slack_cable", "ends_the_run": True,
                "at_s": res.status.time if res.status.code.value == "slack_cable" else None}
    return slack_summary(res.slack, res.retightenings)
