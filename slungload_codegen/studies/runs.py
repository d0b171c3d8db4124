"""One run of a sweep or a scenario: the controller, initial state, plant and sampling its
parameters name (the vocabulary of :data:`~.spec.AXES`), and the row of the sweep's table it yields."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np

from ..errors import DomainError
from ..layout import ZBAR, X, Z
from ..params import GAIN_NAMES, PARAM_NAMES, Gains, Params
from ..sim import trajectories
from ..sim.airframes import airframe
from ..sim.laws import AttitudeController, PaperController, paper_initial_state
from ..sim.mujoco import MujocoPlant
from ..sim.plant import Plant, gust
from ..sim.simulate import simulate
from ..sim.turbulence import Dryden
from .spec import GUST_KEYS

__all__ = ["build_run", "model_params", "initial_state", "run_one", "run_chunk", "INITIAL_KEYS"]


def model_params(spec: dict, params: dict) -> Params:
    """The system of a run: the paper's parameters, then the airframe's vehicle masses, then the spec's
    ``[params]``, then the run's ``param.NAME`` axes (SPEC §1); the controller's model and the true
    plant alike."""
    frame = airframe(spec.get("airframe", "generic")).params  # the airframe's vehicle masses come first
    values = {**frame, **spec.get("params", {}),
              **{n: params[f"param.{n}"] for n in PARAM_NAMES if f"param.{n}" in params}}
    return Params(**values)


def build_run(spec: dict, params: dict, backend: str = "c", noise_seed: int | None = None):
    """The controller, initial state, plant and sampling of one run of a spec (a sweep's run, or a
    scenario: the same vocabulary, :data:`AXES`).  Returns ``(ctrl, x0, plant, sampling)``: the
    initial state as transformed coordinates x0 (``h(x0)`` is z0; outside X̃ it raises), and the
    keyword arguments of :func:`~slungload_codegen.simulate` that say how the controller is sampled.
    With no initial-condition key the initial state is the paper's itself (x0 None)."""
    P = model_params(spec, params)
    gains = {n: params[f"gain.{n}"] for n in GAIN_NAMES if f"gain.{n}" in params}
    shape = tuple(params.get(f"traj_{n}") for n in ("radius", "period", "height", "amplitude"))
    # a noisy measurement is off the manifold: the controller projects it first (documented in Plant)
    # on MuJoCo a cable can go slack, which puts the measurement off the manifold too
    # so can a hybrid cable on our model
    noisy = (bool(params.get("noise_std", 0.0)) or spec.get("plant", "model") == "mujoco"
             or spec.get("cables", "taut") == "hybrid" or spec.get("turbulence", "none") != "none")
    cls = AttitudeController if spec.get("attitude") else PaperController
    rejection = spec.get("rejection", "none")
    ctrl = cls(P, gains=Gains(**gains), trajectory=_paper_trajectory(*shape), backend=backend,
               off_manifold="project" if noisy else "refuse", rejection=None if rejection == "none" else rejection)
    k = ctrl.kernels
    x = _initial_x(k, P, params) if any(key in params for key in INITIAL_KEYS) else None
    prefix = "wind_" if any(f"wind_{a}" in params for a in "xyz") else "load_force_"  # wind_*: the earlier name
    wind = ([params.get(f"{prefix}{a}", 0.0) for a in "xyz"] + [0.0] * 6
            if any(f"{prefix}{a}" in params for a in "xyz") else None)
    force = wind
    if any(k in params for k in GUST_KEYS):  # a gust on the load, on top of the wind
        force = gust([params.get(f"gust_{a}", 0.0) for a in "xyz"], params.get("gust_start", 0.0),
                     params.get("gust_duration", 0.0), base=wind)
    seed = int(spec["seed"]) * 1_000_003 + int(params["run"]) if noise_seed is None else noise_seed
    turbulence = (Dryden(spec.get("turbulence_intensity", "light"), seed=seed + 1)
                  if spec.get("turbulence", "none") == "dryden" else None)
    mean_wind = tuple(params.get(f"mean_wind_{a}", 0.0) for a in "xyz")
    true = {}
    if "load_mass_factor" in params:
        true["m"] = P.m * params["load_mass_factor"]
    if "vehicle_mass_factor" in params:
        true.update(m1=P.m1 * params["vehicle_mass_factor"], m2=P.m2 * params["vehicle_mass_factor"])
    kwargs = dict(params=replace(P, **true) if true else None,
                  force=force, noise_std=params.get("noise_std", 0.0), seed=seed,
                  thrust_limit=params.get("thrust_limit", math.inf), turbulence=turbulence,
                  sensor_rate=params.get("sensor_rate"), sensor_latency=params.get("sensor_latency", 0.0),
                  mean_wind=mean_wind)
    frame = airframe(spec.get("airframe", "generic"))
    if spec.get("drag", "on") == "off":
        kwargs["drag"] = False
    elif turbulence is not None or any(mean_wind):  # the wind acts through the airframe's drag
        kwargs["drag"] = frame.drag
    if spec.get("plant", "model") == "mujoco":  # rigid vehicles: their airframe's drag, in still air too
        plant = MujocoPlant(vehicles=spec.get("vehicles", "point"), timestep=params.get("engine_step", 1e-4),
                            quadrotor=frame.quadrotor(), **kwargs)
    else:
        plant = Plant(cables=spec.get("cables", "taut"), restitution=params.get("restitution", 0.0), **kwargs)
    rate = params.get("control_rate")  # sampled-data control at that rate, else continuous feedback at dt
    substeps = params.get("substeps")
    sampling = ({"control_rate": rate, "substeps": None if substeps is None else int(substeps)} if rate
                else {"dt": spec["dt"]})
    return ctrl, x, plant, sampling


