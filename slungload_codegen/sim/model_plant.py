"""Our own model as a plant of the loop (:class:`~.loop.PlantEngine`): ż = Z(z, u) with a
:class:`~.plant.Plant`'s perturbations (true parameters, external forces, measurement noise,
thrust limits), and the attitude loop's augmented model (SPEC §8), vehicles that push along r_i.

Both integrate with Euler or RK4 and project each step's end onto the manifold, as the C stepper
(``slungload_loop`` in ``runtime/c/stepper.c``) does: continuous feedback takes one step of dt per
sample with the controller at every RK4 stage; sampled-data control (``substeps`` m) holds the
sample's record over m steps of dt/m, each finished and its tensions checked.
"""

from __future__ import annotations

import numpy as np

from ..errors import DomainError
from ..kernels.validate import project
from ..layout import STATUS, ZBAR, F, U, V, Z
from .plant import limit_forces
from .results import attitude_result, force_result, transformed
from .sensors import SensorBuffer
from .status import StatusCode, outcome, stop_status

__all__ = ["ModelPlant", "AttitudeModelPlant"]

_OK, _OUTSIDE_DOMAIN, _NOT_FINITE = STATUS["OK"], STATUS["OUTSIDE_DOMAIN"], STATUS["NOT_FINITE"]


def reason_of(exc: Exception) -> int:
    """The SLUNGLOAD_* status behind an exception raised by a controller (a kernel's ``status``)."""
    return getattr(exc, "status", _OUTSIDE_DOMAIN)


def detail_of(exc: Exception) -> str | None:
    """A foreign controller's DomainError (no kernel status) says itself why."""
    return None if hasattr(exc, "status") else str(exc)


class _Integrated:
    """What the two model plants share: the state, the held record, the steps and their stops.

    Subclasses give ``width``, ``field(z, record, j)`` (the rate with half-step row j of the
    forces), ``tensions(z, record, j)``, ``finish(z_next)`` (back onto the manifold) and
    ``limited(record)`` (the record the plant applies)."""

    def __init__(self, kernels, P_words, z0, dt: float, method: str, substeps: int):
        self.kernels, self.P_words = kernels, P_words
        self.dt, self.method, self.substeps = dt, method, substeps
        self.m = max(1, substeps)
        self.h = dt / self.m
        self.z = np.ascontiguousarray(z0, dtype=np.float64).copy()
        self.record = self.T = None
        self.sensor = None  # a SensorBuffer where the plant's sensor has a rate or a latency

    def stop(self, code, k, stage, reason, state, T=None, detail=None, substep=0):
        return stop_status(code, k, stage, reason, state, T, self.P_words, self.dt, detail, substep, self.substeps)

    def check(self, k):
        z = self.z
        if not np.isfinite(z).all():
            return self.stop(outcome(_NOT_FINITE), k, 0, _NOT_FINITE, z)
        if not self.kernels.state_ok(z[: Z.size] if len(z) != Z.size else z, self.P_words):
            return self.stop(outcome(_OUTSIDE_DOMAIN), k, 0, _OUTSIDE_DOMAIN, z)
        return None

    def measure(self, k):
        return self.sense(self.z, k), None

    def refused(self, k, z_view, exc):
        reason = reason_of(exc)
        return self.stop(outcome(reason), k, 0, reason, self.z, detail=detail_of(exc))

    def hold(self, k, record):
        record = self.limited(record)
        T = self.tensions(self.z, record, 2 * k * self.m)
        if not (np.isfinite(record[0]).all() and np.isfinite(T).all()):  # the output and the tensions
            return self.stop(StatusCode.NON_FINITE, k, 0, _NOT_FINITE, self.z)
        if not (T > 0).all():
            return self.stop(StatusCode.SLACK_CABLE, k, 0, _OK, self.z, T)
        self.record, self.T = record, T
        return None

    def _step(self, z, k1, h, stage, j):
        """One Euler or RK4 step of h from z (rate k1), the record of stage offset c from
        ``stage(c, zs)``; the forces row of stage c is ``j + 2c``.  ``(z_next, None)`` or
        ``(None, (stage, exc, zs))``."""
        if self.method == "euler":
            return z + h * k1, None
        prev, ks = k1, []
        for s, c in enumerate((0.5, 0.5, 1.0), start=2):
            zs = z + (c * h) * prev
            try:
                prev = self.field(zs, stage(c, zs), j + round(2 * c))
            except DomainError as exc:
                return None, (s, exc, zs)
            ks.append(prev)
        k2, k3, k4 = ks
        return z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4), None

    def advance(self, k, stage):
        z, record, m = self.z, self.record, self.m
        j = 2 * k * m
        k1 = self.field(z, record, j)
        if stage is not None:  # continuous feedback: one step of dt, the controller at every stage
            z_next, failed = self._step(z, k1, self.dt, lambda c, zs: self.limited(stage(c, zs)), j)
            if failed is not None:
                s, exc, zs = failed
                reason = reason_of(exc)
                return self.stop(outcome(reason), k, s, reason, zs, detail=detail_of(exc))
            with np.errstate(all="ignore"):
                self.z = np.ascontiguousarray(self.finish(z_next))
            return None
        zc = z
        for sub in range(m):  # sampled-data control: the record held over m steps of dt/m
            j = 2 * (k * m + sub)
            if sub:
                k1 = self.field(zc, record, j)
            z_next, _ = self._step(zc, k1, self.h, lambda c, zs: record, j)
            with np.errstate(all="ignore"):
                zc = np.ascontiguousarray(self.finish(z_next))
            if self.sensor is not None:
                self.sensor.push(zc)
            if sub == m - 1:
                break
            Tc = self.tensions(zc, record, j + 2)
            if not (np.isfinite(zc).all() and np.isfinite(Tc).all() and (Tc > 0).all()):
                finite = bool(np.isfinite(zc).all() and np.isfinite(Tc).all())
                return self.stop(StatusCode.SLACK_CABLE if finite else StatusCode.NON_FINITE, k, 0,
                                 _OK if finite else _NOT_FINITE, zc, Tc, substep=sub + 1)
        self.z = zc
        return None


