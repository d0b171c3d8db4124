"""The load and the two vehicles on MuJoCo: cables that can go slack, rigid-body quadrotors.

:class:`MujocoPlant` is a :class:`~slungload_codegen.Plant` (true parameters, external forces,
measurement noise, thrust limits) integrated by the MuJoCo physics engine instead of our model
``ż = Z(z, u)``:

* the load is a point mass (three slide joints); the cables are spatial tendons with range
  ``[0, l_i]`` from the load to each vehicle, unilateral limits that hold the cable at l_i while it
  pulls and let it go slack (and tighten again) when it would push;
* the vehicles are either point masses driven by the forces ``u_i`` (``vehicles="point"``, the
  paper's model: this validates it), or rigid-body quadrotors (``vehicles="rigid"``): mass, inertia
  matrix, thrust along the body z axis, body torques, with an inner attitude loop
  (:class:`Quadrotor`) that makes the body z axis follow the thrust direction ``r_i*`` of the
  attitude extension (docs/math.md §8).

The controller is sampled (``simulate(..., control_rate=HZ)``): at ``t_k = k/HZ`` it sees the
engine's state (plus noise) and its output is held while the engine takes ``substeps`` steps.
Taut, the engine's cables are within 1e-8 of l_i, inside the manifold's tolerance.  A slack cable
does not stop the engine: it is reported in ``res.slack`` (when, how long, the worst shortening),
and the controller's declared policy decides what it sees: ``off_manifold="project"`` acts on the
projection onto the manifold (the model's cable lengths), ``"refuse"`` (the paper's laws by
default) ends the run there with a message; then its domain check (Z̃, SPEC §4) decides whether it
can act.

The MJCF the engine runs is :meth:`MujocoPlant.mjcf`: a file a user can open in MuJoCo's viewer
(``python -m mujoco.viewer --mjcf model.xml``).  MuJoCo is an optional dependency
(``pip install "slungload-codegen[mujoco]"``, pinned to ``mujoco==4.0.1``).

Solver settings (measured on the paper run, point-mass vehicles, 100 Hz hold, against our own
sampled-data plant with 0.1 ms RK4 steps): MuJoCo's default cable softness (``solref`` time
constant 0.02 s, ``solimp`` 0.9) stretches the cables by 0.25 mm and moves the vehicles by 0.3 mm;
the settings here (time constant twice the step, impedance 0.9999, Newton solver at tolerance
1e-12, RK4 at 0.1 ms) stretch them by 3e-9 m and agree with our plant to 1.2e-7 m in the positions
and 1.3e-4 N in the tensions (the impedance, at most 0.9999 in MuJoCo, leaves that 1e-4 relative
softness in the instantaneous constraint force).  A 1 ms step gives 2.5e-6 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, SlungloadError
from ..layout import ZBAR, Z
from ..layout import P as P_
from ..params import Params, param_array
from ..version import __version__
from .airframes import Quadrotor
from .plant import Plant
from .slack import SlackInterval  # noqa: F401  (re-exported: the type of res.slack)

__all__ = ["MujocoPlant", "Quadrotor", "SlackInterval", "mujoco_available", "mujoco_module", "MUJOCO_VERSION",
           "generalized", "quat_z_to"]

MUJOCO_VERSION = "4.0.1"  #: the version the tests and the figures were made with (the extra pins it)
INSTALL = f'pip install "mujoco=={MUJOCO_VERSION}"  (or: pip install "slungload-codegen[mujoco]")'
VEHICLES = ("point", "rigid")


def mujoco_available() -> bool:
    """True when the MuJoCo Python bindings import."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def mujoco_module():
    """The ``mujoco`` module, or a SlungloadError that says how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise SlungloadError(f"the MuJoCo plant needs the MuJoCo Python bindings, which are not installed "
                             f"({exc}): {INSTALL}") from None
    return mujoco


@dataclass(frozen=True, eq=False)
class MujocoPlant(Plant):
    """The true plant on the MuJoCo engine (a :class:`Plant`: ``params``, ``force``, ``noise_std``,
    ``seed`` and ``thrust_limit`` mean what they mean there).

    Parameters
    ----------
    vehicles : {"point", "rigid"}
        Point masses driven by the forces u_i (controller output ``"force"``: PaperController), or
        rigid-body quadrotors (output ``"attitude"``: AttitudeController) with ``quadrotor``'s
        inner loop.
    timestep : float
        The largest engine step [s]: 1e-4.  A control period is split into the fewest equal steps
        that do not exceed it, unless ``simulate(..., substeps=m)`` says how many.
    tolerance : float
        The constraint solver's tolerance: 1e-12 (MuJoCo's default 1e-8 makes tensions jump).
    cable_timeconst, cable_impedance : float
        The cables' ``solreflimit`` time constant [s] (default twice the step, the stiffest MuJoCo
        allows) and ``solimplimit`` impedance (0.9999, the largest it allows).
    cable_margin : float
        The tendon margin [m]: 1e-12, so that a cable exactly at l_i (the initial state) is an
        active limit rather than a free one; it moves the cables' rest length by 1e-12 m.
    quadrotor : Quadrotor
        The rigid bodies and their inner loop (``vehicles="rigid"``).

    Examples
    --------
    >>> import slungload_codegen as slc                                      # doctest: +SKIP
    >>> ctrl = slc.PaperController(slc.Params(), off_manifold="project")     # doctest: +SKIP
    >>> res = slc.simulate(ctrl, slc.paper_initial_state(), control_rate=100,
    ...                    plant=slc.MujocoPlant(force=slc.gust((0, 0, 6), 4.0, 0.3)))  # doctest: +SKIP
    >>> res.slack[0].cable, round(res.slack[0].start, 2)                     # doctest: +SKIP
    (2, 4.0)
    """

    vehicles: str = "point"
    timestep: float = 1e-4
    tolerance: float = 1e-12
    cable_timeconst: float | None = None
    cable_impedance: float = 0.9999
    cable_margin: float = 1e-12
    quadrotor: Quadrotor = field(default_factory=Quadrotor)
    cables: str = "hybrid"  # the engine's tendons: slack-capable, nothing else

    engine = "mujoco"

    def drag_model(self):
        """On rigid vehicles their airframe's drag acts whenever they fly, in still air too (``drag=False``:
        none); elsewhere as :meth:`Plant.drag_model`."""
        if self.vehicles == "rigid" and self.drag is None:
            return self.quadrotor.drag
        return super().drag_model()

    def __post_init__(self):
        super().__post_init__()
        if self.cables != "hybrid":
            raise ParameterError(f"MujocoPlant's cables are MuJoCo tendons, which go slack: cables must be 'hybrid' "
                                 f"(the default); got {self.cables!r}")
        if self.restitution != 0.0 or self.stick_speed != 1e-3:
            raise ParameterError("restitution and stick_speed are the hybrid model's re-tightening rule "
                                 "(Plant(cables='hybrid')); MuJoCo's tendons have their own (cable_timeconst, "
                                 "cable_impedance)")
        if self.vehicles not in VEHICLES:
            raise ParameterError(f"MujocoPlant.vehicles must be one of {VEHICLES}; got {self.vehicles!r}")
        for name in ("timestep", "tolerance", "cable_margin"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ParameterError(f"MujocoPlant.{name} must be a positive number; got {v!r}")
        if self.cable_timeconst is not None and not (isinstance(self.cable_timeconst, (int, float))
                                                     and self.cable_timeconst > 0):
            raise ParameterError(f"MujocoPlant.cable_timeconst must be a positive number (or None: twice the "
                                 f"step); got {self.cable_timeconst!r}")
        if not (isinstance(self.cable_impedance, (int, float)) and 0 < self.cable_impedance < 1):
            raise ParameterError(f"MujocoPlant.cable_impedance must be in (0, 1) (MuJoCo takes at most 0.9999); "
                                 f"got {self.cable_impedance!r}")
        if not isinstance(self.quadrotor, Quadrotor):
            raise ParameterError(f"MujocoPlant.quadrotor must be a slc.Quadrotor; got {self.quadrotor!r}")

    def is_nominal(self) -> bool:
        return False  # the engine is never the model itself

    def output(self) -> str:
        """The controller output this plant's vehicles take: ``"force"`` or ``"attitude"``."""
        return "force" if self.vehicles == "point" else "attitude"

    # --- the model file --------------------------------------------------------------------
    def mjcf(self, P=None, step: float | None = None, z0=None) -> str:
        """The MJCF of this plant with the true parameters (``params``, else ``P``, else the paper's),
        for an engine step ``step`` (default ``timestep``); with a state ``z0`` (``zbar0`` for rigid
        vehicles) a keyframe ``initial`` holds it, so the model opens there."""
        Pt = param_array(self.params if self.params is not None else (P if P is not None else Params()))
        m, m1, m2, l1, l2, g = (float(Pt[getattr(P_, k)]) for k in ("m", "m1", "m2", "l1", "l2", "g"))
        h = float(self.timestep if step is None else step)
        tc = 2 * h if self.cable_timeconst is None else float(self.cable_timeconst)
        d = float(self.cable_impedance)
        rigid = self.vehicles == "rigid"
        J = self.quadrotor.inertias(Pt)

        def slides(name):
            return "".join(f'\n      <joint name="{name}_{a}" type="slide" axis="{ax}"/>'
                           for a, ax in zip("xyz", ("1 0 0", "0 1 0", "0 0 1")))

        def vehicle(i, mass):
            name = f"vehicle{i}"
            if rigid:
                joints = f'\n      <freejoint name="{name}_free"/>'
                inertia = " ".join(repr(float(v)) for v in J[i - 1])
                shape = (f'\n      <geom type="box" size="0.18 0.02 0.01" rgba="0.2 0.3 0.8 1" {_NOCONTACT}/>'
                         f'\n      <geom type="box" size="0.02 0.18 0.01" rgba="0.8 0.3 0.2 1" {_NOCONTACT}/>')
            else:
                joints, inertia = slides(name), "1e-6 1e-6 1e-6"
                shape = f'\n      <geom type="sphere" size="0.05" rgba="0.2 0.3 0.8 1" {_NOCONTACT}/>'
            return (f'\n    <body name="{name}">{joints}'
                    f'\n      <inertial pos="0 0 0" mass="{mass!r}" diaginertia="{inertia}"/>'
                    f'\n      <site name="{name}_site"/>{shape}\n    </body>')

        def cable(i, length):
            return (f'\n    <spatial name="cable{i}" limited="true" range="0 {length!r}" margin="{self.cable_margin!r}" '
                    f'solreflimit="{tc!r} 1" solimplimit="{d!r} {d!r} 0.001 0.5 2" width="0.004" rgba="0.1 0.1 0.1 1">'
                    f'\n      <site site="load_site"/><site site="vehicle{i}_site"/>\n    </spatial>')

        actuators = ""
        if rigid:
            actuators = "\n  <actuator>" + "".join(
                f'\n    <general name="vehicle{i}_{what}" site="vehicle{i}_site" gear="{gear}"/>'
                for i in (1, 2) for what, gear in (("thrust", "0 0 1 0 0 0"), ("torque_x", "0 0 0 1 0 0"),
                                                    ("torque_y", "0 0 0 0 1 0"), ("torque_z", "0 0 0 0 0 1"))
            ) + "\n  </actuator>"
        return f"""<!-- Generated by slungload-codegen {__version__} (slungload_codegen.MujocoPlant.mjcf): the slung
     load with two {'rigid-body quadrotors' if rigid else 'point-mass vehicles'}, P = (m, m1, m2, l1, l2, w1, w2, g) =
     {tuple(float(v) for v in Pt)}.  Cables: spatial tendons with range [0, l_i] (slack-capable).
     Open it with `python -m mujoco.viewer --mjcf model.xml`. -->
<mujoco model="slungload">
  <compiler inertiafromgeom="false" angle="radian"/>
  <option timestep="{h!r}" integrator="RK4" gravity="0 0 {-g!r}" solver="Newton" tolerance="{self.tolerance!r}"
          iterations="200" ls_iterations="100"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 -1" size="5 5 0.1" rgba="0.9 0.9 0.9 1" {_NOCONTACT}/>
    <body name="load">{slides("load")}
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="1e-6 1e-6 1e-6"/>
      <site name="load_site"/>
      <geom type="sphere" size="0.04" rgba="0.9 0.6 0.1 1" {_NOCONTACT}/>
    </body>{vehicle(1, m1)}{vehicle(2, m2)}
  </worldbody>
  <tendon>{cable(1, l1)}{cable(2, l2)}
  </tendon>{actuators}{keyframe(z0, rigid)}
</mujoco>
"""


