"""Hybrid cables on our model: each cable taut or slack, events located inside the plant steps,
an impulse at each re-tightening (SPEC §11; ``Plant(cables="hybrid")``).

:class:`HybridModelPlant` is a plant of the loop (:class:`~.loop.PlantEngine`), the Python twin of
``slungload_simulate_hybrid`` (``runtime/c/hybrid.c``); the two agree to 1e-12.  One plant step of h
from z in the cable mode σ (σ_i = 1 taut, 0 slack), under the held input:

1. **Mode at the step's start.**  The tensions of σ (``hybrid_tensions``); while a taut cable's is
   negative, the most negative goes slack.  A plant step holds the external forces of its middle
   (forces row j + 1) throughout: exact for forces that switch at step boundaries (a gust), second
   order in time for smooth ones.
2. **A step, then its events.**  A step of what remains of h (Euler or RK4 with
   ``hybrid_vector_field``); at its end, the event functions: −T_i for a taut cable (it goes slack
   where its tension crosses zero) and |p_i − p|/l_i − (1 + EVENT_TOL) for a slack one (it snaps taut
   where it reaches its length).  If none is positive the step is done.
3. **Location.**  Else each positive one's root in the step is found by the Illinois method on
   s ↦ q(step(z, s)) (to ``LOCATE_TOL`` relative to h, or ``LOCATE_ITERATIONS`` iterations), the
   state is advanced to the earliest root (on its far side), and that event is applied:
   a taut cable goes slack; a slack one is put at its length and takes the impulse of
   ``cable_impulse`` (the rule below).  Then the mode is chosen again (1.) and 2. goes on with
   the rest of the step.
4. **Finish.**  The taut cables are projected onto the manifold (SPEC §9's projection, cable by cable).

**The re-tightening rule.**  Cable i reaching l_i with closing speed s = n_iᵀ(v_i − v) > 0:

* s >= ``stick_speed``: the impulse along the cables of σ ∪ {i} that takes cable i to −e s (e the
  restitution) and keeps a taut cable j at 0; if that needs cable j to push (J_j < 0), cable j goes
  slack and cable i's impulse is taken alone.  With e = 0 cable i is taut after, with e > 0 it
  separates (slack again, a new interval).
* s < ``stick_speed`` (or after ``STICK_AFTER`` events in one plant step): plastic, e = 0, cable i
  and a taut cable j held taut together (rule ``"stick"``), the contact closed as Moreau's
  time-stepping does (and MuJoCo's solver): over the plant step h each held cable transmits
  ``J + T h``, its impact's impulse and its tension's in the both-taut mode, and that is what is logged
  as its impulse; if it would be compressive for cable j, j goes slack and cable i's is taken alone.
  This is what ends accumulating impacts: each bounce of a cable against the other's slackening is
  slower than the last, and once under the stick speed both are taut.  (Releasing j wherever the
  instant's J_j alone is negative makes the bounces a Zeno series: the README gust then stops after 64
  events in one plant step.)

More than ``MAX_EVENTS`` events in one plant step stop the run (``slack_cable``, with a message).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DomainError
from ..kernels.validate import project, state_violation
from ..layout import CABLE_EVENTS, HYBRID, STATUS, U, Z
from ..layout import P as P_
from .model_plant import ModelPlant
from .results import force_result, transformed
from .slack import from_events
from .status import StatusCode, outcome, stop_status

__all__ = ["HybridModelPlant", "c_hybrid_status"]

# the numbers of the location and of the rule (derive/layout.py, shared with runtime/c/hybrid.c)
EVENT_TOL, LOCATE_TOL = HYBRID["EVENT_TOL"], HYBRID["LOCATE_TOL"]
LOCATE_ITERATIONS, STICK_AFTER, MAX_EVENTS = HYBRID["LOCATE_ITERATIONS"], HYBRID["STICK_AFTER"], HYBRID["MAX_EVENTS"]
_SLACK, _TAUT, _STICK = CABLE_EVENTS["EVENT_SLACK"], CABLE_EVENTS["EVENT_TAUT"], CABLE_EVENTS["EVENT_STICK"]

_OK, _OUTSIDE_DOMAIN, _NOT_FINITE = STATUS["OK"], STATUS["OUTSIDE_DOMAIN"], STATUS["NOT_FINITE"]
_ZERO_F = np.zeros(9)


class HybridModelPlant(ModelPlant):
    """Our model with slack-capable cables (see the module docstring), under a force controller that
    is sampled (``substeps`` >= 1).  ``refuses``: the controller's off-manifold policy is "refuse"
    (a measurement with a slack cable then stops the run, as on MuJoCo).  A sample keeps
    ``(z, u, T, limited, taut)``."""

    def __init__(self, kernels, P, Pt, plant, z0, n_steps: int, dt: float, method: str, substeps: int,
                 refuses: bool):
        super().__init__(kernels, P, Pt, plant, z0, n_steps, dt, method, substeps)
        self.refuses = refuses
        self.e, self.stick_speed = float(plant.restitution), float(plant.stick_speed)
        self.L = np.array([Pt[P_.l1], Pt[P_.l2]], dtype=float)
        self.taut = np.ones(2)
        self.short = [0.0, 0.0]  # per slack cable: the most it has shortened in its current interval
        self.events = []  # the cable events (t, cable, kind, impulse, other's, closing speed, shortening), as C logs them

    # --- the loop's protocol ----------------------------------------------------------------
    def check(self, k):
        if not np.isfinite(self.z).all():
            return self.stop(outcome(_NOT_FINITE), k, 0, _NOT_FINITE, self.z)
        return None

    def measure(self, k):
        z = self.z if self.sensor is None else self.sensor.read(k * self.m)
        if self.taut.all() and self.noise is None:
            z_meas = z
        else:
            if self.refuses and not self.taut.all():
                return None, self._stop(StatusCode.LEFT_DOMAIN, k, refused_message(self.taut))
            with np.errstate(all="ignore"):
                z_meas = np.ascontiguousarray(project(z if self.noise is None else z + self.noise[k], self.P))
        if not (np.isfinite(z_meas).all() and self.kernels.state_ok(z_meas, self.P)):
            code = StatusCode.LEFT_DOMAIN if np.isfinite(z_meas).all() else StatusCode.NON_FINITE
            return None, self._stop(code, k, measured_message(z_meas, self.P))
        return z_meas, None

    def hold(self, k, record):
        record = self.limited(record)
        if not np.isfinite(record[0]).all():
            return self.stop(StatusCode.NON_FINITE, k, 0, _NOT_FINITE, self.z)
        self.record = record
        T = self._select(self.z, 2 * k * self.m, k * self.dt)  # the forces at the sample's instant
        if not np.isfinite(T).all():
            return self.stop(StatusCode.NON_FINITE, k, 0, _NOT_FINITE, self.z)
        self.T = T
        return None

    def sample(self):
        return self.z, self.record[0], self.T, self.record[1], self.taut.copy()

    def advance(self, k, stage):
        if stage is not None:
            raise DomainError("hybrid cables run sampled-data control only")  # simulate refuses it first
        for sub in range(self.m):
            j = 2 * (k * self.m + sub)
            t0 = (k * self.m + sub) * self.h
            self._select(self.z, j + 1, t0)
            stop = self._plant_step(k, sub, j, t0)
            if stop is not None:
                return stop
            if self.sensor is not None:
                self.sensor.push(self.z)
        return None

    def result(self, samples, wall: float, control_rate):
        """The run's result: the samples, ``x = g`` of their projections, the slack intervals (an
        interval still open at the end has ``end`` None) and the re-tightenings."""
        z = samples.column(0, Z.size)
        intervals, retightenings = from_events(self.events, self.short)
        with np.errstate(all="ignore"):
            x = transformed(self.kernels, self.Pt, project(z, self.Pt))
        saturated = np.array([r[3] for r in samples.rows], dtype=bool)
        return force_result(z, samples.column(1, U.size), samples.column(2, 2), x, samples.status,
                            method=self.method, dt=self.dt, wall_time=wall, saturated=saturated,
                            control_rate=control_rate, substeps=self.substeps, slack=intervals,
                            retightenings=retightenings)

    def _stop(self, code, k, message):
        return stop_status(code, k, 0, _OK, None, None, self.P_words, self.dt, message=message)

    # --- the model in a mode ------------------------------------------------------------------
    def _F(self, z, j):
        return self.external(z, j) if self.F is not None else _ZERO_F

    def _field(self, z, j):
        return self.kernels.hybrid_vector_field.unchecked(z, self.record[0], self._F(z, j), self.taut, self.Pt)

    def _tensions(self, z, j):
        return self.kernels.hybrid_tensions.unchecked(z, self.record[0], self._F(z, j), self.taut, self.Pt)

    def _partial(self, z, s, j):
        """A step of s from z in the current mode, with the forces of the plant step's middle (row j + 1)."""
        k1 = self._field(z, j + 1)
        if self.method == "euler":
            return z + s * k1
        k2 = self._field(z + (0.5 * s) * k1, j + 1)
        k3 = self._field(z + (0.5 * s) * k2, j + 1)
        k4 = self._field(z + s * k3, j + 1)
        return z + (s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def _events(self, z, j):
        """The event functions at z (positive: the event has happened), forces row j."""
        T = self._tensions(z, j) if self.taut.any() else None
        q = np.empty(2)
        for i in (0, 1):
            q[i] = -T[i] if self.taut[i] else _distance(z, i) / self.L[i] - (1.0 + EVENT_TOL)
        return q

    def _locate(self, z, rem, j, i, q_end):
        """The root in (0, rem] of event i along the rest of the plant step from z: (s, the state
        there), on the far side of the root."""
        a, fa = 0.0, float(self._events(z, j + 1)[i])
        if fa > 0:  # already past (a slack cable stretched): the event is at the start
            return 0.0, z
        b, fb, zb = rem, float(q_end), None
        side = 0
        for _ in range(LOCATE_ITERATIONS):
            if b - a <= LOCATE_TOL * self.h:
                break
            c = b - fb * (b - a) / (fb - fa)
            if not (a < c < b):
                c = 0.5 * (a + b)
            zc = self._partial(z, c, j)
            fc = float(self._events(zc, j + 1)[i])
            if fc > 0:
                b, fb, zb = c, fc, zc
                if side == 1:
                    fa *= 0.5
                side = 1
            else:
                a, fa = c, fc
                if side == -1:
                    fb *= 0.5
                side = -1
        return b, (zb if zb is not None else self._partial(z, b, j))

    def _select(self, z, j, t):
        """The mode at z (step 1.): release taut cables with negative tensions; the tensions."""
        while True:
            T = self._tensions(z, j)
            neg = [i for i in (0, 1) if self.taut[i] and T[i] < 0]
            if not neg:
                return T
            i = min(neg, key=lambda i: T[i])
            self._release(i, t)

    def _release(self, i, t):
        self.taut[i] = 0.0
        self.short[i] = 0.0
        self.events.append((t, i + 1, _SLACK, 0.0, 0.0, 0.0, 0.0))

    def _shortening(self, z):
        for i in (0, 1):
            if not self.taut[i]:
                self.short[i] = max(self.short[i], self.L[i] - _distance(z, i))

    def _impact(self, z, i, t, count, row):
        """Cable i reaches its length at z (time t, forces row ``row``): the re-tightening rule of the
        module docstring."""
        pi_, vi = (Z.p1, Z.v1) if i == 0 else (Z.p2, Z.v2)
        z = z.copy()
        n = (z[pi_] - z[Z.p]) / _distance(z, i)
        z[pi_] = z[Z.p] + self.L[i] * n
        s = float(np.dot(n, z[vi] - z[Z.v]))
        short = self.short[i]
        both = self.taut.copy()
        both[i] = 1.0
        target = np.zeros(2)
        if s < self.stick_speed or count >= STICK_AFTER:
            kind = _STICK
        else:
            kind = _TAUT
            target[i] = -self.e * s
        z_after, J = self.kernels.cable_impulse.unchecked(z, target, both, self.Pt)
        other = 1 - i
        pull = self._pull(z_after, both, row) if kind == _STICK else np.zeros(2)
        if both[other] and J[other] + pull[other] < 0:  # the taut cable would push: slack, cable i alone
            self._release(other, t)
            both[other] = 0.0
            z_after, J = self.kernels.cable_impulse.unchecked(z, target, both, self.Pt)
            pull = self._pull(z_after, both, row) if kind == _STICK else np.zeros(2)
        self.taut = both
        self.events.append((t, i + 1, kind, float(J[i] + pull[i]), float(J[other] + pull[other]), s, short))
        if kind == _TAUT and self.e > 0:  # separating at e s: slack again, a new interval
            self._release(i, t)
        return np.ascontiguousarray(z_after)

    def _pull(self, z, both, row):
        """Each held cable's tension impulse over one plant step, T h (T its tension in the mode ``both``)."""
        T = self.kernels.hybrid_tensions.unchecked(z, self.record[0], self._F(z, row), both, self.Pt)
        return np.where(both != 0, T * self.h, 0.0)

    def _plant_step(self, k, sub, j, t0):
        """Steps 2.-4. of the module docstring for the plant step from sample k's substep ``sub``."""
        z, rem, count = self.z, self.h, 0
        while True:
            with np.errstate(all="ignore"):
                z_end = self._partial(z, rem, j)
                q = self._events(z_end, j + 1)
            if not np.isfinite(z_end).all():
                return self.stop(StatusCode.NON_FINITE, k, 0, _NOT_FINITE, z_end, substep=sub + 1)
            hits = [i for i in (0, 1) if q[i] > 0]
            if not hits:
                z = z_end
                break
            with np.errstate(all="ignore"):
                found = [(self._locate(z, rem, j, i, q[i]), i) for i in hits]
            (s, z_s), i = min(found, key=lambda f: (f[0][0], f[1]))
            t = t0 + (self.h - rem) + s
            rem = rem - s
            self._shortening(z_s)
            count += 1
            if count > MAX_EVENTS:
                return self._stop(StatusCode.SLACK_CABLE, k, events_message(t0))
            if self.taut[i]:
                self._release(i, t)
                z = z_s
            else:
                z = self._impact(z_s, i, t, count, j + 1)
            self._select(z, j + 1, t)
            if rem <= 0.0:
                break
        with np.errstate(all="ignore"):
            self.z = np.ascontiguousarray(project(z, self.Pt, self.taut))
        self._shortening(self.z)
        return None


def _distance(z: np.ndarray, i: int) -> float:
    """|p_i − p|: cable i's load-vehicle distance (the C twin: slungload_hy_distance)."""
    r = z[(Z.p1, Z.p2)[i]] - z[Z.p]
    return math.sqrt(float(np.dot(r, r)))


def refused_message(taut) -> str:
    """Why a controller that refuses states off the manifold stops a hybrid run."""
    return (f"cable {1 + int(np.argmin(taut))} is slack: the state is off the manifold, and this controller refuses "
            "such states (off_manifold='refuse'): build it with off_manifold='project' to act on their projection")


def measured_message(z_meas, P) -> str:
    """Why the measured state (the true one, or its projection) cannot be controlled."""
    with np.errstate(all="ignore"):
        msg = state_violation(z_meas, P) if np.isfinite(z_meas).all() else "a value is not finite"
    return f"the measured state (projected onto the manifold where a cable is slack or noisy): {msg}"


def events_message(t0: float) -> str:
    return (f"more than {MAX_EVENTS} cable events in the plant step from t = {t0:.9g} s: the impacts accumulate "
            "faster than the stick rule (Plant.stick_speed) resolves them")


def c_hybrid_status(code, stop, taut, P, Pt, dt: float, substeps: int):
    """The Status of a C hybrid run (``slungload_simulate_hybrid``) from its outcome and stop record, as
    :class:`HybridModelPlant` words it (``taut`` its (n, 2) cable modes at the samples; ``P`` the
    controller's parameters, ``Pt`` the plant's)."""
    k, stage, sub, reason = int(stop.step), int(stop.stage), int(stop.substep), int(stop.reason)
    state = np.array(stop.state[: Z.size])
    if code is StatusCode.SLACK_CABLE:
        t0 = (k * substeps + sub - 1) * (dt / substeps)
        return stop_status(code, k, 0, _OK, None, None, Pt, dt, message=events_message(t0))
    if code is StatusCode.LEFT_DOMAIN and reason == STATUS["OFF_MANIFOLD"] and stage == 0:
        return stop_status(code, k, 0, reason, None, None, Pt, dt, message=refused_message(taut[k]))
    if stage == 1:
        return stop_status(code, k, 0, reason, None, None, Pt, dt, message=measured_message(state, P))
    return stop_status(code, k, 0, reason, state, None, Pt, dt, None, sub, substeps)
