"""What a simulation returns: its status, its samples with labels, in the style of python-control's
``TimeResponseData`` (``t``, labelled states and inputs, ``to_pandas()``, ``plot()``).

A result is built complete, once, by :func:`force_result` or :func:`attitude_result` (the loop's
samples, the run's settings and its stop), and does not change after: its fields are frozen and
its arrays read-only, so what a run hands out cannot be written back into it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import DomainError, NonFiniteError
from ..layout import ZBAR, U, V, X, Z
from .status import Status, StatusCode

__all__ = ["StatusCode", "Status", "SimulationResult", "AttitudeSimulationResult", "BatchResult", "BatchSummary",
           "STATE_LABELS", "INPUT_LABELS", "TRANSFORMED_LABELS", "force_result", "attitude_result", "transformed"]


def _labels(layout) -> tuple[str, ...]:
    """``p_x, p_y, p_z, p1_x, …`` from a layout's named blocks."""
    out = []
    for name in layout.names:
        block = getattr(layout, name)
        out += [f"{name}_{c}" for c in "xyz"] if isinstance(block, slice) else [name]
    return tuple(out)


STATE_LABELS = _labels(Z)  #: labels of z (18)
INPUT_LABELS = _labels(U)  #: labels of u (6)
TRANSFORMED_LABELS = _labels(X)  #: labels of x = g(z) (16)
TENSION_LABELS = ("T1", "T2")


