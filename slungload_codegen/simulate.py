"""Closed-loop simulation ż = Z(z, u_cl(t, z)) with projection onto the manifold (SPEC §9)."""

from __future__ import annotations

import ctypes
import enum
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from .arrays import as_real_array
from .errors import DomainError, NonFiniteError, ParameterError, ShapeError, SlungloadError
from .validate import check_state, state_ok, state_violation, state_violation_at

__all__ = ["simulate", "simulate_batch", "project", "SimulationResult", "BatchResult", "Status", "StatusCode"]

METHODS = ("rk4", "euler")
ENGINES = ("auto", "c", "python")
_C_METHOD = {"euler": 0, "rk4": 1}


class StatusCode(enum.Enum):
    """How a simulation ended."""

    COMPLETED = "completed"  #: reached t_final
    LEFT_DOMAIN = "left_domain"  #: the state left Z̃ (SPEC §4); u_cl is undefined there
    SLACK_CABLE = "slack_cable"  #: a tension became non-positive: the taut-cable model no longer holds
    NON_FINITE = "non_finite"  #: a state, input or tension became NaN or infinite
    ATTITUDE_UNDEFINED = "attitude_undefined"  #: SPEC §8's law is undefined: r_i·n_i <= 0 or |u_cl,i| = 0


# SLUNGLOAD_SIM_* of the generated C header, in order (5, SLUNGLOAD_SIM_BAD_ARGUMENT, is raised as an error)
_C_STATUS = (StatusCode.COMPLETED, StatusCode.LEFT_DOMAIN, StatusCode.SLACK_CABLE, StatusCode.NON_FINITE,
             StatusCode.ATTITUDE_UNDEFINED)
_C_BAD_ARGUMENT = 5
# SLUNGLOAD_* kernel statuses of the generated C header (the NumPy backend uses the same numbers)
_SINGULAR, _OFF_MANIFOLD, _OUTSIDE_DOMAIN, _NOT_FINITE, _ATTITUDE_UNDEFINED = 1, 2, 3, 4, 5


class _CStop(ctypes.Structure):
    """ctypes mirror of slungload_stop (generated/slungload_kernels.h)."""

    _fields_ = [("step", ctypes.c_long), ("stage", ctypes.c_int), ("reason", ctypes.c_int),
                ("state", ctypes.c_double * 24)]


@dataclass(frozen=True)
class Status:
    """``code`` says which condition ended the run, ``time`` when, ``message`` the details."""

    code: StatusCode
    time: float
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.code is StatusCode.COMPLETED

    def __str__(self):
        if self.ok:
            return f"completed at t = {self.time:g} s"
        return f"{self.code.value} at t = {self.time:g} s: {self.message}"


@dataclass
class SimulationResult:
    """Samples of a closed-loop run.  Every sample kept satisfies the model's assumptions.

    Attributes
    ----------
    t : (n,) sample times ``k·dt``
    z : (n, 18) states
    u : (n, 6) inputs ``u_cl(t_k, z_k)`` (attitude runs: the applied forces ``U_i r_i``)
    tensions : (n, 2) ``T(z_k, u_k)``
    x : (n, 16) transformed states ``g(z_k)``
    status : Status
    wall_time : float, seconds
    zbar, thrust, omega_r, gamma, u_cl, r_star :
        attitude runs only: augmented states, throttles U_i, angular velocities ω_ri,
        attitude errors γ_i = arccos(r_iᵀr_i*) [rad], the law u_cl they follow, and r_i*.
    """

    t: np.ndarray
    z: np.ndarray
    u: np.ndarray
    tensions: np.ndarray
    x: np.ndarray
    status: Status
    method: str
    dt: float
    wall_time: float = 0.0
    # runs against a perturbed plant only: (n,) True where a thrust limit was active
    saturated: np.ndarray | None = None
    # attitude runs (SPEC §8) only: (n, 24), (n, 2), (n, 6), (n, 2) radians, (n, 6), (n, 6)
    zbar: np.ndarray | None = None
    thrust: np.ndarray | None = None
    omega_r: np.ndarray | None = None
    gamma: np.ndarray | None = None
    u_cl: np.ndarray | None = None
    r_star: np.ndarray | None = None


