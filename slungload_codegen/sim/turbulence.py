"""Wind: Dryden turbulence in the MIL-HDBK-1797 form, and the linear drag it acts through.

:class:`Dryden` is a seeded, reproducible gust velocity w(t) = (u, v, w) [m/s] in the world frame
(u along x, v along y, w vertical), the output of the MIL-HDBK-1797 shaping filters driven by white
noise (low-altitude model, h below 1000 ft), with the spatial frequencies taken at the airspeed V:

    H_u(s) = σ_u √(2 L_u / (π V)) / (1 + (L_u / V) s)
    H_v(s) = σ_v √(2 L_v / (π V)) (1 + 2√3 (L_v / V) s) / (1 + 2 (L_v / V) s)²
    H_w(s) = σ_w √(2 L_w / (π V)) (1 + 2√3 (L_w / V) s) / (1 + 2 (L_w / V) s)²

with, h the altitude in feet, 2 L_w = h, L_u = 2 L_v = h / (0.177 + 0.000823 h)^1.2, σ_w = 0.1 W20 and
σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4, W20 the wind speed at 20 ft: 15 kt (light), 30 kt
(moderate) or 45 kt (severe).  Each filter is sampled exactly (its state's transition and noise
covariance over a step, Van Loan's method), so the sequence has the filter's stationary statistics
at any step: one-sided PSD S(f) = 2π |H(j 2π f)|², variance σ² (tested against both).

:class:`Drag` is linear in the velocity relative to the air, as RotorPy models rotor drag:
F = −D_i (v_i − w) on each vehicle and on the load, D_i = diag(c_xy_i, c_xy_i, c_z_i).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arrays import as_numbers
from ..errors import ParameterError

__all__ = ["Dryden", "Drag", "INTENSITIES", "RANGES", "GRID_MEMORY_LIMIT", "ROTOR_DRAG_K_D", "ROTOR_DRAG_K_Z", "dryden_scales",
           "rotor_drag"]

KNOT, FOOT = 0.514444, 0.3048  # m/s, m
# Where the model's numbers are meaningful and its filters stay well conditioned in float64: the
# altitude is clipped to 10..1000 ft anyway; below 0.1 m/s of airspeed the lengths' time constants L/V
# pass hours and the filters' covariances lose definiteness (1e-10 m/s: Cholesky fails); the step is
# that of the filters' samples (linear between), from a microsecond to a second.
RANGES = {"altitude": (1e-3, 1e4), "airspeed": (0.1, 1e3), "step": (1e-6, 1.0)}
UNITS = {"altitude": "[m]", "airspeed": "[m/s]", "step": "[s]"}
GRID_MEMORY_LIMIT = 4 * 2**30  # the most memory the filters' sample grid may take (bytes)
_BYTES_PER_SAMPLE = (3 + 5 + 5) * 8  # a sample's output, noise and state
INTENSITIES = {"light": 15.0, "moderate": 30.0, "severe": 45.0}  #: W20 [kt], MIL-HDBK-1797 low altitude


def dryden_scales(altitude: float, intensity: str) -> tuple[np.ndarray, np.ndarray]:
    """``(sigma, L)``: the standard deviations [m/s] and the lengths L_u, L_v, L_w [m] of the
    low-altitude model (module docstring) at ``altitude`` [m] (clipped to 10..1000 ft)."""
    if intensity not in INTENSITIES:
        raise ParameterError(f"turbulence intensity must be one of {tuple(INTENSITIES)}; got {intensity!r}")
    h = min(max(altitude / FOOT, 10.0), 1000.0)
    f = 0.177 + 0.000823 * h
    sigma_w = 0.1 * INTENSITIES[intensity] * KNOT
    sigma_uv = sigma_w / f**0.4
    L_u = h / f**1.2 * FOOT
    return np.array([sigma_uv, sigma_uv, sigma_w]), np.array([L_u, L_u / 2, h / 2 * FOOT])


def _filter(sigma: float, L: float, V: float, first_order: bool):
    """(A, B, C) of one shaping filter in controllable form, driven by white noise of intensity π (so
    that its output's variance is σ² and its one-sided PSD 2π |H(j 2π f)|²; B carries the √π)."""
    k = sigma * math.sqrt(2 * L / (math.pi * V))
    if first_order:  # k / (1 + a s), a = L/V
        a = L / V
        return np.array([[-1 / a]]), np.array([[math.sqrt(math.pi)]]), np.array([[k / a]])
    a, b = 2 * L / V, 2 * math.sqrt(3) * L / V  # k (1 + b s) / (1 + a s)^2
    A = np.array([[0.0, 1.0], [-1 / a**2, -2 / a]])
    return A, np.array([[0.0], [math.sqrt(math.pi)]]), np.array([[k / a**2, k * b / a**2]])


def _discrete(A, B, h):
    """The exact transition Φ = e^{Ah} and noise covariance Q = ∫₀ʰ e^{Aτ} B Bᵀ e^{Aᵀτ} dτ (Van Loan)."""
    from scipy.linalg import expm

    n = len(A)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
    E = expm(M * h)
    Phi = E[n:, n:].T
    return Phi, Phi @ E[:n, n:]


@dataclass(frozen=True)
class Dryden:
    """Dryden turbulence (module docstring) of ``intensity`` at ``altitude`` [m] and airspeed
    ``airspeed`` [m/s], seeded by ``seed``; ``mean`` (3,) a steady wind [m/s] it rides on; its filters
    sampled every ``step`` [s].

    Examples
    --------
    >>> w = Dryden("light", seed=1).velocities(np.arange(0, 1, 0.01))
    >>> w.shape
    (100, 3)
    """

    intensity: str = "light"
    altitude: float = 10.0
    airspeed: float = 3.0
    seed: int = 0
    mean: tuple = (0.0, 0.0, 0.0)
    step: float = 0.01

    def __post_init__(self):
        dryden_scales(self.altitude, self.intensity)  # names a wrong intensity
        for name, (lo, hi) in RANGES.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not lo <= v <= hi:
                raise ParameterError(f"Dryden.{name} must be a number in [{lo:g}, {hi:g}] {UNITS[name]}; got {v!r}")
        if isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError(f"Dryden.seed must be an integer >= 0; got {self.seed!r}")
        m = as_numbers(self.mean)
        if m is None or m.shape != (3,) or not np.isfinite(m).all():
            raise ParameterError(f"Dryden.mean must be a finite (3,) wind velocity [m/s]; got {self.mean!r}")

    def velocities(self, t) -> np.ndarray:
        """The wind velocity (len(t), 3) [m/s] at the times ``t`` [s] (>= 0): one realization, the
        filters sampled every ``step`` seconds from their stationary distribution at t = 0 and
        interpolated linearly between, so that the same seed gives the same wind whatever times are
        asked for (a plant of any step sees the same gusts)."""
        t = np.asarray(t, dtype=float)
        if t.size and (not np.isfinite(t).all() or t.min() < 0):
            raise ParameterError("Dryden.velocities needs finite times >= 0")
        n = math.ceil((t.max() if t.size else 0.0) / self.step) + 2
        if n * _BYTES_PER_SAMPLE > GRID_MEMORY_LIMIT:
            raise ParameterError(f"Dryden.velocities up to t = {t.max():g} s every step = {self.step:g} s is {n:.4g} "
                                 f"samples of the filters, {n * _BYTES_PER_SAMPLE / 2**30:.3g} GiB, more than "
                                 f"GRID_MEMORY_LIMIT = {GRID_MEMORY_LIMIT / 2**30:g} GiB: use a larger step")
        sigma, L = dryden_scales(self.altitude, self.intensity)
        blocks = [_filter(sigma[j], L[j], self.airspeed, first_order=j == 0) for j in range(3)]
        A, B, C = (_block_diag([b[i] for b in blocks]) for i in range(3))
        Phi, Q = _discrete(A, B, self.step)
        rng = np.random.default_rng(self.seed)
        x = np.linalg.cholesky(_stationary(A, B)) @ rng.standard_normal(len(A))
        G = np.linalg.cholesky(Q)
        noise = rng.standard_normal((n, len(A))) @ G.T
        grid = np.empty((n, 3))
        for k in range(n):
            grid[k] = C @ x
            x = Phi @ x + noise[k]
        times = np.arange(n) * self.step
        out = np.stack([np.interp(t, times, grid[:, j]) for j in range(3)], axis=-1)
        return out + np.asarray(self.mean, dtype=float)

    def psd(self, f) -> np.ndarray:
        """The analytic one-sided PSD (len(f), 3) [(m/s)²/Hz] of (u, v, w): 2π |H(j 2π f)|²."""
        sigma, L = dryden_scales(self.altitude, self.intensity)
        s = 2j * math.pi * np.asarray(f, dtype=float)
        out = []
        for j in range(3):
            A, B, C = _filter(sigma[j], L[j], self.airspeed, first_order=j == 0)
            H = np.array([(C @ np.linalg.solve(sk * np.eye(len(A)) - A, B))[0, 0] for sk in s]) / math.sqrt(math.pi)
            out.append(2 * math.pi * np.abs(H) ** 2)
        return np.stack(out, axis=1)

    def variances(self) -> np.ndarray:
        """The stationary variances of (u, v, w): σ_u², σ_v², σ_w²."""
        sigma, L = dryden_scales(self.altitude, self.intensity)
        out = []
        for j in range(3):
            A, B, C = _filter(sigma[j], L[j], self.airspeed, first_order=j == 0)
            out.append(float((C @ _stationary(A, B) @ C.T)[0, 0]))
        return np.array(out)


def _block_diag(mats) -> np.ndarray:
    rows, cols = sum(m.shape[0] for m in mats), sum(m.shape[1] for m in mats)
    out, r, c = np.zeros((rows, cols)), 0, 0
    for m in mats:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r, c = r + m.shape[0], c + m.shape[1]
    return out


def _stationary(A, B) -> np.ndarray:
    """The stationary covariance P of ẋ = A x + B n (unit white noise): A P + P Aᵀ + B Bᵀ = 0."""
    from scipy.linalg import solve_continuous_lyapunov

    return solve_continuous_lyapunov(A, -B @ B.T)


# RotorPy's rotor drag (spencerfolk/rotorpy, rotorpy/vehicles/hummingbird_params.py): per rad/s of the
# four rotors' summed speed, k_d = 1.19e-4 N s/m in the rotor plane and k_z = 2.32e-4 N s/m along the axis
ROTOR_DRAG_K_D, ROTOR_DRAG_K_Z = 1.19e-4, 2.32e-4


@dataclass(frozen=True)
class Drag:
    """Linear drag F = −D_i (v_i − w) on vehicle i (D_i = diag(c_xy_i, c_xy_i, c_z_i) [N s/m]) and on the
    load (``load`` [N s/m], isotropic), w the air's velocity; ``c_xy`` and ``c_z`` are one number for both
    vehicles or one per vehicle.

    The defaults are RotorPy's rotor-drag rule (``ROTOR_DRAG_K_D``, ``ROTOR_DRAG_K_Z`` per rad/s of the
    summed rotor speed) at the generic airframe's own hover: each vehicle holds its weight and its share
    w_i of the load, (m_i + w_i m) g = 15.70 N and 22.56 N, on four rotors of k_f = 8.5e-6 N/(rad/s)², so
    its rotors turn at 2718 and 3259 rad/s in all: c_xy = (0.323, 0.388), c_z = (0.631, 0.756) N s/m.
    The load's 0.05 N s/m is our choice (a small body's parasitic drag)."""

    c_xy: object = (0.3234, 0.3878)
    c_z: object = (0.6305, 0.7560)
    load: float = 0.05

    def __post_init__(self):
        for name in ("c_xy", "c_z", "load"):
            v = as_numbers(getattr(self, name))
            ok = v is not None and v.shape in (((), (2,)) if name != "load" else ((),))
            if not ok or not (np.isfinite(v).all() and (v >= 0).all()):
                what = "a finite number >= 0" if name == "load" else "a finite number >= 0, or one per vehicle"
                raise ParameterError(f"Drag.{name} must be {what} [N s/m]; got {getattr(self, name)!r}")

    def vehicle(self, i: int) -> np.ndarray:
        """D_i's diagonal (c_xy_i, c_xy_i, c_z_i) of vehicle i (0 or 1)."""
        c_xy = np.broadcast_to(np.asarray(self.c_xy, dtype=float), (2,))[i]
        c_z = np.broadcast_to(np.asarray(self.c_z, dtype=float), (2,))[i]
        return np.array([c_xy, c_xy, c_z])

    def forces(self, z: np.ndarray, wind: np.ndarray) -> np.ndarray:
        """The drag forces (F, F1, F2) (9,) on the load and the vehicles at state ``z`` in the wind
        velocity ``wind`` (3,)."""
        return np.concatenate([-float(self.load) * (z[9:12] - wind), -self.vehicle(0) * (z[12:15] - wind),
                               -self.vehicle(1) * (z[15:18] - wind)])

    def record(self) -> dict:
        """What the provenance keeps of it (one number or one per vehicle, as given)."""
        def plain(v):
            a = np.asarray(v, dtype=float)
            return a.tolist() if a.ndim else float(a)

        return {"c_xy": plain(self.c_xy), "c_z": plain(self.c_z), "load": float(self.load)}


def rotor_drag(m_i: float, share_N: float, k_f: float, g: float = 9.81) -> tuple[float, float]:
    """(c_xy, c_z) [N s/m] of RotorPy's rule for a vehicle of mass ``m_i`` [kg] that also carries
    ``share_N`` [N] of the load, on four rotors of thrust constant ``k_f``: k_d and k_z times the summed hover
    speed 4 sqrt((m_i g + share) / (4 k_f))."""
    speed = 4 * math.sqrt((m_i * g + share_N) / (4 * k_f))
    return ROTOR_DRAG_K_D * speed, ROTOR_DRAG_K_Z * speed