@dataclass(frozen=True)
class SimulationResult:
    """Samples of a closed-loop run.  Every sample kept satisfies the model's assumptions.

    ``res.states``/``res.inputs`` are ``z.T``/``u.T`` (python-control's orientation);
    :meth:`to_pandas` and :meth:`plot` show the run.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times ``k·dt``.
    z : ndarray (n, 18)
        States, labelled :data:`STATE_LABELS` (``state_labels``).
    u : ndarray (n, 6)
        Inputs ``u_cl(t_k, z_k)``, labelled :data:`INPUT_LABELS` (attitude runs: the applied
        forces ``U_i r_i``).
    tensions : ndarray (n, 2)
        ``T(z_k, u_k)``.
    x : ndarray (n, 16)
        Transformed states ``g(z_k)``, labelled :data:`TRANSFORMED_LABELS`.
    status : Status
        How and when the run ended.
    method : str
        The integrator.
    dt : float
        The sample period [s].
    wall_time : float
        The run's time [s] (the loop alone).
    saturated : ndarray (n,) or None
        True where a thrust limit of the plant was active (runs on a perturbed
        :class:`~slungload_codegen.Plant` only; None otherwise).
    control_rate : float or None
        Sampled-data runs: the control rate [Hz] (None for continuous feedback).
    substeps : int
        Sampled-data runs: the plant steps per sample (0 for continuous feedback).
    plant : str
        ``"model"`` (our model ż = Z(z, u), perturbed or not), ``"mujoco-point"`` or
        ``"mujoco-rigid"`` (:class:`~slungload_codegen.MujocoPlant`).
    slack : tuple or None
        MuJoCo runs and hybrid cables (``Plant(cables="hybrid")``): the intervals a cable was slack
        (:class:`~slungload_codegen.sim.slack.SlackInterval`, empty if none); None on our model with
        taut cables, where a slack cable ends the run (``status.code`` ``slack_cable``).
    retightenings : tuple or None
        Hybrid cables: each re-tightening, its time and impulse
        (:class:`~slungload_codegen.sim.slack.Retightening`); None otherwise.
    controller : object
        The controller that ran (set by :func:`~slungload_codegen.simulate`; :meth:`save` and
        :meth:`show` take the desired trajectory and the provenance from it).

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
    saturated: np.ndarray | None = None
    control_rate: float | None = None
    substeps: int = 0
    plant: str = "model"
    slack: tuple | None = None
    retightenings: tuple | None = None
    controller: object = field(default=None, repr=False, compare=False)

    state_labels = STATE_LABELS
    input_labels = INPUT_LABELS
    transformed_labels = TRANSFORMED_LABELS

    @property
    def states(self) -> np.ndarray:
        """(18, n): the states as rows, python-control's orientation."""
        return self.z.T

    @property
    def inputs(self) -> np.ndarray:
        """(6, n): the inputs as rows."""
        return self.u.T

    def _columns(self) -> dict:
        cols = {"t": self.t}
        for block, labels in ((self.z, STATE_LABELS), (self.u, INPUT_LABELS), (self.tensions, TENSION_LABELS),
                              (self.x, tuple(f"x.{name}" for name in TRANSFORMED_LABELS))):
            cols.update({label: block[:, j] for j, label in enumerate(labels)})
        if self.saturated is not None:
            cols["saturated"] = self.saturated
        return cols

    def to_pandas(self):
        """The samples as a ``pandas.DataFrame`` indexed by time (pandas is optional)."""
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas needs pandas, which slungload-codegen does not depend on: "
                              "pip install pandas") from None
        cols = self._columns()
        return pandas.DataFrame(cols).set_index("t")

    def plot(self, trajectory=None):
        """A figure of the run: position error (against ``trajectory`` if given, else the load
        position), θ and ψ, the cable tensions.  Returns the ``matplotlib.figure.Figure``; no
        global matplotlib state is changed."""
        from ..outputs.plots import result_figure

        return result_figure(self, trajectory)

    def save(self, path, *, force: bool = False, figures: bool = True, figure_format: str = "png",
             title: str | None = None):
        """Write the result folder that ``slungload simulate --out`` writes: ``trajectory.npz``,
        ``summary.json``, ``viewer.html`` and the panels of Fig. 3 (no ``scenario.toml``: a run from
        Python has no scenario file; its provenance records the interpreter's command).  An existing
        folder is replaced only with ``force``, and only one this tool wrote.  Returns the path.

        >>> import slungload_codegen as slc, tempfile, pathlib
        >>> res = slc.simulate(slc.PaperController(backend="numpy"), slc.paper_initial_state(), t_final=0.1)
        >>> out = res.save(pathlib.Path(tempfile.mkdtemp()) / "run", figures=False)
        >>> sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
        ['summary.json', 'trajectory.npz', 'viewer.html']
        """
        from pathlib import Path

        from ..outputs.save import write_result

        if self.controller is None:
            from ..errors import ParameterError

            raise ParameterError("this result does not know the controller that ran it (it was not made by "
                                 "slc.simulate): save needs it for the desired trajectory and the provenance")
        write_result(self, self.controller, path, force=force, figures=figures, figure_format=figure_format,
                     title=title)
        return Path(path)

    def show(self, title: str | None = None):
        """The run in the viewer (``viewer.html``), inline in Jupyter: an object whose ``_repr_html_``
        is the page in an ``<iframe>`` (``.save(path)`` writes the page)."""
        from ..outputs.viewer import Viewer, viewer_html
        from .control import describe

        trajectory = describe(self.controller).trajectory if self.controller is not None else None
        return Viewer(viewer_html(self, trajectory, title or "slungload run"))


