"""What a simulation returns: its status, its samples with labels, in the style of python-control's
``TimeResponseData`` (``t``, labelled states and inputs, ``to_pandas()``, ``plot()``)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .layout import U, X, Z

__all__ = ["StatusCode", "Status", "SimulationResult", "AttitudeSimulationResult", "BatchResult", "BatchSummary",
           "STATE_LABELS", "INPUT_LABELS", "TRANSFORMED_LABELS"]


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


@dataclass
class SimulationResult:
    """Samples of a closed-loop run.  Every sample kept satisfies the model's assumptions.

    Attributes
    ----------
    t : (n,) sample times ``k·dt``
    z : (n, 18) states, labelled :data:`STATE_LABELS` (``state_labels``)
    u : (n, 6) inputs ``u_cl(t_k, z_k)``, labelled :data:`INPUT_LABELS` (attitude runs: the
        applied forces ``U_i r_i``)
    tensions : (n, 2) ``T(z_k, u_k)``
    x : (n, 16) transformed states ``g(z_k)``, labelled :data:`TRANSFORMED_LABELS`
    status : Status
    method, dt, wall_time : the integrator, its step [s], the run's wall time [s]
    saturated : (n,) True where a thrust limit of the plant was active (runs on a perturbed
        :class:`~slungload_codegen.Plant` only; None otherwise)
    control_rate, substeps : sampled-data runs: the control rate [Hz] and the plant steps per
        sample (None and 0 for continuous feedback)
    plant : ``"model"`` (our model ż = Z(z, u), perturbed or not), ``"mujoco-point"`` or
        ``"mujoco-rigid"`` (:class:`~slungload_codegen.MujocoPlant`)
    slack : MuJoCo runs: the intervals a cable was slack (a list of
        :class:`~slungload_codegen.mujoco_plant.SlackInterval`, empty if none); None on our model,
        where a slack cable ends the run (``status.code`` ``slack_cable``)

    ``res.states``/``res.inputs`` are ``z.T``/``u.T`` (python-control's orientation);
    :meth:`to_pandas` and :meth:`plot` show the run.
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
    slack: list | None = None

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
        from .plots import result_figure

        return result_figure(self, trajectory)


@dataclass
class AttitudeSimulationResult(SimulationResult):
    """A run of the attitude loop (SPEC §8): the fields of :class:`SimulationResult` (``z`` the
    first 18 entries of ``zbar``, ``u`` the applied forces ``U_i r_i``), and

    Attributes
    ----------
    zbar : (n, 24) augmented states ``(z, r1, r2)``
    thrust : (n, 2) throttles U_i [N]
    omega_r : (n, 6) angular velocities ω_ri of the thrust directions [rad/s]
    gamma : (n, 2) attitude errors γ_i = arccos(r_iᵀr_i*) [rad]
    u_cl : (n, 6) the fully actuated law the loop follows
    r_star : (n, 6) the desired thrust directions r_i* = u_cl,i/|u_cl,i|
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


@dataclass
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
        return SimulationResult(self.t[:n], z, self.u[r, :n], self.tensions[r, :n], x, self.status[r],
                                self.method, self.dt)


@dataclass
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
