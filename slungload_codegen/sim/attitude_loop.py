"""The rigid vehicles' inner loop on SO(3): the geometric attitude controller of Lee, Leok and
McClamroch (2010), driven by the attitude extension's sample (docs/math.md §8).

At a sample t_k the outer controller gives, per vehicle, the thrust direction ``r*`` = u_cl/|u_cl|
and its angular velocity ``ω* = S(r*) u̇_cl/|u_cl|`` from the exact u̇_cl (§8).  Between samples
the inner loop runs at its own rate on the body's attitude R and body rates Ω (an IMU):

* **Desired direction over the hold**: ``b3d(s) = exp(s S(ω*)) r*``, the thrust direction the
  exact u̇ predicts ``s`` seconds after the sample (a first-order hold on r*, not a zero-order one);
  ω* ⟂ r*, so b3d turns about the fixed axis ω* and its angular velocity stays ω*.
* **Desired attitude** (Lee et al. 2010, §III-A): ``b2d = b3d × b1c / |b3d × b1c|``,
  ``b1d = b2d × b3d``, ``R_d = [b1d b2d b3d]`` with the heading ``b1c`` = the world x axis (the heading
  does not act on the load: any fixed one will do).
* **Errors** (their eqs. 10–11): ``e_R = ½ (R_dᵀR − RᵀR_d)^∨``, ``e_Ω = Ω − RᵀR_d Ω_d`` with the
  desired body rate ``Ω_d = R_dᵀ ω*`` (the heading's own rate, about b3d, left out).
* **Moment** (their eq. 12, gains scaled by the inertia J so that ``k_R``, ``k_Ω`` are the error
  dynamics' ω_n² and 2ζω_n): ``τ = −J(k_R e_R + k_Ω e_Ω) + Ω × JΩ − J(S(Ω) RᵀR_d Ω_d − RᵀR_d Ω̇_d)``,
  with ``Ω̇_d = 0``: over a hold ω* is constant in the world and b3d turns about it, so Ω_d is
  constant (the rate of change of ω* itself would need ü_cl, which is not derived).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rotate_about", "desired_attitude", "attitude_errors", "geometric_moment", "HEADING"]

HEADING = np.array([1.0, 0.0, 0.0])  #: b1c, the desired heading (world x axis)


def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def rotate_about(w: np.ndarray, s: float, r: np.ndarray) -> np.ndarray:
    """``exp(s S(w)) r``: the vector r turned for ``s`` seconds at the angular velocity w (Rodrigues)."""
    rate = math.sqrt(float(w @ w))
    if rate * s < 1e-300:
        return r.copy()
    k = w / rate
    a = rate * s
    return r * math.cos(a) + np.cross(k, r) * math.sin(a) + k * float(k @ r) * (1.0 - math.cos(a))


def desired_attitude(b3d: np.ndarray, b1c: np.ndarray = HEADING) -> np.ndarray:
    """R_d = [b1d b2d b3d] of Lee et al. (2010) §III-A for the thrust direction b3d (unit) and heading b1c."""
    b2 = np.cross(b3d, b1c)
    b2 /= math.sqrt(float(b2 @ b2))
    return np.column_stack([np.cross(b2, b3d), b2, b3d])


def attitude_errors(R, Om, R_d, Om_d) -> tuple[np.ndarray, np.ndarray]:
    """``(e_R, e_Ω)`` of Lee et al. (2010) eqs. 10–11."""
    e_R = 0.5 * _vee(R_d.T @ R - R.T @ R_d)
    return e_R, Om - R.T @ (R_d @ Om_d)


def geometric_moment(R, Om, J, r_star, w_star, s: float, k_R: float, k_Om: float) -> np.ndarray:
    """The body moment τ (3,) [N m] of the module docstring: the attitude R, body rates Ω, principal
    inertias J (3,), the sample's r* and ω*, ``s`` seconds after the sample."""
    b3d = rotate_about(w_star, s, r_star)
    R_d = desired_attitude(b3d / math.sqrt(float(b3d @ b3d)))
    Om_d = R_d.T @ (w_star - float(w_star @ b3d) * b3d)
    e_R, e_Om = attitude_errors(R, Om, R_d, Om_d)
    ff = np.cross(Om, J * Om) - J * (np.cross(Om, R.T @ (R_d @ Om_d)))
    return -J * (k_R * e_R + k_Om * e_Om) + ff