def project(z: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Project onto the manifold (SPEC §9): keep p, v; ``p_i ← p + l_i r_i/|r_i|``;
    ``v_i ← v + (l_i/|r_i|) Π(n_i)(v_i − v)`` with ``r_i = p_i − p``."""
    z = np.array(z, dtype=float, copy=True)
    p, v = z[..., 0:3], z[..., 9:12]
    for i, li in ((1, P[..., 3]), (2, P[..., 4])):
        r = z[..., 3 * i : 3 * i + 3] - p
        dist = np.linalg.norm(r, axis=-1)[..., None]
        n = r / dist
        dv = z[..., 9 + 3 * i : 12 + 3 * i] - v
        dv = dv - n * np.sum(n * dv, axis=-1, keepdims=True)
        z[..., 3 * i : 3 * i + 3] = p + np.asarray(li)[..., None] * n
        z[..., 9 + 3 * i : 12 + 3 * i] = v + (np.asarray(li)[..., None] / dist) * dv
    return z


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


# The most memory one run's samples may take before simulate refuses it up front (bytes).
SIM_MEMORY_LIMIT = 4 * 2**30
# bytes per sample of a run: z, u, T, x (and zbar, v, u_cl, r*, gamma for attitude runs), plus two jet rows
_BYTES_PER_SAMPLE = (24 + 8 + 6 + 6 + 2 + 2 + 16 + 2 * 18) * 8


def _n_steps(t_final: float, dt: float) -> int:
    """``round(t_final/dt)``, refused up front when the run would not fit in :data:`SIM_MEMORY_LIMIT`."""
    with np.errstate(all="ignore"):
        n = t_final / dt
    if not math.isfinite(n) or (n + 1) * _BYTES_PER_SAMPLE > SIM_MEMORY_LIMIT:
        need = "an unbounded amount" if not math.isfinite(n) else f"{(n + 1) * _BYTES_PER_SAMPLE / 2**30:.3g} GiB"
        raise ParameterError(f"t_final = {t_final!r} s with dt = {dt!r} s is {n:.4g} steps; their samples would "
                             f"need {need} of memory, more than SIM_MEMORY_LIMIT = {SIM_MEMORY_LIMIT / 2**30:g} GiB: "
                             "use a larger dt or a shorter horizon")
    return int(round(n))


def simulate(ctrl, z0, t_final: float = 10.0, dt: float = 0.01, method: str = "rk4", engine: str = "auto",
             plant=None) -> SimulationResult:
    """Simulate the closed loop ``ż = Z(z, u_cl(t, z))`` of ``ctrl`` from ``z0``.

    Parameters
    ----------
    ctrl : PaperController
        The controller; its parameters are also the plant's.
    z0 : array_like (18,)
        Initial state, on the manifold and in Z̃ (checked).
    t_final, dt : float
        Horizon and step; samples are at ``t_k = k·dt``, ``k = 0 … round(t_final/dt)``.
    method : {"rk4", "euler"}
        ``"euler"`` is the companion files' scheme
        ``z_{k+1} = project(z_k + dt·Z(z_k, u_cl(t_k, z_k)))``; ``"rk4"`` is classical
        RK4 followed by the same projection.
    plant : Plant, optional
        The true plant where it differs from the controller's model (parameters, external
        forces, measurement noise, thrust limits); ``res.saturated`` then flags the samples
        where a thrust limit was active.  ``None`` or ``Plant()``: the model itself.
    engine : {"auto", "c", "python"}
        ``"c"`` runs every step in the generated C (``slungload_simulate``), with the
        trajectory jets precomputed at the half steps; ``"python"`` is the reference loop
        over the kernels.  ``"auto"`` (default) is ``"c"`` for a controller on the C backend.
        Both give the same samples to rounding (tested to 1e-12).

    Returns
    -------
    SimulationResult
        When the state leaves Z̃, a tension becomes non-positive or a value
        non-finite, the run stops there; ``res.status`` says which and when,
        and the valid samples before it are kept.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.PaperController(slc.Params(), backend="numpy")
    >>> res = slc.simulate(ctrl, slc.paper_initial_state(), t_final=0.05, dt=0.01)
    >>> res.t.shape, res.status.ok
    ((6,), True)

    With an :class:`~slungload_codegen.AttitudeController` the state is ``zbar = (z, r1, r2)`` (24)
    and the run follows SPEC §8: ``"euler"`` is ``z ← project(z + dt·Z(z, (U1 r1, U2 r2)))``,
    ``r_i ← normalise(r_i + dt·ω_ri × r_i)``; ``"rk4"`` is RK4 on ``zbar`` followed by the same
    projection and normalisation.  The result has, besides the fields above (``u`` being the
    applied forces ``U_i r_i``), ``zbar``, ``thrust`` (U1, U2), ``omega_r``, ``gamma``
    (``arccos(r_iᵀr_i*)``, radians) and ``u_cl``.
    """
    _check_step(dt, t_final, method)
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}; got {engine!r}")
    from .control import AttitudeController

    from .plant import Plant

    if plant is not None and not isinstance(plant, Plant):
        raise ParameterError(f"plant must be a slc.Plant; got {type(plant).__name__}")
    if isinstance(ctrl, AttitudeController):
        if plant is not None and not plant.is_nominal():
            raise ParameterError("plant perturbations are not supported with AttitudeController yet")
        return _simulate_attitude(ctrl, z0, t_final, dt, method, engine)
    P = ctrl.P
    if P.shape != (8,):
        raise ShapeError(f"simulate needs one parameter set P of shape (8,); got {P.shape}")
    z0 = as_real_array(z0, "z0", 18)
    if z0.shape != (18,):
        raise ShapeError(f"z0 must be one state of shape (18,); got {z0.shape} (simulate_batch runs many)")
    n_steps = _n_steps(t_final, dt)
    plant = plant if plant is not None and not plant.is_nominal() else None
    if plant is not None and plant.has_noise() and getattr(ctrl, "off_manifold", "refuse") != "project":
        raise ParameterError("Plant(noise_std=...) gives the controller measured states off the constraint manifold, "
                             "and this controller refuses those (off_manifold='refuse'): build it with "
                             "off_manifold='project' to let it project each measurement onto the manifold first")
    Pt = plant.true_params(P) if plant is not None else P  # the true plant's parameters
    try:
        check_state(z0, Pt)
    except DomainError as exc:
        raise DomainError(f"initial state: {exc}") from None

    k = ctrl.kernels
    jets = _half_step_jets(ctrl, n_steps, dt)  # refuses a trajectory that is not finite, before any step
    if _engine(k, engine) == "c":
        start = time.perf_counter()
        out, saturated = _run_c(k.lib, z0, jets, P, ctrl.G, plant, n_steps, dt, method)
        res = _result(k, Pt, dt, method, *out, wall=time.perf_counter() - start)
        if plant is not None:
            res.saturated = saturated[: len(res.t)].astype(bool)
        return res

    return _simulate_python(ctrl, z0, plant, Pt, n_steps, dt, method)



def _stop_status(code: StatusCode, step: int, stage: int, reason: int, state, T_row, P, dt: float) -> Status:
    """The Status of a run that stopped at sample ``step`` (``stage`` 0) or at RK4 stage ``stage`` (2..4)
    of the step from it, because of ``reason`` (a SLUNGLOAD_* kernel status) at ``state``.

    Both engines (C and Python) build their statuses here, from the same facts, so that they report the
    same code, time and message for every stop."""
    t = step * dt
    if code is StatusCode.COMPLETED:
        return Status(code, t)
    where = f"at RK4 stage {stage} of the step from t = {t:g} s: " if stage else ""
    state = np.asarray(state, dtype=float)
    if code is StatusCode.SLACK_CABLE:
        i = int(np.argmin(T_row))
        return Status(code, t, f"T{i + 1} = {T_row[i]:.6g} N <= 0: cable {i + 1} is slack")
    if code is StatusCode.ATTITUDE_UNDEFINED:
        return Status(code, t, where + "the attitude law is undefined: r_i.n_i <= 0 or |u_cl,i| = 0 (SPEC §8)")
    if code is StatusCode.NON_FINITE:
        if not np.isfinite(state).all():
            return Status(code, t, where + "the state is not finite")
        if reason == _NOT_FINITE:
            return Status(code, t, where + "the controller's output is not finite")
        return Status(code, t, where + "the input or the tensions are not finite")
    message = None
    if reason != _SINGULAR and np.isfinite(state).all():
        with np.errstate(all="ignore"):
            message = state_violation(state[:18], P, manifold=stage == 0)
    return Status(code, t, where + (message or "u_cl is undefined: B_R is rank-deficient or not finite"))


def _sample_reason(state, z, P) -> int | None:
    """Why a sample ends a run (a non-finite state, z off the manifold or outside Z̃) as a kernel status, or None."""
    if not np.isfinite(state).all():
        return _NOT_FINITE
    if not state_ok(z, P):
        return _OUTSIDE_DOMAIN
    return None


def _engine(kernels, engine: str) -> str:
    """Resolve ``engine="auto"``: the C stepper where the kernels are C."""
    if engine == "auto":
        return "c" if kernels.lib is not None else "python"
    if engine == "c" and kernels.lib is None:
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


def _check_c_call(code: int, what: str) -> None:
    if code == _C_BAD_ARGUMENT:  # the Python side checks every argument first: this is a bug
        raise SlungloadError(f"{what} refused its arguments (SLUNGLOAD_SIM_BAD_ARGUMENT)")


def _run_c(lib, z0, jets, P, G, plant, n_steps, dt, method):
    """One run of the generated C stepper (``plant`` None: the model itself, a NULL plant in C).

    Returns ((z, u, T, n_valid, code, stop), saturated)."""
    z = np.empty((n_steps + 1, 18))
    u = np.empty((n_steps + 1, 6))
    T = np.empty((n_steps + 1, 2))
    saturated = np.zeros(n_steps + 1, dtype=np.uint8)
    n_valid = ctypes.c_long(0)
    stop = _CStop()
    z0 = np.ascontiguousarray(z0, dtype=np.float64)
    c_plant, keep = plant.c_struct(P, n_steps, dt) if plant is not None else (None, None)
    code = lib.slungload_simulate_plant(n_steps, dt, _C_METHOD[method], z0.ctypes.data, jets.ctypes.data,
                                        jets.shape[-1], P.ctypes.data, G.ctypes.data,
                                        ctypes.byref(c_plant) if c_plant is not None else None, z.ctypes.data,
                                        u.ctypes.data, T.ctypes.data, saturated.ctypes.data, ctypes.byref(n_valid),
                                        ctypes.byref(stop))
    del keep
    _check_c_call(code, "slungload_simulate_plant")
    return (z, u, T, int(n_valid.value), _C_STATUS[code], stop), saturated


def _c_status(code: StatusCode, stop: _CStop, T, P, dt: float, width: int = 18) -> Status:
    """The Status of a C run from its stop record."""
    step = int(stop.step)
    T_row = T[step] if code is StatusCode.SLACK_CABLE else None
    return _stop_status(code, step, int(stop.stage), int(stop.reason), np.array(stop.state[:width]), T_row, P, dt)


def _kernel_reason(exc: Exception) -> int:
    """The SLUNGLOAD_* status behind an exception raised by a kernel's ``unchecked`` call."""
    return getattr(exc, "status", _OUTSIDE_DOMAIN)


