"""Closed-loop simulation ż = Z(z, u(t, z)) with projection onto the manifold (SPEC §9).

:func:`simulate` runs one controller from one state: in the generated C stepper the controller
declares (``ctrl.c_stepper``), or in the Python loop (:mod:`slungload_codegen.loops`) for any other
controller; :func:`simulate_batch` runs many states of the fully actuated C stepper in threads.
Everything here dispatches on what the controller declares (:func:`~slungload_codegen.control.describe`).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from . import _clib, loops
from .arrays import as_real_array
from .control import describe, off_manifold_policy
from .errors import CompilerError, DomainError, NonFiniteError, ParameterError, ShapeError
from .layout import ATTITUDE_JETS_WIDTH, SIM_OUTCOMES, U, V, X, Z, ZBAR
from .results import AttitudeSimulationResult, BatchResult, BatchSummary, SimulationResult, StatusCode
from .validate import check_state, state_violation_at

__all__ = ["simulate", "simulate_batch", "SIM_MEMORY_LIMIT", "BATCH_MEMORY_LIMIT", "PLANT_STEP"]

METHODS = ("rk4", "euler")
ENGINES = ("auto", "c", "python")
# SLUNGLOAD_SIM_* outcome numbers of the C steppers -> StatusCode (BAD_ARGUMENT is raised by _clib)
_C_STATUS = {SIM_OUTCOMES[code.name]: code for code in StatusCode}

# The most memory one run's samples may take before simulate refuses it up front (bytes).
SIM_MEMORY_LIMIT = 4 * 2**30
# bytes per sample of a run: z, u, T, x (and zbar, v, u_cl, r*, gamma for attitude runs), plus two jet rows
_BYTES_PER_SAMPLE = (ZBAR.size + V.size + 2 * U.size + 2 + 2 + X.size + 2 * ATTITUDE_JETS_WIDTH) * 8
# The most memory simulate_batch allocates for its samples before it refuses (bytes); see simulate_batch.
BATCH_MEMORY_LIMIT = 4 * 2**30


def _check_step(dt, t_final, method):
    for name, value in (("dt", dt), ("t_final", t_final)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{name} must be a real number; got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{name} must be finite; got {value!r}")
    if dt <= 0:
        raise ParameterError(f"dt must be positive; got {dt!r}")
    if t_final < 0:
        raise ParameterError(f"t_final must be >= 0; got {t_final!r}")
    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}; got {method!r}")


def _n_steps(t_final: float, dt: float) -> int:
    """The number of steps of dt in ``t_final``: the samples ``k·dt`` that do not pass ``t_final``
    (``t_final/dt`` rounded down, up to a relative 1e-9 of rounding, so 10 s of 0.01 s is 1000
    steps and a period longer than ``t_final`` is none).  Refused up front when the run would not
    fit in :data:`SIM_MEMORY_LIMIT`."""
    with np.errstate(all="ignore"):
        n = t_final / dt
    if not math.isfinite(n) or (n + 1) * _BYTES_PER_SAMPLE > SIM_MEMORY_LIMIT:
        need = "an unbounded amount" if not math.isfinite(n) else f"{(n + 1) * _BYTES_PER_SAMPLE / 2**30:.3g} GiB"
        raise ParameterError(f"t_final = {t_final!r} s with dt = {dt!r} s is {n:.4g} steps; their samples would "
                             f"need {need} of memory, more than SIM_MEMORY_LIMIT = {SIM_MEMORY_LIMIT / 2**30:g} GiB: "
                             "use a larger dt or a shorter horizon")
    return int(math.floor(n * (1 + 1e-9)))


def _engine(spec, kernels, engine: str) -> str:
    """Resolve ``engine``: "auto" is the controller's C stepper where it has one on the C backend."""
    has_c = spec.c_stepper is not None and kernels.lib is not None
    if engine == "auto":
        return "c" if has_c else "python"
    if engine == "c" and not has_c:
        if spec.c_stepper is None:
            raise ParameterError("engine='c' needs a controller that declares a C stepper; this one's c_stepper is "
                                 "None: it runs in the Python loop (engine='python' or 'auto')")
        raise ParameterError("engine='c' needs a controller on the C backend")
    return engine


