"""The slung-load model: cable directions, tensions and the vector field (SPEC §2).

Reads top to bottom: kinematics → tensions → accelerations → input-affine split.

Expression hygiene: every quantity of SPEC §2–6 depends on the positions only
through the cable directions ``n_i = (p_i − p)/l_i``, and on the velocities
through ``ṅ_i = (v_i − v)/l_i``.  So the model names both as symbols
(``n1_x``, …, ``nd2_z``) with their definitions in :attr:`Model.definitions`,
and the derivative operator of :mod:`derive.flow` knows their rates:
``d/dt n_i = ṅ_i`` and ``d/dt ṅ_i = n̈_i = (a_i − a)/l_i``.  That is the chain
rule, exactly; it keeps the derivatives in 12 variables instead of 18, and the
emitter computes each direction once.  (The tensions use ``|v_i − v|²/l_i``
directly, which keeps Z itself free of ``ṅ_i``.)
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .symbols import (
    E3,
    INPUT,
    STATE,
    f_load,
    f_veh1,
    f_veh2,
    grav,
    l1,
    l2,
    m,
    m1,
    m2,
    p,
    p1,
    p2,
    u1,
    u2,
    v,
    v1,
    v2,
    vec3,
)

__all__ = ["Model", "model"]


class Model:
    """Symbolic model of SPEC §2 with the parameters kept as symbols.

    Attributes
    ----------
    zk, zd : sympy.Matrix
        Kinematic state ``(p, p1, p2)`` and dynamic state ``(v, v1, v2)``.
    n1, n2, nd1, nd2 : sympy.Matrix
        Symbols for the cable directions ``n_i = (p_i − p)/l_i`` (paper eq. 4; unit on the
        manifold) and their rates ``ṅ_i = (v_i − v)/l_i``.
    ndd1, ndd2 : sympy.Matrix
        Symbols for the cable accelerations ``n̈_i``, which the input transformation solves for
        (derive/transforms.py); ``n̈_i = (a_i − a)/l_i`` along the flow.
    definitions : list of (Symbol, Expr)
        What those symbols stand for, in terms of z and P, in evaluation order.
    T : sympy.Matrix
        Tensions ``(T1, T2)`` (SPEC §2), affine in ``u``.
    Z : sympy.Matrix
        The vector field ``(v, v1, v2, a, a1, a2)``.
    A, Bfull : sympy.Matrix
        Its input-affine split ``Z = A(z) + Bfull(z_k) u`` (18 and 18×6; Bfull's first 9 rows are 0).
    kin, kin_rates : sympy.Matrix
        Kinematic variables ``(p, p1, p2, n1, n2)`` and their rates ``(v, v1, v2, ṅ1, ṅ2)``.
    dyn, dyn_A, dyn_B : sympy.Matrix
        Rate variables ``(v, v1, v2, ṅ1, ṅ2)`` and their rates ``dyn_A + dyn_B u``
        (``d/dt ṅ_i = n̈_i = (a_i − a)/l_i``).
    """

    def __init__(self) -> None:
        self.z = sp.Matrix(STATE.symbols)
        self.u = sp.Matrix(INPUT.symbols)
        self.zk = sp.Matrix.vstack(p, p1, p2)
        self.zd = sp.Matrix.vstack(v, v1, v2)

        # --- kinematics: cable directions and their rates, as named intermediates ---
        self.n1, self.n2 = vec3("n1"), vec3("n2")
        self.nd1, self.nd2 = vec3("nd1"), vec3("nd2")
        self.ndd1, self.ndd2 = vec3("ndd1"), vec3("ndd2")  # n̈_i, unknowns of the input transformation
        inv_l1, inv_l2, inv_m1, inv_m2 = sp.symbols("inv_l1 inv_l2 inv_m1 inv_m2", positive=True)
        k1, k2 = sp.symbols("k1 k2", positive=True)  # mass ratios m/m_i
        self.definitions = [(inv_l1, 1 / l1), (inv_l2, 1 / l2), (inv_m1, 1 / m1), (inv_m2, 1 / m2),
                            (k1, m * inv_m1), (k2, m * inv_m2)]
        for sym, pos, inv in ((self.n1, p1, inv_l1), (self.n2, p2, inv_l2)):
            self.definitions += [(sym[j], inv * (pos[j] - p[j])) for j in range(3)]
        for sym, vel, inv in ((self.nd1, v1, inv_l1), (self.nd2, v2, inv_l2)):
            self.definitions += [(sym[j], inv * (vel[j] - v[j])) for j in range(3)]
        n1, n2, nd1, nd2 = self.n1, self.n2, self.nd1, self.nd2
        self.c = (n1.T * n2)[0]  # cosine of the angle between the cables

        # --- tensions (SPEC §2): M_T [T1 T2]ᵀ = rhs, by adjugate/determinant ---------
        # Divided by m: M_T (T/m) = s with s_i = n_iᵀu_i/m_i + |v_i − v|²/l_i.
        M11, M22, M12 = k1 + 1, k2 + 1, self.c
        s1 = inv_m1 * (n1.T * u1)[0] + inv_l1 * ((v1 - v).T * (v1 - v))[0]
        s2 = inv_m2 * (n2.T * u2)[0] + inv_l2 * ((v2 - v).T * (v2 - v))[0]
        det = M11 * M22 - M12**2
        tau1, tau2 = (M22 * s1 - M12 * s2) / det, (M11 * s2 - M12 * s1) / det  # T_i / m
        self.T = sp.Matrix([m * tau1, m * tau2])

        # --- accelerations ------------------------------------------------------------
        def accelerations(t1, t2):
            f1, f2 = t1 * n1, t2 * n2  # T_i n_i / m
            return sp.Matrix.vstack(
                f1 + f2 - grav * E3,  # a = (T1 n1 + T2 n2)/m − g e3
                inv_m1 * u1 - k1 * f1 - grav * E3,  # a1 = u1/m1 − T1 n1/m1 − g e3
                inv_m2 * u2 - k2 * f2 - grav * E3,
            )

        self.Zd = accelerations(tau1, tau2)
        a, a1, a2 = self.Zd[0:3, 0], self.Zd[3:6, 0], self.Zd[6:9, 0]
        self.Z = sp.Matrix.vstack(self.zd, self.Zd)
        # The same field with T_i/m as named intermediates, for emission: the code computes each
        # T_i/m once and each T_i n_i/m once (derivations use the expanded self.Z).
        ts1, ts2 = sp.symbols("T1_per_m T2_per_m", real=True)
        self.tension_intermediates = ((ts1, tau1), (ts2, tau2))
        self.Z_emit = sp.Matrix.vstack(self.zd, accelerations(ts1, ts2))

        # --- the same model under external forces F (load), F1, F2 (vehicles) ------------
        # Keeping the flow tangent to the manifold: (m/m_i + 1) T_i + c T_j
        #   = (m/m_i) n_iᵀ(u_i + F_i) + m|v_i − v|²/l_i − n_iᵀF.  Not used by the controller.
        fs1 = inv_m1 * (n1.T * (u1 + f_veh1))[0] + inv_l1 * ((v1 - v).T * (v1 - v))[0] - (n1.T * f_load)[0] / m
        fs2 = inv_m2 * (n2.T * (u2 + f_veh2))[0] + inv_l2 * ((v2 - v).T * (v2 - v))[0] - (n2.T * f_load)[0] / m
        self.forced_rhs, self.mass_ratios, self.inv_m = (fs1, fs2), (k1, k2), (inv_m1, inv_m2)
        ftau1, ftau2 = (M22 * fs1 - M12 * fs2) / det, (M11 * fs2 - M12 * fs1) / det
        self.T_forced = sp.Matrix([m * ftau1, m * ftau2])
        self.forced_intermediates = ((ts1, ftau1), (ts2, ftau2))
        g1, g2 = ts1 * n1, ts2 * n2
        self.Z_forced_emit = sp.Matrix.vstack(
            self.zd,
            g1 + g2 + f_load / m - grav * E3,
            inv_m1 * (u1 + f_veh1) - k1 * g1 - grav * E3,
            inv_m2 * (u2 + f_veh2) - k2 * g2 - grav * E3,
        )
        ndd1 = (a1 - a) / l1  # gravity cancels
        ndd2 = (a2 - a) / l2

        # --- input-affine split (exact: everything is affine in u) ---------------------
        zero_u = {s: 0 for s in self.u}
        self.B = self.Zd.jacobian(self.u)
        self.A_d = self.Zd.xreplace(zero_u)
        self.A = sp.Matrix.vstack(self.zd, self.A_d)
        self.Bfull = sp.Matrix.vstack(sp.zeros(9, 6), self.B)
        self.T_A = self.T.xreplace(zero_u)
        self.T_B = self.T.jacobian(self.u)

        # --- the variables the flow operator differentiates, and their rates ----------
        self.kin = sp.Matrix.vstack(self.zk, n1, n2)
        self.kin_rates = sp.Matrix.vstack(self.zd, nd1, nd2)
        self.dyn = sp.Matrix.vstack(self.zd, nd1, nd2)
        accel = sp.Matrix.vstack(self.Zd, ndd1, ndd2)
        self.dyn_A = accel.xreplace(zero_u)
        self.dyn_B = accel.jacobian(self.u)

    def expand(self, expr):
        """``expr`` with the named intermediates replaced by their definitions (in z and P)."""
        for sym, value in reversed(self.definitions):
            expr = expr.xreplace({sym: value})
        return expr


@cache
def model() -> Model:
    """The model, built once per process."""
    return Model()