INITIAL_KEYS = ("theta0_deg", "psi0_deg", "omega_theta0", "omega_psi0", "offset_x", "offset_y", "offset_z",
                "velocity_x", "velocity_y", "velocity_z")


def _initial_x(k, P, params) -> np.ndarray:
    """g(z0) of the paper's initial state with the initial conditions of ``params`` changed."""
    x = k.state_transform(paper_initial_state(P), P)
    if "theta0_deg" in params:
        x[X.theta] = math.radians(params["theta0_deg"])
    if "psi0_deg" in params:
        x[X.psi] = math.radians(params["psi0_deg"])
    x[X.omega_theta] = params.get("omega_theta0", x[X.omega_theta])
    x[X.omega_psi] = params.get("omega_psi0", x[X.omega_psi])
    for j, axis in enumerate("xyz"):
        x[X.p.start + j] += params.get(f"offset_{axis}", 0.0)
        x[X.v.start + j] = params.get(f"velocity_{axis}", x[X.v.start + j])
    return x


def initial_state(ctrl, x0) -> np.ndarray:
    """z0 = h(x0), or the paper's initial state when ``x0`` is None (with r_i = e3 for the attitude loop)."""
    if x0 is None:
        return paper_initial_state(ctrl.P, attitude=ctrl.state_width == ZBAR.size)
    z0 = ctrl.kernels.state_transform_inverse(x0, ctrl.P)
    if ctrl.state_width == ZBAR.size:
        zbar = np.zeros(ZBAR.size)
        zbar[: Z.size] = z0
        zbar[ZBAR.r1] = zbar[ZBAR.r2] = [0.0, 0.0, 1.0]
        return zbar
    return z0


def run_one(spec: dict, params: dict, backend: str = "c") -> dict:
    """Simulate one run of a sweep and summarise it as a row of :data:`COLUMNS`."""
    ctrl, x, plant, sampling = build_run(spec, params, backend)
    try:
        res = simulate(ctrl, initial_state(ctrl, x), t_final=spec["t_final"], method=spec["method"], plant=plant,
                       **sampling)
    except DomainError as exc:  # the only documented failure of a valid spec: an initial state outside Z~
        return {"run": params["run"], "status": "invalid_initial_state", "t_stop": 0.0, "min_tension": math.nan,
                "final_error": math.nan, "peak_error": math.nan, "peak_thrust": math.nan,
                "saturated_fraction": math.nan, "final_psi_deg": math.nan, "slack_time": math.nan,
                "message": str(exc)}
    n = len(res.t)
    err = np.linalg.norm(res.z[:, Z.p] - ctrl.trajectory.position(res.t), axis=1) if n else np.array([math.nan])
    del ctrl
    sat = float(res.saturated.mean()) if res.saturated is not None and n else 0.0
    if res.status.ok:
        status = "thrust_saturated" if sat > 0 else ("converged" if err[-1] < spec["converge_tol"] else "not_converged")
    else:
        status = res.status.code.value
    return {
        "run": params["run"],
        "status": status,
        "t_stop": float(res.status.time),
        "min_tension": float(res.tensions.min()) if n else math.nan,
        "final_error": float(err[-1]),
        "peak_error": float(np.nanmax(err)) if n else math.nan,
        "peak_thrust": float(np.linalg.norm(res.u.reshape(n, 2, 3), axis=2).max()) if n else math.nan,
        "saturated_fraction": sat,
        "final_psi_deg": float(np.degrees(res.x[-1, X.psi])) if n else math.nan,
        # the time a cable was slack, summed over both (one still slack at the end: until then)
        "slack_time": float(sum((res.status.time if s.end is None else s.end) - s.start for s in res.slack or ())),
        "message": "" if res.status.ok else res.status.message,
    }


@lru_cache(maxsize=256)
def _paper_trajectory(radius=None, period=None, height=None, amplitude=None):
    """The paper's trajectory (or one of its family), built (lambdified) once per process and shape."""
    given = {k: v for k, v in (("radius", radius), ("period", period), ("height", height),
                                ("amplitude", amplitude)) if v is not None}
    return trajectories.paper(**given)


def run_chunk(spec: dict, chunk: list[dict], backend: str = "c") -> list[dict]:
    """Rows of a chunk of runs (a module-level function, so any executor can ship it)."""
    return [run_one(spec, p, backend) for p in chunk]
