"""Closed-loop simulation ż = Z(z, u(t, z)) with projection onto the manifold (SPEC §9).

:func:`simulate` runs one controller from one state on one plant: in the generated C stepper the
controller declares (``c_stepper``) where the plant is our model on the C backend, else in the one
Python loop (:func:`~.loop.run`) over the plant's engine: our model (:mod:`.model_plant`) or
MuJoCo (:mod:`.mujoco_engine`).  Everything here dispatches on what the controller declares
(:func:`~.control.describe`) and on what the plant is (``plant.engine``).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import ParameterError
from ..kernels import clib
from ..kernels.validate import project
from ..layout import Z
from . import loop
from .control import describe
from .hybrid import HybridModelPlant, c_hybrid_status
from .model_plant import AttitudeModelPlant, ModelPlant
from .mujoco_engine import MujocoEngine
from .plant import Plant
from .results import SimulationResult, attitude_result, force_result, transformed
from .sensors import SensorBuffer
from .setup import (
    check_step,
    half_step_jets,
    initial_state,
    kernels_for,
    model_params,
    n_steps,
    noise_refused,
    sampling,
)
from .slack import from_events
from .status import C_STATUS, c_status
from .summary import simulate_summary

__all__ = ["simulate"]

ENGINES = ("auto", "c", "python")


def _engine(spec, kernels, engine: str) -> str:
    """Resolve ``engine``: "auto" is the controller's C stepper where it has one on the C backend."""
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}; got {engine!r}")
    has_c = spec.c_stepper is not None and kernels.lib is not None
    if engine == "auto":
        return "c" if has_c else "python"
    if engine == "c" and not has_c:
        if spec.c_stepper is None:
            raise ParameterError("engine='c' needs a controller that declares a C stepper; this one's c_stepper is "
                                 "None: it runs in the Python loop (engine='python' or 'auto')")
        raise ParameterError("engine='c' needs a controller on the C backend")
    return engine


