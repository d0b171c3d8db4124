"""Rigid vehicles: the body and inner loop (:class:`Quadrotor`) and airframe presets (:func:`airframe`).

An **airframe** is a data file (``slungload_codegen/airframes/NAME.toml``, or any path) that names a
vehicle class with its sources: the vehicles' masses (``[params]`` m1, m2, which set the system for
the controller's model and the true plant alike), the body's principal inertia (or radii of gyration),
the torque limits, the rotors and motors (:class:`~.motors.Motors`) and the drag the wind acts through
(:class:`~.turbulence.Drag`).  Shipped:

* ``generic``: the paper's vehicles (1.4 kg and 2 kg, Pereira & Dimarogonas §VI) on a generic
  airframe, the defaults of :class:`Quadrotor`, :class:`~.motors.Motors` and :class:`~.turbulence.Drag`;
* ``hummingbird``: the AscTec Hummingbird class (0.68 kg, 0.17 m arms) as RotorS models it
  (``rotors_description/urdf/hummingbird.xacro``, after Wang et al.).

``airframe(name).quadrotor()`` is the :class:`Quadrotor` to give ``MujocoPlant(quadrotor=...)``;
scenario files and sweeps say ``airframe = "NAME"``, the command line ``--airframe NAME``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..arrays import as_numbers
from ..errors import ParameterError
from ..layout import P as P_
from .motors import Motors
from .turbulence import Drag

__all__ = ["Quadrotor", "Airframe", "airframe", "AIRFRAMES", "LOOPS"]

LOOPS = ("geometric", "rate")  # Quadrotor.loop: Lee et al.'s SO(3) controller, or the thrust-direction + rate loop
FOLDER = Path(__file__).resolve().parent.parent / "airframes"
AIRFRAMES = tuple(sorted(p.stem for p in FOLDER.glob("*.toml")))  #: the shipped airframes' names


@dataclass(frozen=True)
class Quadrotor:
    """A rigid-body vehicle and its inner attitude loop (``MujocoPlant(vehicles="rigid")``).

    The body has the vehicle's mass m_i, the principal inertia ``inertia[i]`` [kg m²] (default:
    ``m_i·gyration²``, radii of gyration 0.12 m about x, y and 0.16 m about z), the cable attached at its centre of mass, a thrust U_i along its body z axis and
    body torques τ_i.  The inner loop runs at ``attitude_rate`` Hz on the body's own attitude R_i
    and body rates Ω_i (an IMU), with the outer sample's output held:

    * ``loop="geometric"`` (default): the SO(3) controller of Lee, Leok & McClamroch (2010)
      (:mod:`~slungload_codegen.sim.attitude_loop`) tracking the desired direction the sample's
      exact u̇ predicts over the hold, ``b3d(s) = exp(s S(ω_i*)) r_i*``, with gains ``k_R``, ``k_Omega``
      (the attitude error's ω_n² and 2ζω_n: 225 and 27, ω_n = 15 rad/s, ζ = 0.9, below the motors'
      1/τ_m = 33 rad/s; ω_n = 20 saturates a torque on the paper's first sample);
    * ``loop="rate"``: the thrust direction law (SPEC §8, at the inner rate)
      ``ω_cmd = ω_ri + k_r (b3 − r_i) × r_i*``, where ``ω_ri = ω_ri* + k_r r_i × r_i*`` is the attitude
      controller's output at the sample, r_i the body z axis there and b3 the body z axis now, then
      the body-rate loop ``Ω_d = Rᵀω_cmd`` with its z component (yaw rate) set to 0,
      ``τ = J k_omega (Ω_d − Ω) + Ω × JΩ``;
    * each torque component clipped to ``torque_limit`` [N m]; thrust ``U_i`` of the sample, clipped
      to ``[0, thrust_limit]`` (a rotor does not push down);
    * with ``motors`` (the default): the thrust and torques through the mixer to four rotors' speed
      commands, each motor's speed lagging its command, the body driven by the rotors' actual wrench
      (:mod:`~slungload_codegen.sim.motors`); ``motors=None`` applies them directly.

    On the paper run at 100 Hz with the default motors the geometric loop gives a final error of
    0.26 cm and |ψ(10 s)| = 0.025 deg (0.40 cm and 0.073 deg with a zero-order hold on r_i*), the rate loop
    0.81 cm and 0.124 deg (docs/robustness.md).

    Parameters
    ----------
    inertia : array_like (2, 3), optional
    gyration : array_like (3,)
        Radii of gyration [m] about the body x, y, z axes where ``inertia`` is None: (0.12, 0.12, 0.16).
    k_omega : float
        Body-rate gain [1/s] of ``loop="rate"`` (bandwidth of the rate loop): 30.
    attitude_rate : float
        Rate of the inner loop [Hz]: 1000 (rounded to a whole number of engine steps).
    torque_limit : array_like (3,)
        Largest body torque about x, y, z [N m]: (1, 1, 0.3).
    motors : Motors or None
        The rotors and motors (:class:`~slungload_codegen.sim.motors.Motors`): the inner loop's thrust
        and torques go through the mixer to four motor-speed commands, each speed lags its command
        (first order, speed limits), and the body gets the wrench of the actual speeds.  None: the
        thrust and torques act directly (the loop of the previous releases).
    loop : {"geometric", "rate"}
        The attitude loop (above): Lee et al.'s SO(3) controller (default) or the thrust-direction
        law with a body-rate loop.
    k_R, k_Omega : float
        Gains of ``loop="geometric"`` [1/s², 1/s], scaled by the inertia: 225 and 27.
    airframe : str
        The name of the airframe the body, rotors and motors come from (:func:`airframe`), for the
        provenance: "generic" (the defaults above).
    airframe_source : str
        Where that airframe's numbers come from (its file's ``source``), for the provenance; empty for
        the defaults above (the shipped ``generic`` file's source is then recorded).
    drag : Drag
        The airframe's drag (:class:`~.turbulence.Drag`): on MuJoCo it acts on the vehicles whenever they
        fly, in still air too, unless the plant says ``drag=False``; default ``Drag()`` (the generic one).
    """

    inertia: object = None
    gyration: object = (0.12, 0.12, 0.16)
    k_omega: float = 30.0
    attitude_rate: float = 1000.0
    torque_limit: object = (1.0, 1.0, 0.3)
    motors: object = field(default_factory=Motors)
    loop: str = "geometric"
    k_R: float = 225.0
    k_Omega: float = 27.0
    airframe: str = "generic"
    airframe_source: str = field(default="", compare=False)  # provenance, not physics
    drag: Drag = field(default_factory=Drag)

    def __post_init__(self):
        if self.inertia is not None:
            J = as_numbers(self.inertia)
            if J is None or J.shape != (2, 3) or not (np.isfinite(J).all() and (J > 0).all()):
                raise ParameterError(f"Quadrotor.inertia must be (2, 3) positive principal inertias; got "
                                     f"{self.inertia!r}")
        r = as_numbers(self.gyration)
        if r is None or r.shape != (3,) or not (np.isfinite(r).all() and (r > 0).all()):
            raise ParameterError(f"Quadrotor.gyration must be 3 positive radii of gyration [m]; got {self.gyration!r}")
        if self.loop not in LOOPS:
            raise ParameterError(f"Quadrotor.loop must be one of {LOOPS}; got {self.loop!r}")
        for name in ("k_omega", "attitude_rate", "k_R", "k_Omega"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ParameterError(f"Quadrotor.{name} must be a positive number; got {v!r}")
        lim = as_numbers(self.torque_limit)
        if lim is None or lim.shape not in ((), (3,)) or np.isnan(lim).any() or not (lim > 0).all():
            raise ParameterError(f"Quadrotor.torque_limit must be one or 3 numbers > 0 [N m] (inf: none); got "
                                 f"{self.torque_limit!r}")
        if not isinstance(self.airframe, str) or not isinstance(self.airframe_source, str):
            raise ParameterError(f"Quadrotor.airframe and airframe_source must be strings; got {self.airframe!r}, "
                                 f"{self.airframe_source!r}")
        if self.motors is not None and not isinstance(self.motors, Motors):
            raise ParameterError(f"Quadrotor.motors must be a slc.Motors or None; got {self.motors!r}")
        if not isinstance(self.drag, Drag):
            raise ParameterError(f"Quadrotor.drag must be a slc.Drag; got {self.drag!r}")

    def inertias(self, P) -> np.ndarray:
        """(2, 3) principal inertias of the two vehicles [kg m²]."""
        if self.inertia is not None:
            return np.asarray(self.inertia, dtype=float)
        return np.array([[P[P_.m1]], [P[P_.m2]]]) * np.asarray(self.gyration, dtype=float) ** 2


_TABLES = {"params": {"m1", "m2"}, "body": {"inertia", "radii_of_gyration", "torque_limit"},
           "motors": {"k_f", "k_m", "tau", "omega_min", "omega_max", "arm"}, "drag": {"c_xy", "c_z", "load"}}


@dataclass(frozen=True)
class Airframe:
    """A vehicle class read from an airframe file (module docstring)."""

    name: str
    description: str
    source: str
    params: dict
    body: dict
    motors: Motors
    drag: Drag
    path: str = ""  #: the file it was read from (resolved)

    def quadrotor(self, **overrides) -> Quadrotor:
        """The :class:`Quadrotor` of this airframe (its inner loop's defaults, unless ``overrides`` say)."""
        b = self.body
        inertia = None
        if "inertia" in b:
            inertia = np.tile(np.asarray(b["inertia"], dtype=float), (2, 1))
        kw = dict(inertia=inertia, motors=self.motors, airframe=self.name, airframe_source=self.source, drag=self.drag)
        if "radii_of_gyration" in b:
            kw["gyration"] = tuple(float(v) for v in b["radii_of_gyration"])
        if "torque_limit" in b:
            kw["torque_limit"] = tuple(float(v) for v in b["torque_limit"])
        return Quadrotor(**{**kw, **overrides})


def airframe(name) -> Airframe:
    """The airframe ``name`` (one of :data:`AIRFRAMES`) or of the TOML file at path ``name``.

    Read afresh at every call and cached by the file's resolved path and content, so an edited file, or
    the same relative path from another directory, is never answered with an old reading."""
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str):
        raise ParameterError(f"airframe must be a name ({', '.join(AIRFRAMES)}) or the path of a .toml file; got "
                             f"{name!r}")
    path = Path(name) if name.endswith(".toml") else FOLDER / f"{name}.toml"
    if not path.is_file():
        raise ParameterError(f"unknown airframe {name!r}: the shipped ones are {AIRFRAMES}, or give the path of "
                             "a .toml file")
    path = path.resolve()
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"airframe {path}: {exc}") from None
    return _read(str(path), text)