def _outcome(reason: int) -> StatusCode:
    """How a run ends when a check or kernel fails with status ``reason`` (slungload_sim_outcome in C)."""
    if reason == _NOT_FINITE:
        return StatusCode.NON_FINITE
    if reason == _ATTITUDE_UNDEFINED:
        return StatusCode.ATTITUDE_UNDEFINED
    return StatusCode.LEFT_DOMAIN


def _rk4_stages(x, k1, dt: float, stage_rate):
    """The stage rates k2, k3, k4 of classical RK4 from ``x`` with ``k1`` its rate.

    ``stage_rate(c, xs)`` is the rate at the stage state ``xs`` at time offset ``c·dt``.  Returns
    ``((k2, k3, k4), None)``, or ``(None, (stage, exc, xs))`` when stage 2, 3 or 4 raised a DomainError."""
    prev, ks = k1, []
    for stage, c in enumerate((0.5, 0.5, 1.0), start=2):
        xs = x + (c * dt) * prev
        try:
            prev = stage_rate(c, xs)
        except DomainError as exc:
            return None, (stage, exc, xs)
        ks.append(prev)
    return tuple(ks), None


def _simulate_python(ctrl, z0, plant, Pt, n_steps, dt, method) -> SimulationResult:
    """The reference loop over the kernels (the C stepper's twin); ``plant`` None: the model itself."""
    k = ctrl.kernels
    if plant is None:
        F = noise = None
        limits = np.full(2, np.inf)
    else:
        F, noise, limits = plant.forces(n_steps, dt), plant.noise(n_steps), plant.limits()
    P = ctrl.P

    def law(t, z, step):
        if noise is not None:  # the measured state, projected onto the manifold (as the C stepper does)
            with np.errstate(all="ignore"):
                z = np.ascontiguousarray(project(z + noise[step], P))
        u = ctrl.unchecked(t, z)
        active = False
        for i in range(2):
            norm = float(np.linalg.norm(u[3 * i : 3 * i + 3]))
            if norm > limits[i]:
                u = u.copy() if not active else u
                u[3 * i : 3 * i + 3] *= limits[i] / norm
                active = True
        return u, active

    def field(z, u, j):
        if F is None:
            return k.vector_field.unchecked(z, u, Pt)
        return k.forced_vector_field.unchecked(z, u, F[j], Pt)

    ts, zs, us, Ts, sat = [], [], [], [], []
    status = Status(StatusCode.COMPLETED, n_steps * dt)
    z = np.ascontiguousarray(z0, dtype=np.float64).copy()
    start = time.perf_counter()
    for step in range(n_steps + 1):
        t = step * dt
        reason = _sample_reason(z, z, Pt)
        if reason is not None:
            status = _stop_status(_outcome(reason), step, 0, reason, z, None, Pt, dt)
            break
        try:
            u, active = law(t, z, step)
        except DomainError as exc:
            reason = _kernel_reason(exc)
            status = _stop_status(_outcome(reason), step, 0, reason, z, None, Pt, dt)
            break
        T = k.tensions.unchecked(z, u, Pt) if F is None else k.forced_tensions.unchecked(z, u, F[2 * step], Pt)
        if not (np.isfinite(u).all() and np.isfinite(T).all()):
            status = _stop_status(StatusCode.NON_FINITE, step, 0, _NOT_FINITE, z, None, Pt, dt)
            break
        if not (T > 0).all():
            status = _stop_status(StatusCode.SLACK_CABLE, step, 0, 0, z, T, Pt, dt)
            break
        ts.append(t), zs.append(z), us.append(u), Ts.append(T), sat.append(active)
        if step == n_steps:
            break
        j = 2 * step
        k1 = field(z, u, j)
        if method == "euler":
            z_next = z + dt * k1
        else:  # stage c·dt reads the jets and forces of half step j + 2c
            ks, failed = _rk4_stages(z, k1, dt, lambda c, zs: field(zs, law(t + c * dt, zs, step)[0], j + round(2 * c)))
            if failed is not None:
                stage, exc, zst = failed
                reason = _kernel_reason(exc)
                status = _stop_status(_outcome(reason), step, stage, reason, zst, None, Pt, dt)
                break
            k2, k3, k4 = ks
            z_next = z + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        with np.errstate(all="ignore"):
            z = np.ascontiguousarray(project(z_next, Pt))
    z_arr = np.array(zs).reshape(-1, 18)
    res = SimulationResult(t=np.array(ts), z=z_arr, u=np.array(us).reshape(-1, 6), tensions=np.array(Ts).reshape(-1, 2),
                           x=k.state_transform(z_arr, Pt) if len(zs) else np.zeros((0, 16)), status=status,
                           method=method, dt=float(dt), wall_time=time.perf_counter() - start)
    res.saturated = np.array(sat, dtype=bool) if plant is not None else None
    return res