@dataclass(frozen=True)
class AttitudeSimulationResult(SimulationResult):
    """A run of the attitude loop (SPEC §8): the fields of :class:`SimulationResult` (``z`` the
    first 18 entries of ``zbar``, ``u`` the applied forces ``U_i r_i``), and

    Attributes
    ----------
    zbar : ndarray (n, 24)
        Augmented states ``(z, r1, r2)``.
    thrust : ndarray (n, 2)
        Throttles U_i [N].
    omega_r : ndarray (n, 6)
        Angular velocities ω_ri of the thrust directions [rad/s].
    gamma : ndarray (n, 2)
        Attitude errors γ_i = arccos(r_iᵀr_i*) [rad].
    u_cl : ndarray (n, 6)
        The fully actuated law the loop follows.
    r_star : ndarray (n, 6)
        The desired thrust directions r_i* = u_cl,i/|u_cl,i|.
    """

    zbar: np.ndarray = field(default=None)
    thrust: np.ndarray = field(default=None)
    omega_r: np.ndarray = field(default=None)
    gamma: np.ndarray = field(default=None)
    u_cl: np.ndarray = field(default=None)
    r_star: np.ndarray = field(default=None)

    def _columns(self) -> dict:
        cols = super()._columns()
        for block, labels in ((self.zbar[:, Z.size:], ("r1_x", "r1_y", "r1_z", "r2_x", "r2_y", "r2_z")),
                              (self.thrust, ("U1", "U2")), (self.gamma, ("gamma1", "gamma2")),
                              (self.omega_r, tuple(f"omega_r{i}_{c}" for i in (1, 2) for c in "xyz")),
                              (self.u_cl, tuple(f"u_cl.{name}" for name in INPUT_LABELS))):
            cols.update({label: block[:, j] for j, label in enumerate(labels)})
        return cols


@dataclass(frozen=True)
class BatchResult:
    """Many runs of one controller: arrays with a leading run axis.

    Samples after a run stopped are NaN; ``n_valid[r]`` is the number of valid samples of run r,
    ``status[r]`` its :class:`Status` and ``params[r]`` its parameters P (8).
    """

    t: np.ndarray  # (n,)
    z: np.ndarray  # (runs, n, 18)
    u: np.ndarray  # (runs, n, 6)
    tensions: np.ndarray  # (runs, n, 2)
    n_valid: np.ndarray  # (runs,)
    status: list
    method: str
    dt: float
    params: np.ndarray  # (runs, 8)
    wall_time: float = 0.0

    state_labels = STATE_LABELS
    input_labels = INPUT_LABELS

    @property
    def codes(self) -> np.ndarray:
        """Status codes as an array of strings (``StatusCode.value``)."""
        return np.array([s.code.value for s in self.status])

    def run(self, r: int, kernels=None) -> SimulationResult:
        """Run ``r`` as a :class:`SimulationResult` (x computed with ``kernels`` if given, else NaN)."""
        n = int(self.n_valid[r])
        z = self.z[r, :n]
        x = kernels.state_transform(z, self.params[r]) if kernels is not None and n else np.full((n, X.size), np.nan)
        return force_result(z, self.u[r, :n], self.tensions[r, :n], x, self.status[r], method=self.method,
                            dt=self.dt)


@dataclass(frozen=True)
class BatchSummary:
    """Many runs kept as summaries (``simulate_batch(..., keep="summary")``): memory grows with the
    number of runs only, not with their length.

    Per run r: ``final_z[r]`` the last valid state, ``final_t[r]`` its time, ``n_valid[r]`` the number of
    valid samples, ``min_tension[r]`` (2) and ``peak_force[r]`` (2, the largest |u_i|) over the valid
    samples, ``status[r]`` and ``params[r]``.
    """

    final_t: np.ndarray  # (runs,)
    final_z: np.ndarray  # (runs, 18)
    n_valid: np.ndarray  # (runs,)
    min_tension: np.ndarray  # (runs, 2)
    peak_force: np.ndarray  # (runs, 2)
    status: list
    method: str
    dt: float
    params: np.ndarray  # (runs, 8)
    wall_time: float = 0.0

    @property
    def codes(self) -> np.ndarray:
        """Status codes as an array of strings (``StatusCode.value``)."""
        return np.array([s.code.value for s in self.status])