@lru_cache(maxsize=64)
def _read(where: str, text: bytes) -> Airframe:
    """The airframe of file ``where`` whose content is ``text`` (the cache's key is both)."""
    import tomllib

    path = Path(where)
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError(f"airframe {path}: {exc}") from None
    unknown = sorted(set(data) - {"name", "description", "source", *_TABLES})
    for table, keys in _TABLES.items():
        if not isinstance(data.get(table, {}), dict):
            raise ParameterError(f"airframe {path}: [{table}] must be a table")
        unknown += [f"{table}.{k}" for k in sorted(set(data.get(table, {})) - keys)]
    if unknown:
        raise ParameterError(f"airframe {path}: unknown keys {unknown}")
    if not data.get("source"):
        raise ParameterError(f"airframe {path}: give its source (where its numbers come from)")
    for k, v in data.get("params", {}).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ParameterError(f"airframe {path}: params.{k} must be a positive number [kg]; got {v!r}")
    body = data.get("body", {})
    if "inertia" in body and "radii_of_gyration" in body:
        raise ParameterError(f"airframe {path}: give body.inertia or body.radii_of_gyration, not both")
    for k in ("inertia", "radii_of_gyration", "torque_limit"):
        if k in body:
            numbers = isinstance(body[k], list) and all(isinstance(e, (int, float)) and not isinstance(e, bool)
                                                         for e in body[k])
            v = np.asarray(body[k], dtype=float) if numbers else None
            if v is None or v.shape != (3,) or not (np.isfinite(v).all() and (v > 0).all()):
                raise ParameterError(f"airframe {path}: body.{k} must be 3 positive numbers; got {body[k]!r}")
    try:
        drag = {k: tuple(v) if isinstance(v, list) else v for k, v in data.get("drag", {}).items()}
        motors, drag = Motors(**data.get("motors", {})), Drag(**drag)
    except (TypeError, ParameterError) as exc:
        raise ParameterError(f"airframe {path}: {exc}") from None
    return Airframe(name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
                    source=str(data["source"]), params={k: float(v) for k, v in data.get("params", {}).items()},
                    body=body, motors=motors, drag=drag, path=where)