def _half_step_jets(ctrl, n_steps: int, dt: float) -> np.ndarray:
    """The controller's trajectory jets at t = j·dt/2, j = 0 … 2 n_steps (what the steppers read).

    Raises :class:`NonFiniteError` naming the first time where the trajectory is not finite: the
    jets are known before the run, so a reference that turns NaN is refused up front."""
    t = np.arange(2 * n_steps + 1) * (0.5 * dt)
    jets = np.ascontiguousarray(ctrl.jets(t), dtype=np.float64)
    bad = ~np.isfinite(jets).all(axis=-1)
    if bad.any():
        j = int(np.argmax(bad))
        raise NonFiniteError(f"the trajectory is not finite at t = {t[j]:g} s (its jets hold "
                             f"{jets[j][~np.isfinite(jets[j])][0]}): nothing was simulated")
    return jets


def _kernels_for(ctrl):
    """The kernels the loop integrates the model with: the controller's, else C (NumPy without a compiler)."""
    from .kernels import load_kernels

    if getattr(ctrl, "kernels", None) is not None:
        return ctrl.kernels
    try:
        return load_kernels("c")
    except CompilerError:
        return load_kernels("numpy")


def _model_params(ctrl, P):
    from .params import Params, param_array

    if P is None:
        P = getattr(ctrl, "P", None)
    P = param_array(P if P is not None else Params())
    if P.shape != (8,):
        raise ShapeError(f"simulate needs one parameter set P of shape (8,); got {P.shape}")
    return np.ascontiguousarray(P)


# sampled-data control: the plant's integration step is at most this (s) unless ``substeps`` says otherwise
PLANT_STEP = 1e-3


def _sampling(dt, control_rate, substeps, max_step: float = PLANT_STEP):
    """``(sample period, substeps)``: continuous feedback (``control_rate`` None: ``dt``, 0 substeps)
    or sampled-data control at ``control_rate`` Hz with ``substeps`` plant steps per sample
    (default: the fewest that keep the plant step <= ``max_step``)."""
    if control_rate is None:
        if substeps is not None:
            raise ParameterError("substeps is the plant's steps per control period: give control_rate too")
        return (0.01 if dt is None else dt), 0
    if dt is not None:
        raise ParameterError(f"give dt (continuous feedback) or control_rate (samples at k/control_rate), not both; "
                             f"got dt = {dt!r}, control_rate = {control_rate!r}")
    if isinstance(control_rate, bool) or not isinstance(control_rate, (int, float, np.integer, np.floating)) \
            or not math.isfinite(control_rate) or control_rate <= 0:
        raise ParameterError(f"control_rate must be a positive number of Hz; got {control_rate!r}")
    period = 1.0 / float(control_rate)
    if substeps is None:
        substeps = max(1, math.ceil(period / max_step - 1e-9))
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or not 1 <= substeps <= 10**6:
        raise ParameterError(f"substeps must be an integer in 1..1e6; got {substeps!r}")
    return period, int(substeps)


