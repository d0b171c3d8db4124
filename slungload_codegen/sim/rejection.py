"""Disturbance rejection (docs/math.md §12): the estimators the rejecting laws read their d̂ from.

The paper's laws with ``rejection="observer"`` or ``"integral"`` (:mod:`.laws`) are *stateful*: at each
sample they step an estimator of the decoupled channels' disturbances d̂ (8: v', ω', ω_θ', ω_ψ') and
cancel it outside the bounded position loop (the generated ``closed_loop_input_rejecting`` and
``attitude_input_rejecting``).  Two estimators, measured side by side in ``docs/study/monte_carlo.md``:

* :class:`ObserverEstimator` — the generated observer (kernel ``rejection_observer_step``): per channel
  a model of d as a parabola (d, its rate, its second derivative), from the measured rates only, its
  error at a quadruple pole exp(−ω h);
* :class:`IntegralEstimator` — integral action: d̂_v = k_i_p ∫ (p − p*), d̂_θ = k_i_a ∫ (θ − θ*),
  d̂_ψ = k_i_a ∫ ψ (nothing on ω').

Both take the input actually applied over the hold (the controller's own thrust limit), and both are
bounded by ``d_max`` and frozen while the thrust is at its limit (anti-windup).  The sample period is
the time between two calls; a call at the same time as the last one returns the same estimate, and a
call at an earlier time starts a new run (``simulate`` resets them anyway).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..layout import OBS, X
from ..params import RejectionGains

__all__ = ["REJECTIONS", "ObserverEstimator", "IntegralEstimator", "estimator", "warmup_weight"]

REJECTIONS = ("observer", "integral")  #: PaperController(rejection=...): None (the paper's law) or one of these
_RATES = np.r_[X.v, X.omega, X.omega_theta, X.omega_psi]  # x's rate channels, in the order of b and dhat
ANGLE_GATE = 0.1  # [rad] the angle integrals run within this of their set points (the transient is the law's)


class _Estimator:
    def __init__(self, kernels, P: np.ndarray, gains: RejectionGains, theta_star: float):
        self.kernels, self.P, self.gains, self.theta_star = kernels, P, gains, theta_star
        self.reset()

    def reset(self) -> None:
        """Forget the run: the next call starts from no estimate (d̂ = 0)."""
        self.t = None
        self.dhat = np.zeros(8)
        self.rate = np.zeros(8)  # the estimate's rate and second derivative: the law reads d as
        self.acc = np.zeros(8)  # dhat + rate (t - t_k) + acc (t - t_k)^2 / 2 between samples
        self.b = None
        self.limited = False

    def estimate(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d̂, its rate, its second derivative) at sample time ``t`` from the measured ``x = g(z)`` (steps the
        estimator once per new time)."""
        if self.t is not None and t < self.t:
            self.reset()
        if self.t is None:
            self.t0 = t
            self._start(x)
        elif t > self.t:
            self._step(t - self.t, x)
        self.t = t
        return self.dhat.copy(), self.rate.copy(), self.acc.copy()

    def applied(self, z: np.ndarray, u: np.ndarray, limited: bool) -> None:
        """The forces held from this sample on (for the next step's prediction) and whether a limit cut them."""
        self.b = self.kernels.rejection_channels(z, u, self.P)
        self.limited = limited

    def _bound(self, dhat: np.ndarray) -> np.ndarray:
        return np.clip(dhat, -self.gains.d_max, self.gains.d_max)


