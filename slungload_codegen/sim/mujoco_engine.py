"""The MuJoCo engine as a plant of the loop (:class:`~.loop.PlantEngine`), in the project's coordinates.

:class:`MujocoEngine` is one run of a :class:`~.mujoco.MujocoPlant`: the compiled MJCF and its data,
the controller's sensor (the engine's state plus noise, the controller's off-manifold policy, the
projection onto its manifold), the held inputs (forces on point masses; thrust and the inner
attitude loop on rigid quadrotors), ``substeps`` engine steps per sample, and the slack intervals.

The engine steps between samples (:meth:`MujocoEngine.advance`, with the inner loop,
:meth:`MujocoEngine._attitude_inputs`) run in C (:mod:`.mujoco_c`) where that builds and
``engine`` is not ``"python"``; the Python methods here are their reference, step for step.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, SlungloadError
from ..kernels import clib
from ..kernels.loader import load_kernels
from ..kernels.validate import project, state_violation
from ..layout import STATUS, ZBAR, U, V, Z
from ..layout import P as P_
from .attitude_loop import geometric_moment
from .model_plant import detail_of, reason_of
from .mujoco import MujocoPlant, generalized, mujoco_module
from .mujoco_c import CEngineSteps, c_engine_steps
from .plant import limit_forces
from .results import attitude_result, force_result, transformed
from .sensors import SensorBuffer
from .slack import slack_intervals
from .status import StatusCode, outcome, stop_status

__all__ = ["MujocoEngine"]

_OUTSIDE_DOMAIN, _NOT_FINITE, _OK = STATUS["OUTSIDE_DOMAIN"], STATUS["NOT_FINITE"], STATUS["OK"]


class MujocoEngine:
    """One run of ``plant`` under a controller declared by ``spec``, from ``z0``: ``n_steps``
    samples ``period`` apart, ``substeps`` engine steps each (see the module docstring)."""

    def __init__(self, plant: MujocoPlant, spec, z0, P, n_steps: int, period: float, substeps: int,
                 engine: str = "auto"):
        mj = mujoco_module()
        self.mj, self.plant, self.P, self.period, self.m = mj, plant, P, period, substeps
        self.h = h = period / substeps
        self.Pt = Pt = plant.true_params(P)
        self.rigid = plant.vehicles == "rigid"
        try:
            self.model = mj.MjModel.from_xml_string(plant.mjcf(Pt, h))
        except ValueError as exc:  # MuJoCo's compiler refuses a value (a mass of 1e-300, say)
            values = ", ".join(f"{k} = {float(Pt[getattr(P_, k)])!r}" for k in P_.names)
            raise ParameterError(f"MuJoCo cannot compile the plant's model with the true parameters {values} "
                                 f"and engine step {h!r} s: {str(exc).strip()}") from None
        self.data = mj.MjData(self.model)
        self.L = np.array([Pt[P_.l1], Pt[P_.l2]])
        self.bodies = [self.model.body(n).id for n in ("load", "vehicle1", "vehicle2")]
        self.limit_row = int(mj.mjtConstraint.mjCNSTR_LIMIT_TENDON)
        if self.rigid:  # qpos: load (3), vehicle i: position (3) + quaternion (4); qvel: 3 + (3 + 3) + (3 + 3)
            self.qp, self.qv, self.omega = [slice(3, 6), slice(10, 13)], [slice(3, 6), slice(9, 12)], \
                [slice(6, 9), slice(12, 15)]
        else:
            self.qp = self.qv = [slice(3, 6), slice(6, 9)]
        self.kernels = spec.kernels if spec.kernels is not None else load_kernels("numpy")
        self.refuses = spec.off_manifold == "refuse"
        self.width = spec.state_width
        self.forces = plant.forces(n_steps * substeps, h)  # rows 2j are the engine steps' start times j h
        self.noise, self.limits = plant.noise(n_steps), plant.limits()
        self.drag, self.wind = plant.drag_model(), plant.wind(n_steps * substeps, h)  # wind rows as the forces'
        self.sensor = None
        quad = plant.quadrotor
        self.J, self.quad = quad.inertias(Pt), quad
        self.tau_max = np.broadcast_to(np.asarray(quad.torque_limit, dtype=float), (3,))
        self.inner = max(1, round(1.0 / (quad.attitude_rate * h)))  # engine steps per inner-loop update
        self.k_r = spec.attitude_gain if self.rigid else 0.0
        self.motors = quad.motors if self.rigid else None
        self.command = self.speeds = None  # the motors' speed commands and speeds (2, 4) [rad/s]
        self.shortening = np.zeros((n_steps * substeps + 1, 2))
        self.steps = 0  # engine steps taken
        self._set_state(z0)
        self.c = None  # the engine steps in C (mujoco_c), else this module's Python loop
        if engine != "python":
            why = c_engine_steps()
            if why is not None and engine == "c":
                raise SlungloadError(f"engine='c' on the MuJoCo plant: the C engine steps are not available here "
                                     f"({why}); use engine='auto' or 'python'")
            self.c = CEngineSteps(self) if why is None else None
        if SensorBuffer.wanted(plant):
            self.sensor = SensorBuffer(self._z(), h, None if plant.sensor_rate is None else 1.0 / plant.sensor_rate,
                                       plant.sensor_latency)

    # --- the engine's state in the project's coordinates ---------------------------------------
    def _set_state(self, zbar: np.ndarray) -> None:
        self.data.qpos[:], self.data.qvel[:] = generalized(zbar, self.rigid)
        self.mj.mj_forward(self.model, self.data)

    def _z(self) -> np.ndarray:
        d = self.data
        out = np.empty(Z.size)
        out[Z.p], out[Z.v] = d.qpos[0:3], d.qvel[0:3]
        out[Z.p1], out[Z.v1] = d.qpos[self.qp[0]], d.qvel[self.qv[0]]
        out[Z.p2], out[Z.v2] = d.qpos[self.qp[1]], d.qvel[self.qv[1]]
        if self.rigid:
            return np.concatenate([out, self._rotation(0)[:, 2], self._rotation(1)[:, 2]])
        return out

    def _rotation(self, i: int) -> np.ndarray:
        return self.data.xmat[self.bodies[1 + i]].reshape(3, 3)

    def _tensions(self) -> np.ndarray:
        """The cables' constraint forces [N] at the current state and inputs (0 when slack)."""
        self.mj.mj_forward(self.model, self.data)
        d = self.data
        T = np.zeros(2)
        rows = np.nonzero(d.efc_type == self.limit_row)[0]
        T[d.efc_id[rows]] = d.efc_force[rows]
        return T

    def _stop(self, code, k, message):
        return stop_status(code, k, 0, _OUTSIDE_DOMAIN, None, None, self.P, self.period, message=message)

    # --- the loop's protocol ------------------------------------------------------------------
    def check(self, k):
        self.z_true = self._z()
        if not np.isfinite(self.z_true).all():
            return self._stop(StatusCode.NON_FINITE, k, "the engine's state is not finite")
        return None

    def sense(self, z, k):
        return z

    def measure(self, k):
        P, lib = self.P, self.kernels.lib
        z_meas = (self.z_true if self.sensor is None else self.sensor.read(k * self.m)).copy()
        if self.noise is not None:
            z_meas[: Z.size] += self.noise[k]
        z = z_meas[: Z.size]
        # the controller's policy: off the manifold, refuse rather than project; on the C backend one C
        # check says "on the manifold and in Z̃" (the common case) before validate words any message
        if self.refuses and not (lib is not None and clib.state_code(lib, z, P) == _OK):
            with np.errstate(all="ignore"):
                off = state_violation(z, P, domain=False)
            if off is not None:
                return None, self._stop(StatusCode.LEFT_DOMAIN, k, f"the measured state: {off} (a slack cable?); "
                                        "this controller refuses states off the manifold (off_manifold='refuse'): "
                                        "build it with off_manifold='project' to act on their projection")
        with np.errstate(all="ignore"):  # the controller's model has cables of length l_i: it sees the projection
            z_meas[: Z.size] = clib.project_one(lib, z, P) if lib is not None else project(z, P)
        reason = None
        if not np.isfinite(z_meas).all():
            reason = _NOT_FINITE
        elif not self.kernels.state_ok(z_meas[: Z.size], P):
            reason = _OUTSIDE_DOMAIN
        if reason is not None:
            with np.errstate(all="ignore"):
                msg = state_violation(z_meas[: Z.size], P)
            return None, self._stop(outcome(reason), k, f"the measured state (projected onto the manifold): "
                                    f"{msg or 'u_cl is undefined'}; the controller cannot act")
        self.z_meas = z_meas
        return z_meas, None

    def refused(self, k, z_view, exc):
        reason = reason_of(exc)
        return stop_status(outcome(reason), k, 0, reason, z_view, None, self.P, self.period, detail_of(exc))

    def hold(self, k, record):
        out = np.asarray(record[0], dtype=float)
        if not np.isfinite(out).all():
            return self._stop(StatusCode.NON_FINITE, k, "the controller's output is not finite")
        u = None
        if self.rigid:
            thrust = np.clip(out[[V.U1, V.U2]], 0.0, self.limits)
            active = bool((thrust != out[[V.U1, V.U2]]).any())
            applied = out.copy()
            applied[[V.U1, V.U2]] = thrust
            self.held = (thrust, out, record[2], self.z_meas[ZBAR.r1], self.z_meas[ZBAR.r2])
            if self.c is not None:
                self.c.hold(*self.held)
                active |= self.c.attitude(0.0)
            else:
                active |= self._attitude_inputs()
            self.kept = (applied, record[1], record[2])
        else:
            u, active = limit_forces(out.copy(), self.limits)  # the sample keeps its own copy
            self.kept = (u,)
        self.u = u
        if self.c is not None:
            if u is not None:
                self.c.inputs(u)
            self.c.apply(2 * k * self.m)
        else:
            self._apply(2 * k * self.m)
        self.T, self.active = self._tensions(), active
        return None

    def sample(self):
        return (self.z_true, *self.kept, self.T, self.active)

    def advance(self, k, stage):
        d, m = self.data, self.m
        if self.c is not None:
            states = np.empty((m, self.width)) if self.sensor is not None else None
            ok = self.c.advance(k, self.shortening[self.steps + 1:self.steps + 1 + m], states)
            self.steps += m
            if states is not None:
                for z in states:
                    self.sensor.push(z)
            if not ok:
                return self._stop(StatusCode.NON_FINITE, k + 1, "the engine's state is not finite")
            return None
        for j in range(m):
            if self.rigid and j and j % self.inner == 0:
                self._attitude_inputs(j * self.h)
            if self.motors is not None:
                self._rotor_wrench()
            if j and (self.forces is not None or self.drag is not None):
                self._apply(2 * (k * m + j))
            self.mj.mj_step(self.model, d)
            if self.motors is not None:  # each speed lags its command over the step
                self.speeds = self.motors.step(self.speeds, self.command, self.h)
            self.steps += 1
            self.shortening[self.steps] = self.L - d.ten_length
            if self.sensor is not None:
                self.sensor.push(self._z())
        if not np.isfinite(d.qpos).all():
            return self._stop(StatusCode.NON_FINITE, k + 1, "the engine's state is not finite")
        return None

    def result(self, samples, wall: float, control_rate: float):
        """The run's result: the engine's states, g of their projections, the slack intervals."""
        rows = samples.rows
        z = samples.column(0, self.width)
        with np.errstate(all="ignore"):  # g of the engine's states, projected (a slack cable is off the manifold)
            x = transformed(self.kernels, self.Pt, project(z[:, : Z.size], self.Pt))
        common = dict(method="rk4", dt=self.period, wall_time=wall, control_rate=control_rate, substeps=self.m,
                      plant="mujoco-" + self.plant.vehicles, saturated=np.array([r[-1] for r in rows], dtype=bool),
                      slack=slack_intervals(self.shortening[: self.steps + 1], self.h, self.plant.cable_margin))
        T = samples.column(-2, 2)
        if self.rigid:
            return attitude_result(z, samples.column(1, V.size), samples.column(2, U.size), samples.column(3, 6), T,
                                   x, samples.status, **common)
        return force_result(z, samples.column(1, U.size), T, x, samples.status, **common)

    # --- forces, the inner loop ----------------------------------------------------------------
    def _apply(self, row: int) -> None:
        """Forces on the bodies' centres: the external forces (F, F1, F2) of half-step row ``row``, the
        drag in the wind there (where the air acts), and, on point-mass vehicles, their inputs ``u``
        (rigid vehicles push with their actuators)."""
        xf, u = self.data.xfrc_applied, self.u
        F = self.forces[row] if self.forces is not None else np.zeros(9)
        if self.drag is not None:  # the drag at the step's start, in the wind of its start: held over the step
            F = F + self.drag.forces(self._z()[: Z.size], self.wind[row])
        xf[self.bodies[0], :3] = F[0:3]
        xf[self.bodies[1], :3] = F[3:6] + (u[U.u1] if u is not None else 0.0)
        xf[self.bodies[2], :3] = F[6:9] + (u[U.u2] if u is not None else 0.0)

    def _attitude_inputs(self, s: float = 0.0) -> bool:
        """The inner loop of the rigid vehicles, ``s`` seconds after the sample: actuator inputs from
        the held sample and the bodies' state.  Returns True where a torque limit was active."""
        thrust, out, r_star, r1, r2 = self.held
        d = self.data
        active = False
        for i, (r_k, w_block) in enumerate(((r1, V.omega_r1), (r2, V.omega_r2))):
            R = self._rotation(i)
            b3 = R[:, 2]
            w = out[w_block]
            rs = r_star[3 * i:3 * i + 3]
            Om = d.qvel[self.omega[i]]
            Ji = self.J[i]
            if self.quad.loop == "geometric" and np.isfinite(rs).all():
                w_star = w - self.k_r * np.cross(r_k, rs)  # ω* of the sample: §8's law without its feedback
                tau = geometric_moment(R, Om, Ji, rs, w_star, s, self.quad.k_R, self.quad.k_Omega)
            else:
                if np.isfinite(rs).all():
                    w = w + self.k_r * np.cross(b3 - r_k, rs)
                Om_d = R.T @ w
                Om_d[2] = 0.0
                tau = Ji * (self.quad.k_omega * (Om_d - Om)) + np.cross(Om, Ji * Om)
            clipped = np.clip(tau, -self.tau_max, self.tau_max)
            active |= bool((clipped != tau).any())
            if self.motors is not None:  # through the mixer to the motors' speed commands
                if self.command is None:
                    self.command = np.zeros((2, 4))
                self.command[i] = self.motors.mix(thrust[i], clipped)
                achieved = self.motors.wrench(self.command[i])
                active |= bool(np.abs(achieved - np.concatenate([[thrust[i]], clipped])).max() > 1e-9)
                continue
            d.ctrl[4 * i] = thrust[i]
            d.ctrl[4 * i + 1:4 * i + 4] = clipped
        if self.motors is not None:
            if self.speeds is None:  # spun up to the first commands
                self.speeds = self.command.copy()
            self._rotor_wrench()
        return active

    def _rotor_wrench(self) -> None:
        """The wrench of the rotors' actual speeds, as the bodies' thrust and torques."""
        for i in range(2):
            self.data.ctrl[4 * i:4 * i + 4] = self.motors.wrench(self.speeds[i])