def _frozen(a) -> np.ndarray:
    """``a`` as a read-only float array (a copy where it was not an array of its own)."""
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def transformed(kernels, P, z) -> np.ndarray:
    """``x = g(z)`` (SPEC §4) of the samples ``z`` (n, 18) with the parameters ``P``.  A true state may leave
    the controller's domain Z̃ (θ ≥ π/4) while the state it measured was inside (a late, noisy sensor): g is
    defined there all the same, so such rows are g's smooth extension (the unchecked kernel), NaN where that
    is undefined, instead of a DomainError in the middle of building the result."""
    if not len(z):
        return np.zeros((0, X.size))
    try:
        return kernels.state_transform(z, P)
    except (DomainError, NonFiniteError):
        with np.errstate(all="ignore"):
            return np.array([kernels.state_transform.unchecked(np.ascontiguousarray(row, dtype=float), P)
                             for row in np.asarray(z, dtype=float)])


def _settings(method, dt, wall_time, saturated, control_rate, substeps, plant, slack, retightenings,
              controller=None) -> dict:
    return dict(method=method, dt=float(dt), wall_time=float(wall_time), controller=controller,
                saturated=None if saturated is None else _frozen(np.asarray(saturated, dtype=bool)),
                control_rate=control_rate, substeps=int(substeps), plant=plant,
                slack=None if slack is None else tuple(slack),
                retightenings=None if retightenings is None else tuple(retightenings))


def force_result(z, u, T, x, status: Status, *, method: str, dt: float, wall_time: float = 0.0, saturated=None,
                 control_rate: float | None = None, substeps: int = 0, plant: str = "model",
                 slack=None, retightenings=None, controller=None) -> SimulationResult:
    """The result of a run of the fully actuated loop: samples ``z`` (n, 18), ``u`` (n, 6), ``T``
    (n, 2) at ``t = k·dt``, ``x = g(z)`` (n, 16), its stop and its settings."""
    n = len(z)
    return SimulationResult(t=_frozen(np.arange(n) * float(dt)), z=_frozen(z), u=_frozen(u), tensions=_frozen(T),
                            x=_frozen(x), status=status,
                            **_settings(method, dt, wall_time, saturated, control_rate, substeps, plant, slack, retightenings,
                                        controller))


def attitude_result(zbar, v, u_cl, r_star, T, x, status: Status, *, method: str, dt: float, wall_time: float = 0.0,
                    saturated=None, control_rate: float | None = None, substeps: int = 0, plant: str = "model",
                    slack=None, retightenings=None, controller=None) -> AttitudeSimulationResult:
    """The result of a run of the attitude loop (SPEC §8): samples ``zbar`` (n, 24), the inputs
    ``v`` (n, 8), the law ``u_cl`` (n, 6) and the directions ``r_star`` (n, 6) it follows; the
    applied forces ``U_i r_i`` and the attitude errors γ_i are computed from them here."""
    n = len(zbar)
    r = (zbar[:, ZBAR.r1], zbar[:, ZBAR.r2])
    rs = (r_star[:, 0:3], r_star[:, 3:6])
    # γ_i = arccos(r_iᵀr_i*), computed as atan2(|r_i × r_i*|, r_iᵀr_i*): arccos loses half the digits near 0
    gamma = np.stack([np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))
                      for a, b in zip(r, rs)], axis=1).reshape(n, 2)
    forces = np.concatenate([v[:, V.U1:V.U1 + 1] * r[0], v[:, V.U2:V.U2 + 1] * r[1]], axis=1)
    zbar = _frozen(zbar)
    return AttitudeSimulationResult(
        t=_frozen(np.arange(n) * float(dt)), z=zbar[:, : Z.size], u=_frozen(forces), tensions=_frozen(T),
        x=_frozen(x), status=status, zbar=zbar, thrust=_frozen(v[:, [V.U1, V.U2]]),
        omega_r=_frozen(np.concatenate([v[:, V.omega_r1], v[:, V.omega_r2]], axis=1)), gamma=_frozen(gamma),
        u_cl=_frozen(u_cl), r_star=_frozen(r_star),
        **_settings(method, dt, wall_time, saturated, control_rate, substeps, plant, slack, retightenings,
                                        controller))