class ObserverEstimator(_Estimator):
    """The generated observer (kernel ``rejection_observer_step``, docs/math.md §12)."""

    def _start(self, x):
        self.obs = np.zeros(OBS.size)
        self.obs[OBS.y] = x[_RATES]

    def _step(self, h, x):
        settings = np.array([self.gains.omega_p, self.gains.omega_a, h])
        obs = self.kernels.rejection_observer_step(x, self.b, self.obs, settings)
        if self.limited:  # anti-windup: the disturbance held while a limit cut the input
            obs[OBS.d], obs[OBS.r], obs[OBS.s] = self.obs[OBS.d], 0.0, 0.0
        d = self._bound(obs[OBS.d])
        held = d != obs[OBS.d]
        obs[OBS.r], obs[OBS.s] = np.where(held, 0.0, obs[OBS.r]), np.where(held, 0.0, obs[OBS.s])
        obs[OBS.d] = d
        self.obs = obs
        # the law cancels w(t) d̂ (its rate and second derivative by the product rule): w rises from 0 to 1 over
        # the warm-up, while the observer's error from its zero start (its peaking) dies out
        w, dw, ddw = warmup_weight(self.t + h - self.t0, self.gains.warmup)
        d, r, a = obs[OBS.d], obs[OBS.r], obs[OBS.s]
        self.dhat, self.rate, self.acc = w * d, w * r + dw * d, w * a + 2 * dw * r + ddw * d


def warmup_weight(t: float, length: float) -> tuple[float, float, float]:
    """(w, ẇ, ẅ) at ``t`` [s] after the first sample of the smootherstep w = 10 s³ − 15 s⁴ + 6 s⁵, s = t/length
    clipped to [0, 1]: 0 at the start, 1 from ``length`` on, with ẇ and ẅ zero at both ends (so the law's
    U⁽²⁾ does not jump when the warm-up ends); ``length`` 0: 1 from the start."""
    if length <= 0 or t >= length:
        return 1.0, 0.0, 0.0
    s = max(t, 0.0) / length
    return (s**3 * (10 - 15 * s + 6 * s**2), 30 * s**2 * (1 - s) ** 2 / length,
            60 * s * (1 - s) * (1 - 2 * s) / length**2)


class IntegralEstimator(_Estimator):
    """Integral action on the position, the cable angle and the yaw (the module docstring)."""

    def __init__(self, kernels, P, gains, theta_star, trajectory, s_p):
        self.trajectory, self.s_p = trajectory, s_p
        super().__init__(kernels, P, gains, theta_star)

    def _start(self, x):
        self.x = x

    def _step(self, h, x):
        self.dhat = self._bound(self.dhat + h * self.rate)
        self.x = x
        self.rate = np.zeros(8)
        if not self.limited:  # anti-windup: no integration while a limit cut the input ...
            e_p = x[X.p] - self.trajectory.position(self.t + h)
            self.rate[0:3] = np.where(np.abs(e_p) < self.s_p, self.gains.k_i_p * e_p, 0.0)  # ... or the loop saturates
            for j, e in ((6, x[X.theta] - self.theta_star), (7, x[X.psi])):  # near their set points only
                self.rate[j] = self.gains.k_i_a * e if abs(e) < ANGLE_GATE else 0.0


def estimator(rejection, kernels, P, gains, rejection_gains, trajectory):
    """The estimator of ``rejection`` (one of :data:`REJECTIONS`) for a law with these kernels, model and gains."""
    if rejection not in REJECTIONS:
        raise ParameterError(f"rejection must be None or one of {REJECTIONS}; got {rejection!r}")
    rg = rejection_gains if rejection_gains is not None else RejectionGains()
    if not isinstance(rg, RejectionGains):
        raise ParameterError(f"rejection_gains must be a slc.RejectionGains; got {rg!r}")
    from ..layout import GAINS

    if rejection == "integral" and rg.k_i_p >= gains[GAINS.k_p] * gains[GAINS.k_v]:
        raise ParameterError(f"RejectionGains.k_i_p must be below k_p k_v = {gains[GAINS.k_p] * gains[GAINS.k_v]:.4g} "
                             f"(Routh: s^3 + k_v s^2 + k_p s + k_i_p is unstable beyond); got {rg.k_i_p!r}")
    theta_star = float(gains[GAINS.theta_star])
    if rejection == "observer":
        return ObserverEstimator(kernels, P, rg, theta_star)
    return IntegralEstimator(kernels, P, rg, theta_star, trajectory, float(gains[GAINS.s_p]))