class ModelPlant(_Integrated):
    """The fully actuated model ż = Z(z, u) (or the perturbed plant's) under a force controller.

    ``P`` the controller's model, ``Pt`` the plant's parameters, ``plant`` a
    :class:`~.plant.Plant` or None.  A noisy measurement is projected onto the controller's
    manifold (``project(z + noise, P)``; a controller that refuses such states is refused up
    front); a sample keeps ``(z, u, T, limited)``."""

    def __init__(self, kernels, P, Pt, plant, z0, n_steps: int, dt: float, method: str, substeps: int = 0):
        super().__init__(kernels, Pt, z0, dt, method, substeps)
        self.P, self.Pt, self.perturbed = P, Pt, plant is not None
        self.drag = self.wind = None
        if plant is None:
            self.F = self.noise = None
            self.limits = np.full(2, np.inf)
        else:  # sampled-data control: the forces at the plant's substeps
            self.F = plant.forces(n_steps * self.m, dt / self.m)
            self.noise, self.limits = plant.noise(n_steps), plant.limits()
            self.drag, self.wind = plant.drag_model(), plant.wind(n_steps * self.m, dt / self.m)
            if SensorBuffer.wanted(plant):
                self.sensor = SensorBuffer(z0, self.h, None if plant.sensor_rate is None else 1.0 / plant.sensor_rate,
                                           plant.sensor_latency)
        if self.drag is not None and self.F is None:
            self.F = np.zeros((2 * n_steps * self.m + 1, F.size))

    def measure(self, k):
        z = self.z if self.sensor is None else self.sensor.read(k * self.m)
        return self.sense(z, k), None

    def sense(self, z, k):
        if self.noise is None:
            return z
        with np.errstate(all="ignore"):  # the measured state, projected onto the model's manifold
            return np.ascontiguousarray(project(z + self.noise[k], self.P))

    def external(self, z, j):
        """The external forces (F, F1, F2) on the bodies at state z, half-step row j: the plant's
        forces and, where the air acts, the drag in its wind."""
        if self.drag is None:
            return self.F[j]
        return self.F[j] + self.drag.forces(z, self.wind[j])

    def limited(self, record):
        return limit_forces(record[0], self.limits)

    def field(self, z, record, j):
        if self.F is None:
            return self.kernels.vector_field.unchecked(z, record[0], self.Pt)
        return self.kernels.forced_vector_field.unchecked(z, record[0], self.external(z, j), self.Pt)

    def tensions(self, z, record, j):
        if self.F is None:
            return self.kernels.tensions.unchecked(z, record[0], self.Pt)
        return self.kernels.forced_tensions.unchecked(z, record[0], self.external(z, j), self.Pt)

    def finish(self, z_next):
        return project(z_next, self.Pt)

    def sample(self):
        return self.z, self.record[0], self.T, self.record[1]

    def result(self, samples, wall: float, control_rate):
        """The run's result: the samples, ``x = g(z)`` with the plant's parameters, the stop."""
        z = samples.column(0, Z.size)
        saturated = np.array([r[3] for r in samples.rows], dtype=bool) if self.perturbed else None
        return force_result(z, samples.column(1, U.size), samples.column(2, 2), transformed(self.kernels, self.Pt, z),
                            samples.status, method=self.method, dt=self.dt, wall_time=wall, saturated=saturated,
                            control_rate=control_rate, substeps=self.substeps)


def _normalise_r(zbar: np.ndarray) -> np.ndarray:
    out = zbar.copy()
    for block in (ZBAR.r1, ZBAR.r2):
        out[block] /= np.linalg.norm(out[block])
    return out


class AttitudeModelPlant(_Integrated):
    """Vehicles that push along r_i (SPEC §8): ż̄ = (Z(z, (U1 r1, U2 r2)), ω_r1 × r1, ω_r2 × r2).

    A sample keeps ``(zbar, v, u_cl, r_star, T)`` (NaN u_cl and r_star for a law without them)."""

    def __init__(self, kernels, P, z0, dt: float, method: str, substeps: int = 0):
        super().__init__(kernels, P, z0, dt, method, substeps)
        self.P = P

    def sense(self, z, k):
        return z

    def limited(self, record):
        return record

    def field(self, z, record, j):
        return self.kernels.attitude_vector_field.unchecked(z, record[0], self.P)

    def tensions(self, z, record, j):
        v = record[0]
        forces = np.concatenate([v[V.U1] * z[ZBAR.r1], v[V.U2] * z[ZBAR.r2]])
        return self.kernels.tensions.unchecked(z[: Z.size], forces, self.P)

    def finish(self, z_next):
        return np.concatenate([project(z_next[: Z.size], self.P), _normalise_r(z_next)[Z.size:]])

    def sample(self):
        v, u_cl, r_star = self.record
        return self.z, v, u_cl, r_star, self.T

    def result(self, samples, wall: float, control_rate):
        """The run's result: the samples, ``x = g(z)`` of their first 18 entries, the stop."""
        zbar = samples.column(0, ZBAR.size)
        return attitude_result(zbar, samples.column(1, V.size), samples.column(2, U.size), samples.column(3, 6),
                               samples.column(4, 2), transformed(self.kernels, self.P, zbar[:, : Z.size]),
                               samples.status, method=self.method, dt=self.dt, wall_time=wall,
                               control_rate=control_rate, substeps=self.substeps)