def _result(k, P, dt, method, z, u, T, n, code, stop, wall) -> SimulationResult:
    status = _c_status(code, stop, T, P, dt)
    z_ok = z[:n]
    return SimulationResult(
        t=np.arange(n) * dt,
        z=z_ok,
        u=u[:n],
        tensions=T[:n],
        x=k.state_transform(z_ok, P) if n else np.zeros((0, 16)),
        status=status,
        method=method,
        dt=float(dt),
        wall_time=wall,
    )


@dataclass
class BatchResult:
    """Many runs of one controller: arrays with a leading run axis.

    Samples after a run stopped are NaN; ``n_valid[r]`` is the number of valid samples of run r
    and ``status[r]`` its :class:`Status`.
    """

    t: np.ndarray  # (n,)
    z: np.ndarray  # (runs, n, 18)
    u: np.ndarray  # (runs, n, 6)
    tensions: np.ndarray  # (runs, n, 2)
    n_valid: np.ndarray  # (runs,)
    status: list
    method: str
    dt: float
    wall_time: float = 0.0

    @property
    def codes(self) -> np.ndarray:
        """Status codes as an array of strings (``StatusCode.value``)."""
        return np.array([s.code.value for s in self.status])

    def run(self, r: int, kernels=None) -> SimulationResult:
        """Run ``r`` as a :class:`SimulationResult` (x computed with ``kernels`` if given)."""
        n = int(self.n_valid[r])
        z = self.z[r, :n]
        x = kernels.state_transform(z, self._P[r]) if kernels is not None and n else np.zeros((n, 16)) * np.nan
        return SimulationResult(self.t[:n], z, self.u[r, :n], self.tensions[r, :n], x, self.status[r],
                                self.method, self.dt)


