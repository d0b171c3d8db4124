"""The true plant, where it differs from the controller's model: robustness studies.

The paper assumes the controller knows the model exactly.  :class:`Plant` says how
the simulated system differs: other parameters (e.g. a heavier load), external
forces on the load and on each vehicle (wind), additive noise on the state the
controller measures (seeded), and a thrust limit per vehicle (saturation, reported
when active).  ``Plant()`` is the nominal plant: ``simulate`` then reproduces the
nominal run bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arrays import as_numbers, as_real_array
from ..errors import ParameterError
from ..layout import U, Z
from ..params import Params, param_array  # noqa: F401  (Params: docstring example)
from .turbulence import Drag, Dryden

__all__ = ["Plant", "gust", "Gust", "limit_forces", "CABLES"]

CABLES = ("taut", "hybrid")  #: the cable models of our plant: rods that end the run when slack, or slack-capable


@dataclass(frozen=True, eq=False)
class Plant:
    """How the simulated system differs from the controller's model.

    Parameters
    ----------
    params : Params or array_like (8,), optional
        True parameters (default: the controller's), e.g. ``Params(m=0.6)`` for a 20% heavier load.
    force : array_like (9,) or callable, optional
        External forces ``(F, F1, F2)`` [N] on the load and on vehicles 1 and 2: a constant, or
        ``force(t)`` returning (9,) for an array ``t`` of times as ``(len(t), 9)``.
    noise_std : float or array_like (18,)
        Standard deviation of zero-mean Gaussian noise added to the state the controller sees at
        each sample (held over the step); seeded by ``seed``.  A noisy measurement is off the
        constraint manifold: the controller must be built with ``off_manifold="project"``, and
        sees ``project(z + noise)`` (``simulate`` refuses a controller that would refuse it).
    thrust_limit : float or array_like (2,)
        Largest force magnitude each vehicle can produce [N]; larger commands are scaled down
        (direction kept) and the sample is flagged in ``res.saturated``.
    cables : {"taut", "hybrid"}
        ``"taut"`` (default, the paper's model): the cables are rods, and a tension that would turn
        negative ends the run (``slack_cable``).  ``"hybrid"``: a cable whose tension crosses zero
        goes slack (no force), and snaps taut again where it reaches its length while stretching,
        with an impulse along it (SPEC §11); the events are located inside the
        plant steps.  Needs sampled-data control (``control_rate``).
    restitution : float in [0, 1]
        Hybrid cables: the separation speed after a re-tightening is ``restitution`` times the
        closing speed (0: inelastic, the cable stays taut).
    stick_speed : float
        Hybrid cables: a re-tightening slower than this [m/s] is plastic, held taut together with
        the other cable if it is taut (the rule that ends accumulating impacts); default 1 mm/s.
    turbulence : Dryden, optional
        Wind turbulence (:class:`~slungload_codegen.sim.turbulence.Dryden`, seeded): it acts through
        ``drag`` on the vehicles and the load.
    mean_wind : array_like (3,)
        A steady wind [m/s] (under the turbulence, if any): it acts through ``drag`` too.
    drag : Drag or False, optional
        Linear drag in the velocity relative to the air (:class:`~slungload_codegen.sim.turbulence.Drag`).
        None (default): ``Drag()`` where the air moves (turbulence or a mean wind), none in still air; on
        :class:`~slungload_codegen.MujocoPlant`'s rigid vehicles their airframe's, always.  ``False``: none
        (a turbulence or a mean wind is then refused: it could not act).
    sensor_rate, sensor_latency : float
        The sensor (:mod:`~slungload_codegen.sim.sensors`): readings every 1/``sensor_rate`` s (None:
        one at every plant step), each available ``sensor_latency`` s after it was taken.  Both
        whole numbers of plant steps; sampled-data control only.

    Examples
    --------
    >>> wind = Plant(force=[1.0, 0, 0, 0, 0, 0, 0, 0, 0])     # 1 N on the load along x
    >>> heavier = Plant(params=Params(m=0.6))
    """

    params: object = None
    force: object = None
    noise_std: object = 0.0
    seed: int = 0
    thrust_limit: object = math.inf
    cables: str = "taut"
    restitution: float = 0.0
    stick_speed: float = 1e-3
    turbulence: object = None
    drag: object = None
    mean_wind: object = (0.0, 0.0, 0.0)
    sensor_rate: float | None = None
    sensor_latency: float = 0.0

    engine = "model"  #: what integrates it: our model (this class), "mujoco" (MujocoPlant)

    def __post_init__(self):
        if self.params is not None:
            param_array(self.params, "Plant.params")
        if self.force is not None and not callable(self.force):
            f = as_real_array(self.force, "Plant.force", 9)
            if f.shape != (9,):
                raise ParameterError(f"Plant.force must be (9,) or a callable; got shape {f.shape}")
        std = as_numbers(self.noise_std)
        if std is None or std.shape not in ((), (Z.size,)) or not (np.isfinite(std).all() and (std >= 0).all()):
            raise ParameterError(f"Plant.noise_std must be one number or {Z.size} numbers, finite and >= 0 [m, m/s]; "
                                 f"got {self.noise_std!r}")
        lim = as_numbers(self.thrust_limit)
        if lim is None or lim.shape not in ((), (2,)) or not (lim > 0).all():  # also refuses NaN
            raise ParameterError(f"Plant.thrust_limit must be > 0 [N], one number or two (inf: none); got "
                                 f"{self.thrust_limit!r}")
        if isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError(f"Plant.seed must be an integer >= 0; got {self.seed!r}")
        if self.turbulence is not None and not isinstance(self.turbulence, Dryden):
            raise ParameterError(f"Plant.turbulence must be a slc.Dryden or None; got {self.turbulence!r}")
        if self.drag is not None and self.drag is not False and not isinstance(self.drag, Drag):
            raise ParameterError(f"Plant.drag must be a slc.Drag, None (the default) or False (none); got {self.drag!r}")
        w = as_numbers(self.mean_wind)
        if w is None or w.shape != (3,) or not np.isfinite(w).all():
            raise ParameterError(f"Plant.mean_wind must be a finite (3,) wind velocity [m/s]; got {self.mean_wind!r}")
        if self.drag is False and (self.turbulence is not None or w.any()):
            raise ParameterError("Plant(drag=False) with a turbulence or a mean wind: without drag the air cannot act "
                                 "on the bodies; give drag=None (the default) or a slc.Drag")
        rate, latency = self.sensor_rate, self.sensor_latency
        if rate is not None and (isinstance(rate, bool) or not isinstance(rate, (int, float))
                                 or not (math.isfinite(rate) and rate > 0)):
            raise ParameterError(f"Plant.sensor_rate must be a positive number of Hz (or None); got {rate!r}")
        if isinstance(latency, bool) or not isinstance(latency, (int, float)) or not (math.isfinite(latency)
                                                                                       and latency >= 0):
            raise ParameterError(f"Plant.sensor_latency must be a finite number of seconds >= 0; got {latency!r}")
        if self.cables not in CABLES:
            raise ParameterError(f"Plant.cables must be one of {CABLES}; got {self.cables!r}")
        for name, low, high in (("restitution", 0.0, 1.0), ("stick_speed", 0.0, math.inf)):
            v = getattr(self, name)
            if (isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating))
                    or not (low <= v <= high) or not math.isfinite(v)):
                raise ParameterError(f"Plant.{name} must be a finite number in [{low}, {high}]; got {v!r}")
        if self.cables != "hybrid" and (self.restitution != 0.0 or self.stick_speed != 1e-3):
            raise ParameterError(f"Plant.restitution and stick_speed are the hybrid cables' re-tightening rule: they "
                                 f"need cables='hybrid'; got restitution={self.restitution!r}, "
                                 f"stick_speed={self.stick_speed!r} with cables={self.cables!r}")

    def has_noise(self) -> bool:
        """True when the controller sees noisy (hence off-manifold) measurements."""
        return bool(np.any(self.noise_std))

    def is_nominal(self) -> bool:
        """True when the plant is the controller's model itself (no perturbation at all)."""
        return (self.params is None and self.force is None and not np.any(self.noise_std)
                and bool(np.all(np.isinf(self.thrust_limit))) and self.cables == "taut" and not self.has_air()
                and self.sensor_rate is None and self.sensor_latency == 0)

    def has_air(self) -> bool:
        """True when the air acts on the bodies: drag (given, or the default where the air moves)."""
        return self.drag_model() is not None

    def air_moves(self) -> bool:
        """True with a turbulence or a mean wind."""
        return self.turbulence is not None or bool(np.any(self.mean_wind))

    def drag_model(self):
        """The drag the air acts through: the one given, ``Drag()`` where the air moves, None otherwise
        (or with ``drag=False``)."""
        if self.drag is False:
            return None
        return self.drag if self.drag is not None else (Drag() if self.air_moves() else None)

    def wind(self, n_steps: int, dt: float) -> np.ndarray | None:
        """The air's velocity at t = j dt/2 (2 n_steps + 1, 3) [m/s]: the mean wind plus the turbulence;
        None where no drag acts."""
        if not self.has_air():
            return None
        mean = np.asarray(self.mean_wind, dtype=float)
        if self.turbulence is None:
            return np.ascontiguousarray(np.broadcast_to(mean, (2 * n_steps + 1, 3)))
        gusts = self.turbulence.velocities(np.arange(2 * n_steps + 1) * (0.5 * dt))
        return np.ascontiguousarray(gusts + mean if mean.any() else gusts)

    # --- what the steppers need, for a run of n_steps of dt --------------------------------
    def true_params(self, model_P: np.ndarray) -> np.ndarray:
        return model_P if self.params is None else np.ascontiguousarray(param_array(self.params, "Plant.params"))

    def forces(self, n_steps: int, dt: float) -> np.ndarray | None:
        """External forces at t = j dt/2 (2 n_steps + 1, 9), or None when they are all zero."""
        if self.force is None:
            return None
        t = np.arange(2 * n_steps + 1) * (0.5 * dt)
        f = self.force(t) if callable(self.force) else np.broadcast_to(np.asarray(self.force, float), (t.size, 9))
        f = np.ascontiguousarray(np.asarray(f, dtype=float).reshape(t.size, 9))
        if not np.isfinite(f).all():
            raise ParameterError("Plant.force returned non-finite values")
        return f if f.any() else None

    def noise(self, n_steps: int) -> np.ndarray | None:
        """Measurement noise at each sample (n_steps + 1, 18), or None when noise_std is 0."""
        std = np.broadcast_to(np.asarray(self.noise_std, dtype=float), (Z.size,))
        if not std.any():
            return None
        return np.ascontiguousarray(np.random.default_rng(self.seed).normal(0.0, 1.0, (n_steps + 1, Z.size)) * std)

    def limits(self) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.thrust_limit, dtype=float), (2,)).copy()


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


