"""Rotors and motors of a rigid vehicle (``Quadrotor(motors=Motors(...))``): the mixer, the motor
speed lag and the wrench the rotors make.

Four rotors in the "+" layout of the MuJoCo plant's bodies (rotor 1 at +x, 2 at +y, 3 at −x, 4 at
−y, ``arm`` from the centre; 1 and 3 spin one way, 2 and 4 the other), each with thrust
f_j = k_f ω_j² along the body z axis and drag torque ±k_m ω_j² about it:

    U = f1 + f2 + f3 + f4,   τx = arm (f2 − f4),   τy = arm (f3 − f1),   τz = (k_m/k_f)(f1 − f2 + f3 − f4)

* **Mixer** (:meth:`Motors.mix`): the rotor thrusts that make a wanted (U, τ), the inverse of the
  map above, clipped to ``[k_f ω_min², k_f ω_max²]``, and their speed commands ω_cmd = √(f/k_f).
* **Motors** (:meth:`Motors.step`): each speed follows its command with the first-order lag
  τ_m ω̇ = ω_cmd − ω, solved exactly over a step (ω ← ω_cmd + (ω − ω_cmd) e^{−h/τ_m}).
* **Wrench** (:meth:`Motors.wrench`): the (U, τ) the rotors make at their actual speeds; the
  plant applies it.

The defaults are a generic airframe for the paper's 1.4 kg and 2 kg vehicles: 10-inch propellers
(k_f = 8.5e-6 N/(rad/s)², k_m = 1.4e-7 N m/(rad/s)², of the order the RotorPy and Crazyflie-style
motor identifications give for that propeller class, scaled), a 30 ms motor time constant and speeds
of 50 to 1300 rad/s (57 N of thrust per vehicle at most).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["Motors"]


@dataclass(frozen=True)
class Motors:
    """The rotors and motors of a vehicle (module docstring)."""

    k_f: float = 8.5e-6
    k_m: float = 1.4e-7
    tau: float = 0.03
    omega_min: float = 50.0
    omega_max: float = 1300.0
    arm: float = 0.18

    def __post_init__(self):
        for name in ("k_f", "k_m", "tau", "omega_max", "arm"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"Motors.{name} must be a positive number; got {v!r}")
        if (isinstance(self.omega_min, bool) or not isinstance(self.omega_min, (int, float))
                or not 0 <= self.omega_min < self.omega_max):
            raise ParameterError(f"Motors.omega_min must be in [0, omega_max), a number of rad/s; got {self.omega_min!r}")
        top = float(self.omega_max) * float(self.omega_max)
        if not math.isfinite(self.k_f * top) or not math.isfinite(self.k_m * top):
            raise ParameterError(f"Motors: a rotor's most thrust k_f omega_max^2 (and torque k_m omega_max^2) must be "
                                 f"finite; got omega_max = {self.omega_max!r} rad/s with k_f = {self.k_f!r}, "
                                 f"k_m = {self.k_m!r}")

    @property
    def allocation(self) -> np.ndarray:
        """The 4 × 4 map from rotor thrusts (f1..f4) to (U, τx, τy, τz)."""
        a, c = self.arm, self.k_m / self.k_f
        return np.array([[1.0, 1.0, 1.0, 1.0], [0.0, a, 0.0, -a], [-a, 0.0, a, 0.0], [c, -c, c, -c]])

    def mix(self, U: float, tau) -> np.ndarray:
        """The speed commands ω_cmd (4,) [rad/s] for the wrench (U, τ), the thrusts clipped to the
        rotors' range."""
        f = np.linalg.solve(self.allocation, np.concatenate([[U], np.asarray(tau, dtype=float)]))
        f = np.clip(f, self.k_f * self.omega_min**2, self.k_f * self.omega_max**2)
        return np.sqrt(f / self.k_f)

    def step(self, omega: np.ndarray, command: np.ndarray, h: float) -> np.ndarray:
        """The speeds after ``h`` seconds of the first-order lag towards ``command`` (exact)."""
        return command + (omega - command) * math.exp(-h / self.tau)

    def wrench(self, omega: np.ndarray) -> np.ndarray:
        """(U, τx, τy, τz) the rotors make at the speeds ``omega``."""
        return self.allocation @ (self.k_f * np.asarray(omega, dtype=float) ** 2)

    def hover(self, thrust: float) -> np.ndarray:
        """The speeds of a hover at total thrust ``thrust`` [N] (no torque)."""
        return self.mix(thrust, np.zeros(3))