# The most memory simulate_batch allocates for its samples before it refuses (bytes); see simulate_batch.
BATCH_MEMORY_LIMIT = 4 * 2**30


def _check_workers(workers) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers must be a positive integer (or None: one per CPU); got {workers!r}")
    return int(workers)


def simulate_batch(ctrl, z0s, t_final: float = 10.0, dt: float = 0.01, method: str = "rk4", P=None,
                   workers: int | None = None) -> BatchResult:
    """Simulate many initial states (and parameter sets) of the fully actuated loop in the generated C.

    Parameters
    ----------
    ctrl : PaperController
        On the C backend; its gains and trajectory serve every run.  The attitude loop
        (:class:`AttitudeController`) is not batched: it raises :class:`ParameterError`
        (run :func:`simulate` per state).
    z0s : array_like (runs, 18)
        Initial states, each on the manifold and in Z̃ (checked).
    P : array_like (runs, 8) or (8,), optional
        Parameters of each run (model and controller alike); ``ctrl``'s by default.
    workers : int, optional
        Threads, a positive integer (default: the number of CPUs).  The C stepper releases the
        GIL, so runs proceed in parallel.

    Returns
    -------
    BatchResult
        The samples of every run with per-run statuses; a run that stops does not stop the others.
        The samples of all runs are held in memory (``runs × (n_steps + 1) × 26`` doubles); a batch
        needing more than :data:`BATCH_MEMORY_LIMIT` bytes is refused up front with the size it needs.
    """
    from concurrent.futures import ThreadPoolExecutor

    from .control import AttitudeController
    from .params import param_array

    _check_step(dt, t_final, method)
    workers = _check_workers(workers)
    if isinstance(ctrl, AttitudeController):
        raise ParameterError("simulate_batch runs the fully actuated loop (PaperController) only; the attitude "
                             "loop of AttitudeController is not batched: call slc.simulate for each state")
    k = ctrl.kernels
    if k.lib is None:
        raise ParameterError("simulate_batch needs a controller on the C backend (load_kernels('c'))")
    z0s = as_real_array(z0s, "z0s", 18)
    if z0s.ndim != 2:
        raise ShapeError(f"z0s is expected to have shape (runs, 18); got {z0s.shape}")
    runs = z0s.shape[0]
    Ps = param_array(ctrl.P if P is None else P, "P")
    Ps = np.ascontiguousarray(np.broadcast_to(Ps, (runs, 8)) if Ps.ndim == 1 else Ps)
    if Ps.shape != (runs, 8):
        raise ShapeError(f"P is expected to have shape ({runs}, 8) or (8,); got {Ps.shape}")
    n_steps = _n_steps(t_final, dt)
    need = runs * (n_steps + 1) * (18 + 6 + 2) * 8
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
    z = np.full((runs, n_steps + 1, 18), np.nan)
    u = np.full((runs, n_steps + 1, 6), np.nan)
    T = np.full((runs, n_steps + 1, 2), np.nan)
    n_valid = np.zeros(runs, dtype=np.int64)
    codes = [StatusCode.COMPLETED] * runs
    stops = [None] * runs
    lib, G, mcode = k.lib, ctrl.G, _C_METHOD[method]

    def work(rows):
        nv = ctypes.c_long(0)
        for r in rows:
            stop = _CStop()
            code = lib.slungload_simulate(n_steps, dt, mcode, z0s[r].ctypes.data, jets.ctypes.data, jets.shape[-1],
                                          Ps[r].ctypes.data, G.ctypes.data, z[r].ctypes.data, u[r].ctypes.data,
                                          T[r].ctypes.data, ctypes.byref(nv), ctypes.byref(stop))
            _check_c_call(code, "slungload_simulate")
            n_valid[r] = nv.value
            codes[r] = _C_STATUS[code]
            stops[r] = stop

    chunks = [range(i, runs, workers) for i in range(min(workers, runs))]
    with ThreadPoolExecutor(max_workers=max(1, len(chunks))) as pool:
        list(pool.map(work, chunks))
    statuses = []
    for r in range(runs):
        n = int(n_valid[r])
        statuses.append(_c_status(codes[r], stops[r], T[r], Ps[r], dt))
        z[r, n:] = np.nan
        u[r, n:] = np.nan
        T[r, n:] = np.nan
    res = BatchResult(np.arange(n_steps + 1) * dt, z, u, T, n_valid, statuses, method, float(dt),
                      time.perf_counter() - start)
    res._P = Ps
    return res


