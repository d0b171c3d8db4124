"""The Python closed loop: the twin of the C stepper loop (runtime/c/stepper.c), over the kernels.

One loop (:func:`run`) integrates any controller: a :class:`Loop` says how to check a sample, get
the controller's record, the plant's rate and the tensions, and how to put a step's end back on the
manifold, exactly as ``slungload_loop`` does in C.  :func:`force_loop` and :func:`attitude_loop`
build the two loops (the fully actuated model on a perturbable plant; vehicles that push along
``r_i``, SPEC §8) for any controller with the interface of :mod:`slungload_codegen.control`.
Both engines report a stop through :func:`stop_status`, so that they give the same code, time and
message.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .control import describe
from .errors import DomainError, DTypeError, ShapeError
from .layout import STATUS, U, V, Z, ZBAR
from .results import Status, StatusCode
from .validate import project, state_violation

__all__ = ["Loop", "run", "force_loop", "attitude_loop", "stop_status", "outcome", "limit_forces"]

_OK, _SINGULAR, _OUTSIDE_DOMAIN = STATUS["OK"], STATUS["SINGULAR"], STATUS["OUTSIDE_DOMAIN"]
_NOT_FINITE, _ATTITUDE_UNDEFINED = STATUS["NOT_FINITE"], STATUS["ATTITUDE_UNDEFINED"]


def outcome(reason: int) -> StatusCode:
    """How a run ends when a check or kernel fails with status ``reason`` (slungload_sim_outcome in C)."""
    if reason == _NOT_FINITE:
        return StatusCode.NON_FINITE
    if reason == _ATTITUDE_UNDEFINED:
        return StatusCode.ATTITUDE_UNDEFINED
    return StatusCode.LEFT_DOMAIN


def _slack(T_row) -> str:
    i = int(np.argmin(T_row))
    return f"T{i + 1} = {T_row[i]:.6g} N <= 0: cable {i + 1} is slack"


def stop_status(code: StatusCode, step: int, stage: int, reason: int, state, T_row, P, dt: float,
                detail: str | None = None, substep: int = 0, substeps: int = 0) -> Status:
    """The Status of a run that stopped at sample ``step`` (``stage`` 0) or at RK4 stage ``stage`` (2..4)
    of the step from it, because of ``reason`` (a SLUNGLOAD_* kernel status) at ``state``.

    Both engines (C and Python) build their statuses here, from the same facts, so that they report the
    same code, time and message for every stop.  ``detail`` is a foreign controller's own reason
    (its DomainError's message), used where the state itself breaks no condition.  Sampled-data
    runs (``substeps`` m) that fail between samples, after plant substep ``substep`` j, stop at
    ``t_step + j dt/m``, a state of the plant."""
    t = step * dt
    if substep:
        t_sub = t + substep * (dt / substeps)
        where = f"between samples, after plant substep {substep} of {substeps} from t = {t:g} s: "
        if code is StatusCode.SLACK_CABLE:
            return Status(code, t_sub, where + _slack(T_row))
        return Status(code, t_sub, where + "the state or the tensions are not finite")
    if code is StatusCode.COMPLETED:
        return Status(code, t)
    where = f"at RK4 stage {stage} of the step from t = {t:g} s: " if stage else ""
    state = np.asarray(state, dtype=float)
    if code is StatusCode.SLACK_CABLE:
        return Status(code, t, _slack(T_row))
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
            message = state_violation(state[: Z.size], P, manifold=stage == 0)
    return Status(code, t, where + (message or detail or "u_cl is undefined: B_R is rank-deficient or not finite"))


@dataclass
class Loop:
    """What :func:`run` needs from a controller and its plant (``slungload_loop`` in C).

    ``check(z)`` is None or the SLUNGLOAD_* status that ends the run at a sample; ``control(t, z,
    step, row)`` the controller's record at time t (jets row ``row`` of the half steps) (its output first), raising :class:`DomainError` (with a
    ``status``) where it is undefined; ``field(z, record, j)`` the plant's rate with half-step row
    ``j`` of the forces; ``tensions(z, record, j)``; ``finish(z_next)`` the state after a step.
    """

    width: int
    P: np.ndarray  # the plant's parameters: stop messages are worded with them
    check: Callable
    control: Callable
    field: Callable
    tensions: Callable
    finish: Callable


def _reason(exc: Exception) -> int:
    """The SLUNGLOAD_* status behind an exception raised by a controller (a kernel's ``status``)."""
    return getattr(exc, "status", _OUTSIDE_DOMAIN)


def _detail(exc: Exception) -> str | None:
    """A foreign controller's DomainError (no kernel status) says itself why."""
    return None if hasattr(exc, "status") else str(exc)


def _step(loop, z, k1, h, method, control, j):
    """One Euler or RK4 step of h from z (rate k1): ``control(c, zs)`` gives the record at stage time
    offset c·h (continuous feedback) or the held one (sampled-data control); the forces row of stage c
    is ``j + 2c``.  Returns ``(z_next, None)`` or ``(None, (stage, exc, zs))``."""
    if method == "euler":
        return z + h * k1, None
    prev, ks = k1, []
    for stage, c in enumerate((0.5, 0.5, 1.0), start=2):
        zs = z + (c * h) * prev
        try:
            prev = loop.field(zs, control(c, zs), j + round(2 * c))
        except DomainError as exc:
            return None, (stage, exc, zs)
        ks.append(prev)
    k2, k3, k4 = ks
    return z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4), None


