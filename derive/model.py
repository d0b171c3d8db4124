"""The slung-load model: cable directions, tensions and the vector field (SPEC §2).

Reads top to bottom: kinematics → tensions → accelerations → input-affine split.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .symbols import E3, INPUT, STATE, grav, l1, l2, m, m1, m2, p, p1, p2, u1, u2, v, v1, v2

__all__ = ["Model", "model"]


class Model:
    """Symbolic model of SPEC §2 with the parameters kept as symbols.

    Attributes
    ----------
    zk, zd : sympy.Matrix
        Kinematic state ``(p, p1, p2)`` and dynamic state ``(v, v1, v2)``.
    n1, n2 : sympy.Matrix
        Cable directions ``n_i = (p_i − p)/l_i`` (paper eq. 4; unit on the manifold).
    T : sympy.Matrix
        Tensions ``(T1, T2)`` (SPEC §2), affine in ``u``.
    Zd : sympy.Matrix
        Accelerations ``(a, a1, a2)``.
    A_d, B : sympy.Matrix
        Input-affine split ``Z_d = A_d(z) + B(z_k) u``; ``B`` depends on ``z_k`` only.
    A, Bfull : sympy.Matrix
        The split of the whole field ``Z = A(z) + [0; B] u`` (18 and 18×6).
    """

    def __init__(self) -> None:
        self.z = sp.Matrix(STATE.symbols)
        self.u = sp.Matrix(INPUT.symbols)
        self.zk = sp.Matrix.vstack(p, p1, p2)
        self.zd = sp.Matrix.vstack(v, v1, v2)

        # --- kinematics -------------------------------------------------------
        self.n1 = (p1 - p) / l1
        self.n2 = (p2 - p) / l2
        self.c = (self.n1.T * self.n2)[0]  # cosine of the angle between the cables

        # --- tensions (SPEC §2): M_T [T1 T2]ᵀ = rhs, solved by adjugate/determinant
        M11, M22, M12 = m / m1 + 1, m / m2 + 1, self.c
        rhs1 = (m / m1) * (self.n1.T * u1)[0] + m * ((v1 - v).T * (v1 - v))[0] / l1
        rhs2 = (m / m2) * (self.n2.T * u2)[0] + m * ((v2 - v).T * (v2 - v))[0] / l2
        det = M11 * M22 - M12**2
        self.T = sp.Matrix([(M22 * rhs1 - M12 * rhs2) / det, (M11 * rhs2 - M12 * rhs1) / det])

        # --- accelerations ----------------------------------------------------
        T1, T2 = self.T
        a = (T1 * self.n1 + T2 * self.n2) / m - grav * E3
        a1 = u1 / m1 - T1 * self.n1 / m1 - grav * E3
        a2 = u2 / m2 - T2 * self.n2 / m2 - grav * E3
        self.Zd = sp.Matrix.vstack(a, a1, a2)
        self.Z = sp.Matrix.vstack(self.zd, self.Zd)

        # --- input-affine split (exact: Zd is affine in u) ---------------------
        zero_u = {s: 0 for s in self.u}
        self.B = self.Zd.jacobian(self.u)
        self.A_d = self.Zd.subs(zero_u)
        self.A = sp.Matrix.vstack(self.zd, self.A_d)
        self.Bfull = sp.Matrix.vstack(sp.zeros(9, 6), self.B)
        self.T_A = self.T.subs(zero_u)
        self.T_B = self.T.jacobian(self.u)


@cache
def model() -> Model:
    """The model, built once per process."""
    return Model()