def simulate(ctrl, z0, t_final: float = 10.0, dt: float | None = None, method: str = "rk4", engine: str = "auto",
             plant=None, P=None, control_rate: float | None = None, substeps: int | None = None,
             keep: str = "samples") -> SimulationResult:
    """Simulate the closed loop of ``ctrl`` from ``z0``.

    Parameters
    ----------
    ctrl : controller
        Any object with the interface of :mod:`slungload_codegen.sim.control` (``state_width``,
        ``output``, ``__call__``; optionally ``c_stepper``, ``jet_order``): the paper's
        :class:`~slungload_codegen.PaperController` (forces, ``ż = Z(z, u_cl(t, z))``) or
        :class:`~slungload_codegen.AttitudeController` (vehicles pushing along r_i, SPEC §8), or a
        function declared with :func:`slc.controller(fn, state_width=18) <slungload_codegen.controller>`.
    z0 : array_like (state_width,)
        Initial state, on the manifold and in Z̃ (checked); with ``output="attitude"`` the
        augmented ``zbar0 = (z0, r1, r2)`` with unit r_i.
    t_final, dt : float
        Horizon and step (default 0.01 s); samples are at ``t_k = k·dt``, ``k = 0, 1, …`` while ``k·dt <= t_final``.
    method : {"rk4", "euler"}
        ``"euler"`` is the companion files' scheme
        ``z_{k+1} = project(z_k + dt·Z(z_k, u(t_k, z_k)))``; ``"rk4"`` is classical
        RK4 followed by the same projection.
    engine : {"auto", "c", "python"}
        ``"c"`` runs every step in the generated C stepper the controller declares, with the
        trajectory jets precomputed at the half steps; ``"python"`` is the loop over the kernels.
        ``"auto"`` (default) is ``"c"`` where the controller has a C stepper on the C backend.
        Both give the same samples to rounding (tested to 1e-12).
    plant : Plant or MujocoPlant, optional
        The true plant where it differs from the controller's model (parameters, external
        forces, measurement noise, thrust limits); ``res.saturated`` then flags the samples
        where a thrust limit was active.  ``None`` or ``Plant()``: the model itself.  Force
        controllers only.  A :class:`~slungload_codegen.MujocoPlant` runs the MuJoCo engine
        instead (needs ``control_rate``; point-mass vehicles for a force controller, rigid-body
        quadrotors for an attitude controller); a slack cable does not stop it: ``res.slack``
        lists the intervals.  ``Plant(cables="hybrid")`` lets our model's cables go slack too
        (SPEC §11; sampled-data control, the paper's law in the C stepper); a plant with drag,
        turbulence or a sensor rate or latency runs in the Python loop.
    P : Params or array_like (8,), optional
        The model's parameters, for a controller that does not carry them (``ctrl.P``);
        the paper's by default.
    control_rate : float, optional
        Sampled-data control [Hz] (instead of ``dt``): the controller is evaluated at
        ``t_k = k / control_rate`` only, on the (measured) state there, and its output is held
        (zero-order hold) while the plant integrates ``substeps`` steps of the chosen ``method``,
        each projected onto the manifold, with the tensions checked after each (a cable that goes
        slack between samples stops the run there, at its own time).  Samples are at the ``t_k``.
        Without it the feedback is continuous: the controller is evaluated at every RK4 stage.
    substeps : int, optional
        Plant steps per control period; default the fewest that keep the plant step at or below
        :data:`PLANT_STEP` (1 ms).  With ``method="euler"`` and ``substeps=1`` a sampled run is
        the continuous Euler run, bit for bit.
    keep : {"samples", "summary"}
        ``"summary"`` keeps no samples: a :class:`~slungload_codegen.sim.summary.RunSummary` (the final
        state, the smallest tensions, the largest forces and tracking error, the status), in memory
        that does not grow with the number of steps (the C stepper runs in chunks; the same samples
        bit for bit).  For the fully actuated C stepper on the model itself (``plant`` None).

    Returns
    -------
    SimulationResult or AttitudeSimulationResult
        When the state leaves Z̃, a tension becomes non-positive (a law that makes a cable push)
        or a value non-finite, the run stops there; ``res.status`` says which and when, and the
        valid samples before it are kept.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.PaperController(slc.Params(), backend="numpy")
    >>> res = slc.simulate(ctrl, slc.paper_initial_state(), t_final=0.05, dt=0.01)
    >>> res.t.shape, res.status.ok
    ((6,), True)

    With an :class:`~slungload_codegen.AttitudeController` the run follows SPEC §8: ``"euler"``
    is ``z ← project(z + dt·Z(z, (U1 r1, U2 r2)))``, ``r_i ← normalise(r_i + dt·ω_ri × r_i)``;
    ``"rk4"`` is RK4 on ``zbar`` followed by the same projection and normalisation.
    """
    if plant is not None and not isinstance(plant, Plant):
        raise ParameterError(f"plant must be a slc.Plant or slc.MujocoPlant; got {type(plant).__name__}")
    if keep not in ("samples", "summary"):
        raise ParameterError(f"keep must be 'samples' or 'summary'; got {keep!r}")
    if keep == "summary":
        return _summary(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps)
    if plant is not None and plant.engine == "mujoco":
        return replace(_simulate_mujoco(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps),
                       controller=ctrl)
    dt, substeps = sampling(dt, control_rate, substeps)
    check_step(dt, t_final, method)
    spec = describe(ctrl)
    plant = plant if plant is not None and not plant.is_nominal() else None
    if plant is not None and spec.output != "force":
        raise ParameterError(f"plant perturbations are supported for force controllers only; this one's output is "
                             f"{spec.output!r}")
    if plant is not None and plant.has_noise() and spec.off_manifold != "project":
        raise noise_refused("Plant")
    hybrid = plant is not None and plant.cables == "hybrid"
    if hybrid:
        _check_hybrid(spec, substeps, engine)
    P = model_params(spec, P)
    Pt = plant.true_params(P) if plant is not None else P  # the true plant's parameters
    z0 = initial_state(z0, spec, Pt)
    n = n_steps(t_final, dt)
    kernels = kernels_for(spec)
    if plant is not None and (plant.has_air() or SensorBuffer.wanted(plant)):  # the Python loop's plant only
        engine = _python_only(plant, engine, substeps)
    engine = _hybrid_engine(spec, kernels, engine) if hybrid else _engine(spec, kernels, engine)
    spec.begin_run(sampled=bool(substeps))
    settings = dict(method=method, dt=dt, control_rate=control_rate, substeps=substeps)
    if hybrid and engine == "c":
        jets = half_step_jets(spec, n, dt)
        start = time.perf_counter()
        out = clib.run_hybrid(kernels.lib, z0, jets, P, spec.G, n, dt, method, plant, substeps,
                              spec.off_manifold == "refuse")
        wall = time.perf_counter() - start
        nv = out["n_valid"]
        status = c_hybrid_status(C_STATUS[out["code"]], out["stop"], out["taut"], P, Pt, dt, substeps)
        intervals, retightenings = from_events(out["events"], out["open_shortening"])
        z = out["z"][:nv]
        with np.errstate(all="ignore"):
            x = transformed(kernels, Pt, project(z, Pt))
        return force_result(z, out["u"][:nv], out["T"][:nv], x, status, wall_time=wall,
                            saturated=out["saturated"][:nv].astype(bool), slack=intervals,
                            retightenings=retightenings, controller=ctrl, **settings)
    if engine == "c":
        jets = half_step_jets(spec, n, dt)  # refuses a trajectory that is not finite, before any step
        start = time.perf_counter()
        out = clib.run(kernels.lib, spec.c_stepper, z0, jets, P, spec.G, n, dt, method, plant, substeps)
        wall = time.perf_counter() - start
        nv = out["n_valid"]
        status = c_status(out["code"], out["stop"], out["T"], Pt, dt, spec.state_width, substeps)
        if spec.output == "force":
            z = out["z"][:nv]
            return force_result(z, out["u"][:nv], out["T"][:nv], transformed(kernels, Pt, z), status, wall_time=wall,
                                saturated=out["saturated"][:nv].astype(bool) if plant is not None else None,
                                controller=ctrl, **settings)
        zbar = out["zbar"][:nv]
        return attitude_result(zbar, out["v"][:nv], out["u_cl"][:nv], out["r_star"][:nv], out["T"][:nv],
                               transformed(kernels, P, zbar[:, : Z.size]), status, wall_time=wall,
                               controller=ctrl, **settings)
    # the same up-front refusal of a trajectory that is not finite, and the rows the C stepper reads
    jets = half_step_jets(spec, n, dt) if spec.jets is not None else None
    if hybrid:
        model = HybridModelPlant(kernels, P, Pt, plant, z0, n, dt, method, substeps, spec.off_manifold == "refuse")
    elif spec.output == "force":
        model = ModelPlant(kernels, P, Pt, plant, z0, n, dt, method, substeps)
    else:
        model = AttitudeModelPlant(kernels, P, z0, dt, method, substeps)
    start = time.perf_counter()
    samples = loop.run(model, spec.law(ctrl, jets), n, dt, continuous=not substeps)
    return replace(model.result(samples, time.perf_counter() - start, control_rate), controller=ctrl)