def run(loop: Loop, z0: np.ndarray, n_steps: int, dt: float, method: str, substeps: int = 0):
    """Integrate ``loop`` from ``z0``: samples k = 0..n_steps, each checked, controlled and kept, then
    the step to the next sample: one Euler or RK4 step (the controller evaluated at every stage) and
    ``loop.finish`` (continuous feedback, ``substeps`` 0); or, sampled-data control (``substeps`` m),
    the sample's record held over m plant steps of dt/m, each finished and its tensions checked.

    Returns ``(states, records, tensions, status)`` of the valid samples."""
    states, records, tensions = [], [], []
    status = Status(StatusCode.COMPLETED, n_steps * dt)
    z = np.ascontiguousarray(z0, dtype=np.float64).copy()

    m = max(1, substeps)
    h = dt / m

    def stop(code, step, stage, reason, state, T=None, detail=None, substep=0):
        return stop_status(code, step, stage, reason, state, T, loop.P, dt, detail, substep, substeps)

    for step in range(n_steps + 1):
        t = step * dt
        reason = loop.check(z)
        if reason is not None:
            status = stop(outcome(reason), step, 0, reason, z)
            break
        try:
            record = loop.control(t, z, step, 2 * step)
        except DomainError as exc:
            reason = _reason(exc)
            status = stop(outcome(reason), step, 0, reason, z, detail=_detail(exc))
            break
        T = loop.tensions(z, record, 2 * step * m)
        if not (np.isfinite(record[0]).all() and np.isfinite(T).all()):  # the output and the tensions
            status = stop(StatusCode.NON_FINITE, step, 0, _NOT_FINITE, z)
            break
        if not (T > 0).all():
            status = stop(StatusCode.SLACK_CABLE, step, 0, _OK, z, T)
            break
        states.append(z), records.append(record), tensions.append(T)
        if step == n_steps:
            break
        j = 2 * step * m
        k1 = loop.field(z, record, j)
        if not substeps:
            z_next, failed = _step(loop, z, k1, dt, method,
                                   lambda c, zs: loop.control(t + c * dt, zs, step, 2 * step + round(2 * c)), j)
            if failed is not None:
                stage, exc, zs = failed
                reason = _reason(exc)
                status = stop(outcome(reason), step, stage, reason, zs, detail=_detail(exc))
                break
            with np.errstate(all="ignore"):
                z = np.ascontiguousarray(loop.finish(z_next))
            continue
        zc = z
        for sub in range(m):
            j = 2 * (step * m + sub)
            if sub:
                k1 = loop.field(zc, record, j)
            z_next, _ = _step(loop, zc, k1, h, method, lambda c, zs: record, j)
            with np.errstate(all="ignore"):
                zc = np.ascontiguousarray(loop.finish(z_next))
            if sub == m - 1:
                break
            Tc = loop.tensions(zc, record, j + 2)
            if not (np.isfinite(zc).all() and np.isfinite(Tc).all() and (Tc > 0).all()):
                finite = bool(np.isfinite(zc).all() and np.isfinite(Tc).all())
                status = stop(StatusCode.SLACK_CABLE if finite else StatusCode.NON_FINITE, step, 0,
                              _OK if finite else _NOT_FINITE, zc, Tc, substep=sub + 1)
                break
        if status.code is not StatusCode.COMPLETED:
            break
        z = zc
    return states, records, tensions, status


def _sample_check(kernels, P, width):
    """A sample ends the run when it is not finite, off the manifold or outside Z̃."""
    def check(z):
        if not np.isfinite(z).all():
            return _NOT_FINITE
        if not kernels.state_ok(z[: Z.size] if width != Z.size else z, P):
            return _OUTSIDE_DOMAIN
        return None

    return check


def _output(ctrl, width: int, jets=None):
    """``law(t, z, row)`` of a controller: the paper's laws on the precomputed jets row (the rows the C
    stepper reads), else its unchecked fast path if it has one, else its call, checked.

    A foreign controller gets a copy of the loop's state (writing into its argument cannot change
    the simulated trajectory), and what it returns is checked and copied (a controller that keeps
    rewriting one buffer does not rewrite the samples already kept)."""
    if jets is not None and hasattr(ctrl, "unchecked_jets"):
        return lambda t, z, row: ctrl.unchecked_jets(jets[row], z)
    if hasattr(ctrl, "unchecked"):
        return lambda t, z, row: ctrl.unchecked(t, z)

    def law(t, z, row):
        return controller_output(ctrl(t, z.copy()), ctrl, t, width)

    return law