BODIES = ("load", "vehicle1", "vehicle2")


@dataclass(frozen=True)
class Gust:
    """A force ``force`` [N] on ``body`` for ``start <= t < start + duration`` [s], on top of a constant
    ``base`` (9,): a ``Plant(force=...)`` callable, ``f(t) -> (len(t), 9)`` (made by :func:`gust`)."""

    force: tuple
    start: float
    duration: float
    body: str = "load"
    base: tuple = (0.0,) * 9

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        out = np.broadcast_to(np.asarray(self.base, dtype=float), t.shape + (9,)).copy()
        on = (t >= self.start) & (t < self.start + self.duration)
        j = 3 * BODIES.index(self.body)
        out[on, j:j + 3] += np.asarray(self.force, dtype=float)
        return out


def gust(force, start: float, duration: float, body: str = "load", base=None) -> Gust:
    """An external force ``force`` (3,) [N] on ``body`` ("load", "vehicle1" or "vehicle2") from
    ``start`` for ``duration`` seconds, plus a constant ``base`` (9,) (e.g. a steady wind), for
    ``Plant(force=...)`` and ``MujocoPlant(force=...)``.

    Examples
    --------
    >>> g = gust((0, 0, 6.0), start=4.0, duration=0.3)      # 6 N upwards on the load
    >>> g(np.array([3.9, 4.0, 4.29, 4.3]))[:, 2]
    array([0., 6., 6., 0.])
    """
    f = as_real_array(force, "gust force", 3)
    if f.shape != (3,):
        raise ParameterError(f"gust force must be (3,) [N]; got shape {f.shape}")
    for name, v in (("start", start), ("duration", duration)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ParameterError(f"gust {name} must be a finite number of seconds; got {v!r}")
    if duration < 0:
        raise ParameterError(f"gust duration must be >= 0; got {duration!r}")
    if body not in BODIES:
        raise ParameterError(f"gust body must be one of {BODIES}; got {body!r}")
    b = np.zeros(9) if base is None else as_real_array(base, "gust base", 9)
    if b.shape != (9,):
        raise ParameterError(f"gust base must be (9,) [N]; got shape {b.shape}")
    return Gust(tuple(float(v) for v in f), float(start), float(duration), body, tuple(float(v) for v in b))