def simulate(ctrl, z0, t_final: float = 10.0, dt: float | None = None, method: str = "rk4", engine: str = "auto",
             plant=None, P=None, control_rate: float | None = None, substeps: int | None = None) -> SimulationResult:
    """Simulate the closed loop of ``ctrl`` from ``z0``.

    Parameters
    ----------
    ctrl : controller
        Any object with the interface of :mod:`slungload_codegen.control` (``state_width``,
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
        lists the intervals.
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
    from .mujoco_plant import MujocoPlant
    from .plant import Plant

    if isinstance(plant, MujocoPlant):
        return _simulate_mujoco(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps)
    dt, substeps = _sampling(dt, control_rate, substeps)
    _check_step(dt, t_final, method)
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}; got {engine!r}")
    spec = describe(ctrl)
    if plant is not None and not isinstance(plant, Plant):
        raise ParameterError(f"plant must be a slc.Plant; got {type(plant).__name__}")
    plant = plant if plant is not None and not plant.is_nominal() else None
    if plant is not None and spec.output != "force":
        raise ParameterError(f"plant perturbations are supported for force controllers only; this one's output is "
                             f"{spec.output!r}")
    if plant is not None and plant.has_noise() and off_manifold_policy(ctrl) != "project":
        raise noise_refused("Plant")
    P = _model_params(ctrl, P)
    Pt = plant.true_params(P) if plant is not None else P  # the true plant's parameters
    z0 = _initial_state(z0, spec, Pt)
    n_steps = _n_steps(t_final, dt)
    kernels = _kernels_for(ctrl)
    engine = _engine(spec, kernels, engine)
    if engine == "c":
        jets = _half_step_jets(ctrl, n_steps, dt)  # refuses a trajectory that is not finite, before any step
        start = time.perf_counter()
        out = _clib.run(kernels.lib, spec.c_stepper, z0, jets, P, ctrl.G, n_steps, dt, method, plant, substeps)
        wall = time.perf_counter() - start
        n = out["n_valid"]
        status = _c_status(out["code"], out["stop"], out["T"], Pt, dt, spec.state_width, substeps)
        if spec.output == "force":
            res = _force_result(kernels, Pt, dt, method, out["z"][:n], out["u"][:n], out["T"][:n], status, wall)
            if plant is not None:
                res.saturated = out["saturated"][:n].astype(bool)
        else:
            res = _attitude_result(kernels, P, dt, method, out["zbar"][:n], out["v"][:n], out["u_cl"][:n],
                                   out["r_star"][:n], out["T"][:n], status, wall)
        res.control_rate, res.substeps = control_rate, substeps
        return res

    jets = None
    if hasattr(ctrl, "jets") and spec.jet_order is not None:
        jets = _half_step_jets(ctrl, n_steps, dt)  # the same up-front refusal, and the rows the C stepper reads
    if spec.output == "force":
        loop = loops.force_loop(ctrl, kernels, P, Pt, plant, n_steps, dt, substeps, jets)
    else:
        loop = loops.attitude_loop(ctrl, kernels, P, jets)
    start = time.perf_counter()
    states, records, tensions, status = loops.run(loop, z0, n_steps, dt, method, substeps)
    wall = time.perf_counter() - start
    n = len(states)
    zs = np.array(states).reshape(n, spec.state_width)
    T = np.array(tensions).reshape(n, 2)
    if spec.output == "force":
        res = _force_result(kernels, Pt, dt, method, zs, np.array([r[0] for r in records]).reshape(n, 6), T,
                            status, wall)
        res.saturated = np.array([r[1] for r in records], dtype=bool) if plant is not None else None
    else:
        v, u_cl, r_star = (np.array([r[i] for r in records]).reshape(n, w) for i, w in ((0, V.size), (1, 6), (2, 6)))
        res = _attitude_result(kernels, P, dt, method, zs, v, u_cl, r_star, T, status, wall)
    res.control_rate, res.substeps = control_rate, substeps
    return res


def _simulate_mujoco(ctrl, z0, t_final, dt, method, engine, plant, P, control_rate, substeps):
    """simulate() on a MujocoPlant: the sampled loop of :func:`slungload_codegen.mujoco_plant.run`."""
    from . import mujoco_plant

    if control_rate is None:
        raise ParameterError("the MuJoCo plant runs sampled-data control: give control_rate (Hz), e.g. "
                             "control_rate=100; the engine takes its own steps between samples")
    period, substeps = _sampling(dt, control_rate, substeps, plant.timestep)
    _check_step(period, t_final, method)
    if engine not in ("auto", "python"):
        raise ParameterError(f"the MuJoCo plant runs its own loop in Python around the engine: engine must be "
                             f"'auto' or 'python'; got {engine!r}")
    spec = describe(ctrl)
    P = _model_params(ctrl, P)
    z0 = _initial_state(z0, spec, plant.true_params(P))
    n_steps = _n_steps(t_final, period)
    jets = _half_step_jets(ctrl, n_steps, period) if hasattr(ctrl, "jets") and spec.jet_order is not None else None
    return mujoco_plant.run(ctrl, spec, z0, P, plant, t_final, period, substeps, method, jets)


def noise_refused(plant: str) -> ParameterError:
    """The error for measurement noise given to a controller that refuses states off the manifold."""
    return ParameterError(f"{plant}(noise_std=...) gives the controller measured states off the constraint manifold, "
                          "and this controller refuses those (off_manifold='refuse'): build it with "
                          "off_manifold='project' (PaperController(..., off_manifold='project'), "
                          "slc.controller(fn, off_manifold='project')) to let it act on each measurement's "
                          "projection onto the manifold")


def _initial_state(z0, spec, P: np.ndarray) -> np.ndarray:
    """``z0`` as one float state of the controller's width, on the manifold and in Z̃ of the true
    parameters ``P`` (and with unit r_i for the attitude loop); a named error otherwise."""
    name = "z0" if spec.state_width == Z.size else "zbar0"
    z0 = as_real_array(z0, name, spec.state_width)
    if z0.shape != (spec.state_width,):
        raise ShapeError(f"{name} must be one state of shape ({spec.state_width},); got {z0.shape}"
                         + (" (simulate_batch runs many)" if spec.output == "force" else ""))
    _check_initial_state(z0, P)
    return z0


def _check_initial_state(z0: np.ndarray, P: np.ndarray) -> None:
    try:
        check_state(z0[: Z.size], P)
    except DomainError as exc:
        raise DomainError(f"initial state: {exc}") from None
    if z0.shape[-1] == ZBAR.size:
        for i, block in ((1, ZBAR.r1), (2, ZBAR.r2)):
            norm = float(np.linalg.norm(z0[block]))
            if abs(norm - 1) > 1e-9:
                raise DomainError(f"initial state: |r{i}| = {norm:.6g}, expected 1 (a unit thrust direction)")


def _transformed(k, P, z, x):
    """``x = g(z)`` of the samples, unless the caller has it (the MuJoCo loop: g of the projections)."""
    if x is not None:
        return x
    return k.state_transform(z, P) if len(z) else np.zeros((0, X.size))


def _force_result(k, P, dt, method, z, u, T, status, wall, x=None) -> SimulationResult:
    n = len(z)
    return SimulationResult(t=np.arange(n) * dt, z=z, u=u, tensions=T, x=_transformed(k, P, z, x), status=status,
                            method=method, dt=float(dt), wall_time=wall)


def _attitude_result(k, P, dt, method, zbar, v, u_cl, r_star, T, status, wall, x=None) -> AttitudeSimulationResult:
    n = len(zbar)
    r = (zbar[:, ZBAR.r1], zbar[:, ZBAR.r2])
    rs = (r_star[:, 0:3], r_star[:, 3:6])
    # γ_i = arccos(r_iᵀr_i*), computed as atan2(|r_i × r_i*|, r_iᵀr_i*): arccos loses half the digits near 0
    gamma = np.stack([np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))
                      for a, b in zip(r, rs)], axis=1).reshape(n, 2)
    forces = np.concatenate([v[:, V.U1:V.U1 + 1] * r[0], v[:, V.U2:V.U2 + 1] * r[1]], axis=1)
    z = zbar[:, : Z.size]
    return AttitudeSimulationResult(
        t=np.arange(n) * dt, z=z, u=forces, tensions=T,
        x=_transformed(k, P, z, x), status=status, method=method, dt=float(dt),
        wall_time=wall, zbar=zbar, thrust=v[:, [V.U1, V.U2]], omega_r=np.concatenate([v[:, V.omega_r1],
                                                                                    v[:, V.omega_r2]], axis=1),
        gamma=gamma, u_cl=u_cl, r_star=r_star)


def _check_workers(workers) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers must be a positive integer (or None: one per CPU); got {workers!r}")
    return int(workers)


def simulate_batch(ctrl, z0s, t_final: float = 10.0, dt: float = 0.01, method: str = "rk4", P=None,
                   workers: int | None = None, keep: str = "samples"):
    """Simulate many initial states (and parameter sets) of the fully actuated loop in the generated C.

    Parameters
    ----------
    ctrl : controller
        One that declares the ``"fully_actuated"`` C stepper (:class:`PaperController`), on the C
        backend; its gains and trajectory serve every run.  Any other controller (the attitude
        loop, a foreign one) raises :class:`ParameterError`: run :func:`simulate` per state.
    z0s : array_like (runs, 18)
        Initial states, each on the manifold and in Z̃ (checked, vectorised).
    P : array_like (runs, 8) or (8,), optional
        Parameters of each run (model and controller alike); ``ctrl``'s by default.
    workers : int, optional
        Threads, a positive integer (default: the number of CPUs).  The C stepper releases the
        GIL, so runs proceed in parallel.
    keep : {"samples", "summary"}
        ``"samples"`` keeps every sample of every run; ``"summary"`` keeps per-run summaries only
        (:class:`BatchSummary`: the final state and time, the smallest tensions, the largest forces,
        the status), so memory grows with the number of runs, not their length (each thread reuses
        one run's buffers).

    Returns
    -------
    BatchResult or BatchSummary
        Per-run statuses; a run that stops does not stop the others.  With ``keep="samples"`` the
        samples of all runs are held in memory (``runs × (n_steps + 1) × 26`` doubles) and a batch
        needing more than :data:`BATCH_MEMORY_LIMIT` bytes is refused up front with the size it needs.
    """
    from .params import param_array

    _check_step(dt, t_final, method)
    workers = _check_workers(workers)
    if keep not in ("samples", "summary"):
        raise ParameterError(f"keep must be 'samples' or 'summary'; got {keep!r}")
    spec = describe(ctrl)
    if spec.c_stepper != "fully_actuated":
        what = ("the attitude loop of AttitudeController is not batched" if spec.c_stepper == "attitude" else
                f"{type(ctrl).__name__} declares c_stepper = {spec.c_stepper!r}")
        raise ParameterError(f"simulate_batch runs the fully actuated C stepper only (PaperController); {what}: "
                             "call slc.simulate for each state")
    k = ctrl.kernels
    if k.lib is None:
        raise ParameterError("simulate_batch needs a controller on the C backend (load_kernels('c'))")
    z0s = as_real_array(z0s, "z0s", Z.size)
    if z0s.ndim != 2:
        raise ShapeError(f"z0s is expected to have shape (runs, 18); got {z0s.shape}")
    runs = z0s.shape[0]
    Ps = param_array(ctrl.P if P is None else P, "P")
    Ps = np.ascontiguousarray(np.broadcast_to(Ps, (runs, 8)) if Ps.ndim == 1 else Ps)
    if Ps.shape != (runs, 8):
        raise ShapeError(f"P is expected to have shape ({runs}, 8) or (8,); got {Ps.shape}")
    n_steps = _n_steps(t_final, dt)
    need = runs * (n_steps + 1) * (Z.size + 6 + 2) * 8 if keep == "samples" else runs * (Z.size + 8 + 8 + 8) * 8
    if need > BATCH_MEMORY_LIMIT:
        raise ParameterError(f"simulate_batch would hold {need / 2**30:.3g} GiB of samples ({runs} runs of "
                             f"{n_steps + 1} samples), more than BATCH_MEMORY_LIMIT = "
                             f"{BATCH_MEMORY_LIMIT / 2**30:g} GiB: split the batch or shorten the horizon")
    with np.errstate(all="ignore"):  # one vectorised check of every initial state
        found = state_violation_at(z0s, Ps)
    if found is not None:
        (r,), kind, detail = found
        raise DomainError(f"initial state of run {r}: {kind}: {detail}")

    start = time.perf_counter()
    jets = _half_step_jets(ctrl, n_steps, dt)
    if keep == "summary":
        return _batch_summary(k.lib, ctrl, np.ascontiguousarray(z0s), jets, Ps, n_steps, dt, method, workers, start)
    z = np.full((runs, n_steps + 1, Z.size), np.nan)
    u = np.full((runs, n_steps + 1, 6), np.nan)
    T = np.full((runs, n_steps + 1, 2), np.nan)
    z0s = np.ascontiguousarray(z0s)
    n_valid = np.zeros(runs, dtype=np.int64)
    statuses = [None] * runs

    def work(rows):
        for r in rows:
            n, code, stop = _clib.run_into(k.lib, z0s[r], jets, Ps[r], ctrl.G, n_steps, dt, method, z[r], u[r], T[r])
            n_valid[r] = n
            statuses[r] = _c_status(code, stop, T[r], Ps[r], dt, Z.size)
            z[r, n:] = np.nan
            u[r, n:] = np.nan
            T[r, n:] = np.nan

    _over_rows(runs, workers, work)
    return BatchResult(np.arange(n_steps + 1) * dt, z, u, T, n_valid, statuses, method, float(dt), Ps,
                       time.perf_counter() - start)


def _c_status(code: int, stop, T, P, dt: float, width: int, substeps: int = 0):
    """The Status of a C run from its outcome number, its stop record and its tensions (n, 2)."""
    code = _C_STATUS[code]
    step, between = int(stop.step), int(stop.substep)
    T_row = np.array(stop.tensions) if between else T[step] if code is StatusCode.SLACK_CABLE else None
    return loops.stop_status(code, step, int(stop.stage), int(stop.reason), np.array(stop.state[:width]), T_row, P,
                             dt, None, between, substeps)


def _over_rows(runs: int, workers: int, work) -> None:
    """``work(rows)`` on ``workers`` threads, each a stride of the runs (the C stepper releases the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    chunks = [range(i, runs, workers) for i in range(min(workers, runs))]
    with ThreadPoolExecutor(max_workers=max(1, len(chunks))) as pool:
        list(pool.map(work, chunks))


def _batch_summary(lib, ctrl, z0s, jets, Ps, n_steps, dt, method, workers, start) -> BatchSummary:
    """simulate_batch(keep="summary"): each thread reuses one run's buffers and keeps summaries."""
    runs = len(z0s)
    final_z = np.full((runs, Z.size), np.nan)
    min_T, peak_u = np.full((runs, 2), np.nan), np.full((runs, 2), np.nan)
    n_valid = np.zeros(runs, dtype=np.int64)
    statuses = [None] * runs

    def work(rows):
        z, u, T = np.empty((n_steps + 1, Z.size)), np.empty((n_steps + 1, U.size)), np.empty((n_steps + 1, 2))
        for r in rows:
            n, code, stop = _clib.run_into(lib, z0s[r], jets, Ps[r], ctrl.G, n_steps, dt, method, z, u, T)
            statuses[r] = _c_status(code, stop, T, Ps[r], dt, Z.size)
            n_valid[r] = n
            if n:
                final_z[r] = z[n - 1]
                min_T[r] = T[:n].min(axis=0)
                peak_u[r] = np.linalg.norm(u[:n].reshape(n, 2, 3), axis=2).max(axis=0)

    _over_rows(runs, workers, work)
    final_t = np.maximum(n_valid - 1, 0) * float(dt)
    return BatchSummary(final_t, final_z, n_valid, min_T, peak_u, statuses, method, float(dt), Ps,
                        time.perf_counter() - start)