def controller_output(out, ctrl, t: float, width: int) -> np.ndarray:
    """A foreign controller's output at time ``t`` as a fresh float64 array of shape (width,):
    :class:`DTypeError` for anything but real numbers (a string, a dict, complex numbers: the
    imaginary part is never dropped), :class:`ShapeError` for another shape.  Non-finite values
    pass: the loop ends the run on them with status ``non_finite``."""
    what = f"the controller {ctrl!r} returned"
    try:
        arr = np.array(out, copy=True)
    except (ValueError, TypeError) as exc:
        raise ShapeError(f"{what} an array that is not rectangular at t = {t:g} s ({exc})") from None
    if arr.dtype.kind == "O" and arr.ndim and all(isinstance(v, (int, float, np.integer, np.floating))
                                                  and not isinstance(v, (bool, np.bool_)) for v in arr.flat):
        arr = arr.astype(np.float64)
    if arr.dtype.kind not in "fiu":
        raise DTypeError(f"{what} {type(out).__name__} of dtype {arr.dtype} at t = {t:g} s; its output "
                         f"{describe(ctrl).output!r} must be ({width},) real numbers")
    if arr.shape != (width,):
        raise ShapeError(f"{what} shape {arr.shape} at t = {t:g} s; its output "
                         f"{describe(ctrl).output!r} has shape ({width},)")
    return np.ascontiguousarray(arr, dtype=np.float64)


def limit_forces(u: np.ndarray, limits) -> tuple[np.ndarray, bool]:
    """``(u, active)``: each vehicle's force u_i scaled down to its thrust limit (direction kept),
    a copy where any was (``active``), ``u`` itself otherwise."""
    active = False
    for i, block in enumerate((U.u1, U.u2)):
        norm = float(np.linalg.norm(u[block]))
        if norm > limits[i]:
            u = u.copy() if not active else u
            u[block] *= limits[i] / norm
            active = True
    return u, active


def force_loop(ctrl, kernels, P, Pt, plant, n_steps: int, dt: float, substeps: int = 0, jets=None) -> Loop:
    """The fully actuated model ż = Z(z, u) (or the perturbed plant's) under ``ctrl``'s forces u.

    ``P`` the controller's model, ``Pt`` the plant's parameters, ``plant`` a Plant or None; the
    record is ``(u, limited)``."""
    if plant is None:
        F = noise = None
        limits = np.full(2, np.inf)
    else:
        m = max(1, substeps)  # sampled-data control: the forces at the plant's substeps
        F, noise, limits = plant.forces(n_steps * m, dt / m), plant.noise(n_steps), plant.limits()
    output = _output(ctrl, U.size, jets)

    def control(t, z, step, row):
        if noise is not None:  # the measured state, projected onto the manifold (as the C stepper does)
            with np.errstate(all="ignore"):
                z = np.ascontiguousarray(project(z + noise[step], P))
        return limit_forces(output(t, z, row), limits)

    def field(z, record, j):
        if F is None:
            return kernels.vector_field.unchecked(z, record[0], Pt)
        return kernels.forced_vector_field.unchecked(z, record[0], F[j], Pt)

    def tensions(z, record, j):
        if F is None:
            return kernels.tensions.unchecked(z, record[0], Pt)
        return kernels.forced_tensions.unchecked(z, record[0], F[j], Pt)

    return Loop(Z.size, Pt, _sample_check(kernels, Pt, Z.size), control, field, tensions, lambda zn: project(zn, Pt))


def _normalise_r(zbar: np.ndarray) -> np.ndarray:
    out = zbar.copy()
    for block in (ZBAR.r1, ZBAR.r2):
        out[block] /= np.linalg.norm(out[block])
    return out


def attitude_loop(ctrl, kernels, P, jets=None) -> Loop:
    """Vehicles that push along r_i (SPEC §8): ż̄ = (Z(z, (U1 r1, U2 r2)), ω_r1 × r1, ω_r2 × r2).

    The record is ``(v, u_cl, r_star)``; a controller without the paper's ``unchecked`` (a foreign
    one) records NaN for u_cl and r_star, which it does not have."""
    if hasattr(ctrl, "unchecked"):
        output = _output(ctrl, V.size, jets)
        control = lambda t, z, step, row: output(t, z, row)  # noqa: E731
    else:
        output = _output(ctrl, V.size)
        unknown = np.full(U.size, np.nan)

        def control(t, z, step, row):
            return output(t, z, row), unknown, unknown

    def field(z, record, j):
        return kernels.attitude_vector_field.unchecked(z, record[0], P)

    def tensions(z, record, j):
        v = record[0]
        forces = np.concatenate([v[V.U1] * z[ZBAR.r1], v[V.U2] * z[ZBAR.r2]])
        return kernels.tensions.unchecked(z[: Z.size], forces, P)

    def finish(z_next):
        return np.concatenate([project(z_next[: Z.size], P), _normalise_r(z_next)[Z.size :]])

    return Loop(ZBAR.size, P, _sample_check(kernels, P, ZBAR.size), control, field, tensions, finish)