SUMMARY_MAX_STEPS = 10**10  # the longest keep="summary" run, a few hours of the C stepper


def _summary(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps):
    """simulate(..., keep="summary"): the fully actuated C stepper in chunks (:mod:`.summary`)."""
    if plant is not None and (plant.engine == "mujoco" or not plant.is_nominal()):
        raise ParameterError("keep='summary' runs the model itself (plant=None): a perturbed, hybrid or MuJoCo "
                             "plant keeps its samples (keep='samples')")
    dt, substeps = sampling(dt, control_rate, substeps)
    check_step(dt, t_final, method)
    spec = describe(ctrl)
    kernels = kernels_for(spec)
    if _engine(spec, kernels, engine) != "c" or spec.c_stepper != "fully_actuated":
        raise ParameterError("keep='summary' runs the fully actuated C stepper (PaperController on the C backend, "
                             "engine 'auto' or 'c'); this run is not one: keep='samples'")
    P = model_params(spec, P)
    z0 = initial_state(z0, spec, P)
    n = n_steps(t_final, dt, limit=False)
    if n > SUMMARY_MAX_STEPS:
        raise ParameterError(f"keep='summary' over t_final = {t_final!r} s with dt = {dt!r} s is {n:.3g} steps: at "
                             f"about 1 us a step (the C stepper with its jets) that is {n * 1e-6 / 3600:.3g} hours; it "
                             f"takes at most SUMMARY_MAX_STEPS = {SUMMARY_MAX_STEPS:.0e} steps (split the horizon)")
    return simulate_summary(ctrl, spec, kernels, z0, P, n, dt, method, substeps)