def _normalise_r(zbar: np.ndarray) -> np.ndarray:
    out = zbar.copy()
    for j in (18, 21):
        out[j : j + 3] /= np.linalg.norm(out[j : j + 3])
    return out


def _simulate_attitude(ctrl, zbar0, t_final, dt, method, engine="auto") -> SimulationResult:
    """The attitude loop of SPEC §8/§9: the generated C stepper, or the Python loop over the kernels."""
    P = ctrl.P
    zbar0 = as_real_array(zbar0, "zbar0", 24)
    if zbar0.shape != (24,):
        raise ShapeError(f"zbar0 must be one augmented state of shape (24,); got {zbar0.shape}")
    try:
        check_state(zbar0[:18], P)
    except DomainError as exc:
        raise DomainError(f"initial state: {exc}") from None
    for i, j in ((1, 18), (2, 21)):
        norm = float(np.linalg.norm(zbar0[j : j + 3]))
        if abs(norm - 1) > 1e-9:
            raise DomainError(f"initial state: |r{i}| = {norm:.6g}, expected 1 (a unit thrust direction)")

    k = ctrl.kernels
    n_steps = _n_steps(t_final, dt)
    jets = _half_step_jets(ctrl, n_steps, dt)
    if _engine(k, engine) == "c":
        start = time.perf_counter()
        zbar, v, u_cl, r_star, T = (np.empty((n_steps + 1, w)) for w in (24, 8, 6, 6, 2))
        nv = ctypes.c_long(0)
        stop = _CStop()
        zb0 = np.ascontiguousarray(zbar0, dtype=np.float64)
        code = k.lib.slungload_simulate_attitude(
            n_steps, dt, _C_METHOD[method], zb0.ctypes.data, jets.ctypes.data, jets.shape[-1], P.ctypes.data,
            ctrl.G.ctypes.data, zbar.ctypes.data, v.ctypes.data, u_cl.ctypes.data, r_star.ctypes.data, T.ctypes.data,
            ctypes.byref(nv), ctypes.byref(stop))
        _check_c_call(code, "slungload_simulate_attitude")
        n = int(nv.value)
        status = _c_status(_C_STATUS[code], stop, T, P, dt, width=24)
        return _attitude_result(k, P, dt, method, zbar[:n], v[:n], u_cl[:n], r_star[:n], T[:n], status,
                                time.perf_counter() - start)
    field = k.attitude_vector_field.unchecked
    law = ctrl.unchecked
    rows = {name: [] for name in ("t", "zbar", "v", "u_cl", "r_star", "T")}
    status = Status(StatusCode.COMPLETED, n_steps * dt)
    zb = np.ascontiguousarray(zbar0, dtype=np.float64).copy()

    start = time.perf_counter()
    for step in range(n_steps + 1):
        t = step * dt
        reason = _sample_reason(zb, zb[:18], P)
        if reason is not None:
            status = _stop_status(_outcome(reason), step, 0, reason, zb, None, P, dt)
            break
        try:
            v, u_cl, r_star = law(t, zb)
        except DomainError as exc:  # AttitudeLawError among them: its status is _ATTITUDE_UNDEFINED
            reason = _kernel_reason(exc)
            status = _stop_status(_outcome(reason), step, 0, reason, zb, None, P, dt)
            break
        forces = np.concatenate([v[0] * zb[18:21], v[1] * zb[21:24]])
        T = k.tensions.unchecked(zb[:18], forces, P)
        if not np.isfinite(T).all():
            status = _stop_status(StatusCode.NON_FINITE, step, 0, _NOT_FINITE, zb, None, P, dt)
            break
        if not (T > 0).all():
            status = _stop_status(StatusCode.SLACK_CABLE, step, 0, 0, zb, T, P, dt)
            break
        for name, value in (("t", t), ("zbar", zb), ("v", v), ("u_cl", u_cl), ("r_star", r_star), ("T", T)):
            rows[name].append(value)
        if step == n_steps:
            break
        k1 = field(zb, v, P)
        if method == "euler":
            nxt = zb + dt * k1
        else:
            ks, failed = _rk4_stages(zb, k1, dt, lambda c, zs: field(zs, law(t + c * dt, zs)[0], P))
            if failed is not None:
                stage, exc, zst = failed
                reason = _kernel_reason(exc)
                status = _stop_status(_outcome(reason), step, stage, reason, zst, None, P, dt)
                break
            k2, k3, k4 = ks
            nxt = zb + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        with np.errstate(all="ignore"):
            zb = np.ascontiguousarray(np.concatenate([project(nxt[:18], P), _normalise_r(nxt)[18:]]))
    wall = time.perf_counter() - start
    n = len(rows["t"])
    shaped = {name: np.array(rows[name]).reshape(n, w) for name, w in
              (("zbar", 24), ("v", 8), ("u_cl", 6), ("r_star", 6), ("T", 2))}
    return _attitude_result(k, P, dt, method, shaped["zbar"], shaped["v"], shaped["u_cl"], shaped["r_star"],
                            shaped["T"], status, wall)


