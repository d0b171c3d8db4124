"""Hybrid cables: the model of each cable mode, and the re-tightening impulse (SPEC §11).

A cable is *taut* (its constraint |p_i − p| = l_i active, tension T_i >= 0) or *slack* (no force,
|p_i − p| < l_i).  The four modes are one expression with the mode flags σ = (σ1, σ2) ∈ {0, 1}² as
inputs: the tensions solve

    [ σ1 (m/m1 + 1) + (1 − σ1)        σ1 σ2 c            ] [T1/m]   [ σ1 s1 ]
    [       σ1 σ2 c             σ2 (m/m2 + 1) + (1 − σ2) ] [T2/m] = [ σ2 s2 ]

(s_i the right-hand sides of SPEC §2 with external forces), so that a slack cable's row reads
T_i = 0 and the taut ones are SPEC §2's system restricted to them:

* σ = (1, 1): both taut, the model of SPEC §2 (``forced_vector_field``);
* σ = (0, 1) / (1, 0): cable 1 / cable 2 slack: that vehicle flies free, the load hangs from the
  other, (m/m_j + 1) T_j = m s_j;
* σ = (0, 0): free flight, a = F/m − g e3, a_i = (u_i + F_i)/m_i − g e3.

The impulse of a re-tightening is the same matrix: with G_i v = n_iᵀ(v_i − v) the cables' rates of
stretch, impulses J_i along the cables (J_i n_i on the load, −J_i n_i on vehicle i) change them by
−W J/m, so the impulse that takes G v to the targets b on the cables of σ solves
W J = m σ∘(G v − b).  It is inelastic along the cable for b_i = 0, has restitution e for
b_i = −e n_iᵀ(v_i − v), and conserves momentum (the J_i are internal).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .model import model
from .symbols import E3, TARGET, TAUT, f_load, f_veh1, f_veh2, grav, m, u1, u2, v, v1, v2

__all__ = ["CableModes", "cable_modes"]


class CableModes:
    """The expressions of the module docstring.

    Attributes
    ----------
    T : sympy.Matrix
        Tensions (T1, T2) [N] in the mode σ, with external forces.
    Z : sympy.Matrix
        The vector field (18) in the mode σ, with ``intermediates`` (T_i/m) named.
    intermediates : tuple of (Symbol, Expr)
        ``T1_per_m``, ``T2_per_m``.
    z_after, J : sympy.Matrix
        The state after the impulse (18: positions kept) and the impulses (J1, J2) [N s].
    """

    def __init__(self) -> None:
        M = model()
        s1, s2 = TAUT.symbols
        b = sp.Matrix(TARGET.symbols)
        k1, k2 = M.mass_ratios
        n1, n2 = M.n1, M.n2
        c = M.c
        W11, W22, W12 = s1 * (k1 + 1) + (1 - s1), s2 * (k2 + 1) + (1 - s2), s1 * s2 * c
        det = W11 * W22 - W12**2

        def solve(r1, r2):  # W y = (r1, r2) by adjugate/determinant
            return (W22 * r1 - W12 * r2) / det, (W11 * r2 - W12 * r1) / det

        fs1, fs2 = M.forced_rhs
        tau1, tau2 = solve(s1 * fs1, s2 * fs2)
        self.T = sp.Matrix([m * tau1, m * tau2])
        ts1, ts2 = sp.symbols("T1_per_m T2_per_m", real=True)
        self.intermediates = ((ts1, tau1), (ts2, tau2))
        g1, g2 = ts1 * n1, ts2 * n2
        self.Z = sp.Matrix.vstack(
            M.zd,
            g1 + g2 + f_load / m - grav * E3,
            M.inv_m[0] * (u1 + f_veh1) - k1 * g1 - grav * E3,
            M.inv_m[1] * (u2 + f_veh2) - k2 * g2 - grav * E3,
        )

        # the impulse: W (J/m) = σ∘(G v − b), G_i v = n_iᵀ(v_i − v)
        G1 = (n1.T * (v1 - v))[0]
        G2 = (n2.T * (v2 - v))[0]
        j1, j2 = solve(s1 * (G1 - b[0]), s2 * (G2 - b[1]))  # J_i / m
        self.J = sp.Matrix([m * j1, m * j2])
        va = v + j1 * n1 + j2 * n2
        v1a = v1 - k1 * j1 * n1
        v2a = v2 - k2 * j2 * n2
        self.z_after = sp.Matrix.vstack(M.zk, va, v1a, v2a)


@cache
def cable_modes() -> CableModes:
    """The hybrid cables' expressions, built once per process."""
    return CableModes()