_NOCONTACT = 'contype="0" conaffinity="0" mass="0"'


def quat_z_to(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the shortest rotation taking e3 to the unit vector r."""
    r = r / np.linalg.norm(r)
    w = 1.0 + r[2]
    if w < 1e-12:  # r = -e3: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -r[1], r[0], 0.0])
    return q / np.linalg.norm(q)


def generalized(zbar: np.ndarray, rigid: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(qpos, qvel)`` of the engine for the state ``z`` (point masses: three slide joints per body)
    or ``zbar`` (rigid vehicles: a free joint each, the body z axis along r_i, at rest)."""
    zbar = np.asarray(zbar, dtype=float)
    blocks = ((Z.p1, Z.v1), (Z.p2, Z.v2))
    if not rigid:
        qpos = np.concatenate([zbar[Z.p], zbar[Z.p1], zbar[Z.p2]])
        return qpos, np.concatenate([zbar[Z.v], zbar[Z.v1], zbar[Z.v2]])
    qpos = np.concatenate([zbar[Z.p]] + [np.concatenate([zbar[p], quat_z_to(zbar[r])])
                                         for (p, _), r in zip(blocks, (ZBAR.r1, ZBAR.r2))])
    qvel = np.concatenate([zbar[Z.v]] + [np.concatenate([zbar[v], np.zeros(3)]) for _, v in blocks])
    return qpos, qvel


def keyframe(z0, rigid: bool) -> str:
    """The MJCF keyframe ``initial`` of the state ``z0`` (nothing without one)."""
    if z0 is None:
        return ""
    qpos, qvel = generalized(z0, rigid)
    words = lambda a: " ".join(repr(float(v)) for v in a)  # noqa: E731
    return f'\n  <keyframe>\n    <key name="initial" qpos="{words(qpos)}" qvel="{words(qvel)}"/>\n  </keyframe>'
