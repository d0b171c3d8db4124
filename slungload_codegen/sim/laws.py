"""The paper's two laws: the fully actuated controller (SPEC §7) and its attitude extension (SPEC §8).

Both declare the interface of :mod:`.control` and the generated C stepper that runs them; they
compute with the generated kernels of one backend, on the precomputed jets of their trajectory.
"""

from __future__ import annotations

import math

import numpy as np

from ..arrays import as_numbers, as_real_array
from ..errors import DomainError, ParameterError
from ..kernels.loader import load_kernels
from ..kernels.validate import MANIFOLD_TOL, project, state_violation
from ..layout import JETS_WIDTH, ZBAR, V, Z
from ..layout import P as P_
from ..params import Gains, Params, gain_array, param_array
from . import trajectories
from .control import OFF_MANIFOLD
from .plant import limit_forces
from .rejection import estimator

__all__ = ["PaperController", "AttitudeController", "paper_initial_state"]


class _TrackingLaw:
    """What the paper's two laws share: model, gains, trajectory, backend and the manifold policy."""

    state_width: int
    output: str
    jet_order: int
    c_stepper: str

    def __init__(self, P=None, gains=None, trajectory=None, backend: str = "c", off_manifold: str = "refuse",
                 rejection: str | None = None, rejection_gains=None, thrust_limit=None):
        if off_manifold not in OFF_MANIFOLD:
            raise ParameterError(f"off_manifold must be one of {OFF_MANIFOLD}; got {off_manifold!r}")
        self.off_manifold = off_manifold
        self.params = P if P is not None else Params()
        self.gains = gains if gains is not None else Gains()
        self.P = param_array(self.params)
        self.G = gain_array(self.gains)
        self.trajectory = trajectory if trajectory is not None else trajectories.paper()
        self.backend = backend
        self.kernels = load_kernels(backend)
        self.rejection = rejection
        self.estimator = None
        if rejection is not None:
            self.estimator = estimator(rejection, self.kernels, self.P, self.G, rejection_gains, self.trajectory)
        self.rejection_gains = None if self.estimator is None else self.estimator.gains
        limit = as_numbers(math.inf if thrust_limit is None else thrust_limit)
        if limit is None or limit.shape not in ((), (2,)) or not (limit > 0).all():
            raise ParameterError(f"thrust_limit must be > 0 [N], one number or two (None: none); got {thrust_limit!r}")
        if thrust_limit is not None and rejection is None:
            raise ParameterError("thrust_limit is the rejecting law's model of its vehicles' limit (its anti-windup); "
                                 "the paper's law has none: give rejection='observer' or 'integral', or a "
                                 "Plant(thrust_limit=...) for the vehicles themselves")
        self.thrust_limit = np.broadcast_to(limit, (2,)).copy()

    # --- the rejecting laws are stateful: their estimator steps once per sample (sim/rejection.py) ---------
    @property
    def stateful(self) -> bool:
        """True with disturbance rejection: the law keeps an estimate between samples (sampled-data only)."""
        return self.estimator is not None

    def reset(self) -> None:
        """Start a new run: forget the disturbance estimate (``simulate`` calls this)."""
        if self.estimator is not None:
            self.estimator.reset()

    @property
    def estimate(self) -> np.ndarray | None:
        """The current disturbance estimate d̂ (8: v', ω', ω_θ', ω_ψ'; docs/math.md §12), or None."""
        return None if self.estimator is None else self.estimator.dhat.copy()

    @property
    def c_stepper(self) -> str | None:
        return None if self.estimator is not None else self._c_stepper

    def _dhat(self, t, zm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d̂, its rate, its second derivative low-passed): what the law cancels (docs/math.md §12)."""
        return self.estimator.estimate(float(t), self.kernels.state_transform(zm[: Z.size], self.P))

    def jets(self, t) -> np.ndarray:
        """Trajectory jets ``(p*, …, p*^(jet_order))`` flattened in the kernels' order:
        shape ``np.shape(t) + (3 (jet_order + 1),)``."""
        j = self.trajectory.jets(t, order=self.jet_order)
        return j.reshape(j.shape[:-2] + (3 * (self.jet_order + 1),))

    def measured(self, z) -> np.ndarray:
        """The state the law is evaluated at: ``z`` itself on the manifold; off it, an error
        (``off_manifold="refuse"``) or ``project(z)`` (``off_manifold="project"``)."""
        if (type(z) is np.ndarray and z.dtype == np.float64 and z.shape == (self.state_width,)
                and self.P.ndim == 1 and self.kernels.state_ok(z[: Z.size], self.P)):  # the fast path
            return z
        z = as_real_array(z, "zbar" if self.state_width == ZBAR.size else "z", self.state_width)
        head = z[..., : Z.size]
        if head.ndim == 1 and self.P.ndim == 1 and self.kernels.state_ok(head, self.P):  # the fast path
            return z
        P = np.broadcast_to(self.P, head.shape[:-1] + (P_.size,))
        with np.errstate(all="ignore"):
            message = state_violation(head, P, MANIFOLD_TOL, domain=False)
        if message is None:
            return z
        if self.off_manifold == "refuse":
            raise DomainError(f"{type(self).__name__}: {message}.  The law computes n_i, theta and psi with the "
                              "cable lengths l_i, so it needs a state on the manifold: project it first "
                              "(slc.project(z, P)) or build the controller with off_manifold='project'")
        with np.errstate(all="ignore"):
            out = np.array(z, dtype=float, copy=True)
            out[..., : Z.size] = project(head, P)
        return out

    def nu(self, t, z) -> np.ndarray:
        """ν_cl(t, g(z)) = (T, τ, τ_θ, τ_ψ) of the fully actuated law (SPEC §7)."""
        z = self.measured(z)[..., : Z.size]
        x = self.kernels.state_transform(z, self.P)
        j = self.trajectory.jets(t, order=PaperController.jet_order)
        return self.kernels.nu_cl(x, j.reshape(j.shape[:-2] + (JETS_WIDTH,)), self.P, self.G)

    def __repr__(self):
        extra = f", rejection={self.rejection!r}" if self.rejection is not None else ""
        return f"{type(self).__name__}(P={self.params!r}, backend={self.backend!r}{extra})"


class PaperController(_TrackingLaw):
    """The paper's controller: cable-angle law, yaw law and thrust-propelled controller (SPEC §7).

    Parameters
    ----------
    P : Params or array_like (8,)
        Model parameters the controller uses.
    gains : Gains, optional
        Controller gains (paper values by default).
    trajectory : Trajectory, optional
        Desired load trajectory (``slc.trajectories.paper()`` by default).
    backend : {"c", "numpy"}
        Kernel backend.
    off_manifold : {"refuse", "project"}
        What ``ctrl(t, z)`` does with a state off the constraint manifold ``|p_i − p| = l_i``,
        ``(v_i − v)ᵀ(p_i − p) = 0`` (relative tolerance ``MANIFOLD_TOL``), e.g. a noisy measurement
        or a slack or stretched cable.  The law computes ``n_i = (p_i − p)/l_i``, θ and ψ from the
        cable lengths, so off the manifold it would compute with a θ that is not the state's.
        ``"refuse"`` (default) raises :class:`DomainError` naming the violated condition;
        ``"project"`` first projects the state onto the manifold with :func:`slc.project`
        (keep p and v, put p_i at distance l_i along p_i − p, remove the radial part of v_i − v)
        and computes the law there.

    Notes
    -----
    Calling ``ctrl(t, z)`` returns ``u_cl(t, z)`` with shape ``z.shape``'s batch + (6,).
    It declares ``state_width = 18``, ``output = "force"``, ``jet_order = 4`` and the
    ``"fully_actuated"`` C stepper.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.PaperController(slc.Params(), backend="numpy")
    >>> ctrl(0.0, slc.paper_initial_state()).shape
    (6,)
    """

    state_width = Z.size  #: the width of the state ``ctrl(t, z)`` takes
    output = "force"  #: it returns the vehicles' forces u (6)
    jet_order = 4  #: the highest trajectory derivative the law needs
    _c_stepper = "fully_actuated"  #: the generated C loop that runs it (``c_stepper``; none with rejection)

    def __call__(self, t, z) -> np.ndarray:
        if self.estimator is None:
            return self.kernels.closed_loop_input(self.measured(z), self.jets(t), self.P, self.G)
        return self._rejecting(t, self.measured(z))

    def _rejecting(self, t, zm) -> np.ndarray:
        """The rejecting law at a sample: step the estimate, cancel it, clip to the thrust limit, remember."""
        u = self.kernels.closed_loop_input_rejecting(zm, self.jets(t), *self._dhat(t, zm), self.P, self.G)
        u, limited = limit_forces(u, self.thrust_limit)
        self.estimator.applied(zm, u, limited)
        return u

    @property
    def unchecked(self):
        """``unchecked(t, z)``: ``u_cl(t, z)`` for one float64 state (18,), without argument checks (inner
        loops).  No manifold check either: off the manifold this is the smooth extension of the generated
        formulas, which is what an integrator's intermediate (RK4 stage) states need.  With rejection, the
        stateful law itself (once per sample)."""
        if self.estimator is not None:
            return self._rejecting
        return lambda t, z: self.kernels.closed_loop_input.unchecked(z, self.jets(t), self.P, self.G)

    @property
    def unchecked_jets(self):
        """``unchecked_jets(jets, z)``: :attr:`unchecked` with the trajectory's jets at that time given (a
        precomputed row); None with rejection (its estimate needs the time)."""
        if self.estimator is not None:
            return None
        return lambda jets, z: self.kernels.closed_loop_input.unchecked(z, jets, self.P, self.G)


class AttitudeController(_TrackingLaw):
    """The paper's controller for vehicles that push only along their thrust direction r_i (SPEC §8).

    The state is ``zbar = (z, r1, r2)`` (24); ``ctrl(t, zbar)`` returns the input
    ``v = (U1, U2, ω_r1, ω_r2)`` (8) of the augmented model: the throttle
    ``U_i = n_iᵀu_cl,i / n_iᵀr_i`` and ``ω_ri = ω_ri* + k_r r_i × r_i*`` with
    ``r_i* = u_cl,i/|u_cl,i|`` and ``ω_ri* = r_i* × u̇_cl,i/|u_cl,i|``, where u̇_cl is the exact
    rate of ``t ↦ u_cl(t, z(t))`` along the actual flow (generated by forward-mode
    differentiation; no finite differences).  Same parameters as :class:`PaperController`;
    ``gains.k_r`` is the attitude gain.  It declares ``state_width = 24``, ``output =
    "attitude"``, ``jet_order = 5`` and the ``"attitude"`` C stepper.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.AttitudeController(slc.Params(), backend="numpy")
    >>> ctrl(0.0, slc.paper_initial_state(attitude=True)).shape
    (8,)
    """

    state_width = ZBAR.size
    output = "attitude"
    jet_order = 5
    _c_stepper = "attitude"

    def __call__(self, t, zbar) -> np.ndarray:
        return self.details(t, zbar)[0]

    def details(self, t, zbar):
        """``(v, u_cl, r_star)``: the input, the fully actuated law it follows, the desired directions."""
        if self.estimator is None:
            return self.kernels.attitude_input(self.measured(zbar), self.jets(t), self.P, self.G)
        return self._rejecting(t, self.measured(zbar))

    def _rejecting(self, t, zm):
        """The rejecting attitude law at a sample (as PaperController's): the throttle clipped to the thrust
        limit, the forces it applies along the measured thrust directions remembered."""
        v, u, r_star = self.kernels.attitude_input_rejecting(zm, self.jets(t), *self._dhat(t, zm), self.P, self.G)
        thrust = np.clip(v[[V.U1, V.U2]], 0.0, self.thrust_limit)
        limited = bool((thrust != v[[V.U1, V.U2]]).any())
        v = v.copy()
        v[[V.U1, V.U2]] = thrust
        forces = np.concatenate([thrust[0] * zm[ZBAR.r1], thrust[1] * zm[ZBAR.r2]])
        self.estimator.applied(zm[: Z.size], forces, limited)
        return v, u, r_star

    @property
    def unchecked(self):
        """``unchecked(t, zbar)``: ``(v, u_cl, r_star)`` for one float64 state (24,), without argument checks
        (inner loops); with rejection, the stateful law itself (once per sample)."""
        if self.estimator is not None:
            return self._rejecting
        return lambda t, zbar: self.kernels.attitude_input.unchecked(zbar, self.jets(t), self.P, self.G)

    @property
    def unchecked_jets(self):
        """``unchecked_jets(jets, zbar)``: :attr:`unchecked` with the jets given; None with rejection."""
        if self.estimator is not None:
            return None
        return lambda jets, zbar: self.kernels.attitude_input.unchecked(zbar, jets, self.P, self.G)



def paper_initial_state(P=None, attitude: bool = False) -> np.ndarray:
    """The initial state of the paper's simulation (SPEC §9).

    Load at the origin, everything at rest, ``p_i = l_i n_i`` with
    ``n(a, b) = (cos b sin a, sin b, cos a cos b)``, ``n1 = n(0.1, 0.15)``, ``n2 = n(−0.1, −0.15)``.
    With ``attitude=True`` the augmented state ``(z, r1, r2)`` with ``r1 = r2 = e3`` (24).
    """
    P = param_array(P if P is not None else Params())
    if P.shape != (P_.size,):
        raise ValueError(f"paper_initial_state takes one parameter set (8,); got {P.shape}")

    def n(a, b):
        return np.array([np.cos(b) * np.sin(a), np.sin(b), np.cos(a) * np.cos(b)])

    z = np.zeros(Z.size)
    z[Z.p1] = P[P_.l1] * n(0.1, 0.15)
    z[Z.p2] = P[P_.l2] * n(-0.1, -0.15)
    if attitude:
        zbar = np.zeros(ZBAR.size)
        zbar[: Z.size] = z
        zbar[ZBAR.r1] = zbar[ZBAR.r2] = [0.0, 0.0, 1.0]
        return zbar
    return z