def _check_hybrid(spec, substeps, engine) -> None:
    """Hybrid cables (``Plant(cables="hybrid")``) need a sampled force controller."""
    if not substeps:
        raise ParameterError("hybrid cables (Plant(cables='hybrid')) run sampled-data control: give control_rate "
                             "(Hz), e.g. control_rate=100; the plant locates the cable events between samples")
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}; got {engine!r}")


def _python_only(plant, engine: str, substeps: int) -> str:
    """Drag, turbulence and a sensor with a rate or a latency run in the Python loop (the C steppers
    have none of them); a sensor needs sampled-data control."""
    if SensorBuffer.wanted(plant) and not substeps:
        raise ParameterError("a sensor rate or latency (Plant.sensor_rate, sensor_latency) needs sampled-data "
                             "control: give control_rate")
    if engine == "c":
        raise ParameterError("drag, turbulence and sensor rates or latencies run in the Python loop: engine must "
                             "be 'auto' or 'python'")
    return "python"


def _hybrid_engine(spec, kernels, engine: str) -> str:
    """The hybrid cables' C stepper runs the paper's fully actuated law (the controller's
    ``c_stepper`` "fully_actuated") on the C backend; anything else runs in the Python loop."""
    has_c = spec.c_stepper == "fully_actuated" and kernels.lib is not None
    if engine == "c" and not has_c:
        raise ParameterError("engine='c' with hybrid cables needs the paper's force controller on the C backend "
                             "(its C stepper); this one runs in the Python loop (engine='python' or 'auto')")
    return "c" if engine in ("auto", "c") and has_c else "python"


def _simulate_mujoco(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps):
    """simulate() on a MujocoPlant: the one loop over :class:`~.mujoco_engine.MujocoEngine`."""
    if control_rate is None:
        raise ParameterError("the MuJoCo plant runs sampled-data control: give control_rate (Hz), e.g. "
                             "control_rate=100; the engine takes its own steps between samples")
    period, substeps = sampling(dt, control_rate, substeps, plant.timestep)
    check_step(period, t_final, method)
    if engine not in ("auto", "c", "python"):
        raise ParameterError(f"the MuJoCo plant's engine steps run in C ('c', and 'auto' where they build) or in "
                             f"Python ('python'); got engine={engine!r}")
    spec = describe(ctrl)
    if method != "rk4":
        raise ParameterError(f"the MuJoCo plant integrates with the engine's own RK4; method={method!r} does not "
                             "apply (leave it at 'rk4')")
    if spec.output != plant.output():
        want = {"force": "a force controller (PaperController)",
                "attitude": "an attitude controller (AttitudeController, SPEC §8)"}[plant.output()]
        raise ParameterError(f"MujocoPlant(vehicles={plant.vehicles!r}) flies {want}; this controller's output is "
                             f"{spec.output!r}")
    # a controller that refuses states off the manifold (the paper's laws and slc.controller(fn) by
    # default, and any that declares nothing) stops the run at the first such measurement (a slack
    # cable); one that declares "project" acts on the projection (the rule of control.off_manifold_policy)
    if spec.off_manifold == "refuse" and plant.has_noise():
        raise noise_refused("MujocoPlant")
    P = model_params(spec, P)
    z0 = initial_state(z0, spec, plant.true_params(P))
    n = n_steps(t_final, period)
    jets = half_step_jets(spec, n, period) if spec.jets is not None else None
    mj = MujocoEngine(plant, spec, z0, P, n, period, substeps, engine)
    spec.begin_run(sampled=True)
    start = time.perf_counter()
    samples = loop.run(mj, spec.law(ctrl, jets), n, period, continuous=False)
    return mj.result(samples, time.perf_counter() - start, control_rate)