def _attitude_result(k, P, dt, method, zbar, v, u_cl, r_star, T, status, wall) -> SimulationResult:
    n = len(zbar)
    # γ_i = arccos(r_iᵀr_i*), computed as atan2(|r_i × r_i*|, r_iᵀr_i*): arccos loses half the digits near 0
    gamma = np.stack([np.arctan2(np.linalg.norm(np.cross(zbar[:, j : j + 3], r_star[:, m : m + 3]), axis=1),
                                 np.sum(zbar[:, j : j + 3] * r_star[:, m : m + 3], axis=1)) for j, m in ((18, 0), (21, 3))],
                     axis=1).reshape(n, 2)
    forces = np.concatenate([v[:, 0:1] * zbar[:, 18:21], v[:, 1:2] * zbar[:, 21:24]], axis=1)
    return SimulationResult(
        t=np.arange(n) * dt,
        z=zbar[:, :18],
        u=forces,
        tensions=T,
        x=k.state_transform(zbar[:, :18], P) if n else np.zeros((0, 16)),
        status=status,
        method=method,
        dt=float(dt),
        wall_time=wall,
        zbar=zbar,
        thrust=v[:, 0:2],
        omega_r=v[:, 2:8],
        gamma=gamma,
        u_cl=u_cl,
        r_star=r_star,
    )
