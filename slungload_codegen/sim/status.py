"""How a run ends: the status code, the time and the message, built by one function for every
engine (C or Python) and every plant (our model, MuJoCo), so that the same stop reads the same."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..kernels.validate import state_violation
from ..layout import SIM_OUTCOMES, STATUS, Z

__all__ = ["StatusCode", "Status", "outcome", "stop_status", "completed", "c_status", "C_STATUS"]

_OK, _SINGULAR = STATUS["OK"], STATUS["SINGULAR"]
_NOT_FINITE, _ATTITUDE_UNDEFINED = STATUS["NOT_FINITE"], STATUS["ATTITUDE_UNDEFINED"]


class StatusCode(enum.Enum):
    """How a simulation ended."""

    COMPLETED = "completed"  #: reached t_final
    LEFT_DOMAIN = "left_domain"  #: the state left Z̃ (SPEC §4); u_cl is undefined there
    SLACK_CABLE = "slack_cable"  #: a tension became non-positive: the taut-cable model no longer holds
    NON_FINITE = "non_finite"  #: a state, input or tension became NaN or infinite
    ATTITUDE_UNDEFINED = "attitude_undefined"  #: SPEC §8's law is undefined: r_i·n_i <= 0 or |u_cl,i| = 0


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


def outcome(reason: int) -> StatusCode:
    """How a run ends when a check or kernel fails with status ``reason`` (slungload_sim_outcome in C)."""
    if reason == _NOT_FINITE:
        return StatusCode.NON_FINITE
    if reason == _ATTITUDE_UNDEFINED:
        return StatusCode.ATTITUDE_UNDEFINED
    return StatusCode.LEFT_DOMAIN


def completed(n_steps: int, dt: float) -> Status:
    """The status of a run that reached its last sample, ``n_steps·dt``."""
    return Status(StatusCode.COMPLETED, n_steps * dt)


def _slack(T_row) -> str:
    i = int(np.argmin(T_row))
    return f"T{i + 1} = {T_row[i]:.6g} N <= 0: cable {i + 1} is slack"


def stop_status(code: StatusCode, step: int, stage: int, reason: int, state, T_row, P, dt: float,
                detail: str | None = None, substep: int = 0, substeps: int = 0, message: str | None = None) -> Status:
    """The Status of a run that stopped at sample ``step`` (``stage`` 0) or at RK4 stage ``stage`` (2..4)
    of the step from it, because of ``reason`` (a SLUNGLOAD_* kernel status) at ``state``.

    Every engine and every plant builds its statuses here, from the same facts.  ``detail`` is a
    foreign controller's own reason (its DomainError's message), used where the state itself breaks
    no condition.  Sampled-data runs (``substeps`` m) that fail between samples, after plant substep
    ``substep`` j, stop at ``t_step + j dt/m``, a state of the plant.  ``message`` is a plant's own
    account of a stop that no state condition words (the MuJoCo engine's state, a measurement the
    controller refuses), used as it is."""
    t = step * dt
    if message is not None:
        return Status(code, t, message)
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
    found = None
    if reason != _SINGULAR and np.isfinite(state).all():
        with np.errstate(all="ignore"):
            found = state_violation(state[: Z.size], P, manifold=stage == 0)
    return Status(code, t, where + (found or detail or "u_cl is undefined: B_R is rank-deficient or not finite"))


# SLUNGLOAD_SIM_* outcome numbers of the C steppers -> StatusCode (BAD_ARGUMENT is raised by clib)
C_STATUS = {SIM_OUTCOMES[code.name]: code for code in StatusCode}


def c_status(code: int, stop, T, P, dt: float, width: int, substeps: int = 0, offset: int = 0):
    """The Status of a C run from its outcome number, its stop record and its tensions (n, 2);
    ``offset``: the sample the run started from (a chunk of a longer run)."""
    code = C_STATUS[code]
    step, between = int(stop.step), int(stop.substep)
    T_row = np.array(stop.tensions) if between else T[step] if code is StatusCode.SLACK_CABLE else None
    return stop_status(code, offset + step, int(stop.stage), int(stop.reason), np.array(stop.state[:width]), T_row,
                       P, dt, None, between, substeps)
