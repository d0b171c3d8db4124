"""CasADi written the way its users would write this model: from the math (docs/math.md), not from
our derived expressions.

The tensions by CasADi's symbolic 2x2 solve (SPEC §2); the derivatives along the flow by CasADi's
own forward AD (``jtimes`` along ż = Z(z, u), SPEC §3), for N, n_N, θ and ψ (SPEC §4); R and its
affine split by substitution and ``jacobian`` in u (SPEC §5); ū by the normal equations.  Nothing
here comes from ``derive/`` or ``generated/``: :func:`check` compares the results with our kernels.
The controller u_cl is not ported (yet): its columns stay those of ``peers.py``.
"""

from __future__ import annotations

import numpy as np

NATURAL_KERNELS = ("vector_field", "R_affine", "input_transform")


def _model():
    import casadi as ca

    z, u, P, nu = ca.SX.sym("z", 18), ca.SX.sym("u", 6), ca.SX.sym("P", 8), ca.SX.sym("nu", 6)
    m, m1, m2, l1, l2, w1, w2, g = (P[i] for i in range(8))
    p, p1, p2, v, v1, v2 = (z[3 * i:3 * i + 3] for i in range(6))
    u1, u2 = u[0:3], u[3:6]
    e3 = ca.DM([0, 0, 1])
    n1, n2 = (p1 - p) / l1, (p2 - p) / l2
    c = ca.dot(n1, n2)
    M = ca.vertcat(ca.horzcat(m / m1 + 1, c), ca.horzcat(c, m / m2 + 1))
    rhs = ca.vertcat((m / m1) * ca.dot(n1, u1) + m * ca.sumsqr(v1 - v) / l1,
                     (m / m2) * ca.dot(n2, u2) + m * ca.sumsqr(v2 - v) / l2)
    T = ca.solve(M, rhs)
    a = (T[0] * n1 + T[1] * n2) / m - g * e3
    a1 = u1 / m1 - T[0] * n1 / m1 - g * e3
    a2 = u2 / m2 - T[1] * n2 / m2 - g * e3
    Z = ca.vertcat(v, v1, v2, a, a1, a2)

    def along(f):  # d/dt f(z) along ż = Z(z, u)
        return ca.jtimes(f, z, Z)

    N = w1 * n1 + w2 * n2
    N1, normN = along(N), ca.norm_2(N)
    N2 = along(N1)
    nN = N / normN
    tauN = ca.cross(nN, N2 / normN - 2 * ca.dot(nN, N1) * N1 / normN**2)
    theta = ca.acos(c)
    d = n1 - n2
    psi = 0.5 * ca.atan2(2 * d[0] * d[1], d[0] ** 2 - d[1] ** 2)
    R = ca.vertcat((T[0] * n1 + T[1] * n2) / m, tauN, along(along(theta)), along(along(psi)))
    A_R = ca.substitute(R, u, ca.DM.zeros(6))
    B_R = ca.jacobian(R, u)
    tau = nu[1:4]
    nb = ca.vertcat(nu[0] * nN, tau - nN * ca.dot(nN, tau), nu[4], nu[5])
    ubar = ca.solve(B_R.T @ B_R, B_R.T @ (nb - A_R))
    return dict(z=z, u=u, P=P, nu=nu, Z=Z, A_R=A_R, B_R=B_R, ubar=ubar)


def natural_functions() -> dict:
    """{kernel name: (casadi.Function, input names)} in the shape of ``peers.casadi_functions``."""
    import casadi as ca

    s = _model()
    opts = {"cse": True}
    return {
        "vector_field": (ca.Function("cas_vector_field", [s["z"], s["u"], s["P"]], [s["Z"]], opts), ("z", "u", "P")),
        "R_affine": (ca.Function("cas_R_affine", [s["z"], s["P"]], [s["A_R"], s["B_R"]], opts), ("z", "P")),
        "input_transform": (ca.Function("cas_input_transform", [s["z"], s["nu"], s["P"]], [s["ubar"]], opts),
                            ("z", "nu", "P")),
    }


def check(functions, kernels, z, u, nu, P) -> float:
    """The largest relative difference between the natural port and our kernels at one state."""
    worst = 0.0
    for name, (f, names) in functions.items():
        args = {"z": z, "u": u, "nu": nu, "P": P}
        theirs = f(*[args[n] for n in names])
        theirs = theirs if isinstance(theirs, (tuple, list)) else (theirs,)
        ours = getattr(kernels, name)(*[args[n] for n in names])
        ours = ours if isinstance(ours, tuple) else (ours,)
        for a, b in zip(ours, theirs):
            b = np.array(b).reshape(a.shape)
            worst = max(worst, float(np.abs(a - b).max() / (1 + np.abs(a).max())))
    return worst
