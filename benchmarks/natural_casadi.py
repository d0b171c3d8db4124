"""CasADi written the way its users would write this model: from the math (docs/math.md), not from
our derived expressions.

The tensions by CasADi's symbolic 2x2 solve (SPEC §2); the derivatives along the flow by CasADi's
own forward AD (``jtimes`` along ż = Z(z, u), SPEC §3), for N, n_N, θ and ψ (SPEC §4); R and its
affine split by substitution and ``jacobian`` in u (SPEC §5).  ū two ways: by the normal equations of
B_R (``ubar_normal``), and in the closed form of docs/math.md §5 (``ubar``, the stronger: tensions from
the load rows, the cable accelerations from a 4x4 ``solve`` whose rows are CasADi's AD of τ_N, θ and
ψ twice along the cables' motion, the forces from the vehicle equation).  Nothing
here comes from ``derive/`` or ``generated/``: :func:`check` compares the results with our kernels.
The controller (SPEC §7) is ported the same way: U^(1) and the rate of omega_c are CasADi's AD of
U and omega_c along the thrust-propelled subsystem's flow, and g(z) takes theta', psi', omega_N from
AD along the positions' rates.
"""

from __future__ import annotations

import numpy as np

NATURAL_KERNELS = ("vector_field", "R_affine", "input_transform", "closed_loop_input")


def _model():
    import casadi as ca

    z, u, P, nu = ca.SX.sym("z", 18), ca.SX.sym("u", 6), ca.SX.sym("P", 8), ca.SX.sym("nu", 6)
    jets, gains = ca.SX.sym("jets", 15), ca.SX.sym("gains", 15)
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
    ubar_normal = ca.solve(B_R.T @ B_R, B_R.T @ (nb - A_R))
    ubar = _ubar_closed(z, nu, P)

    # g(z) = (p, v, n_N, omega_N, theta, theta', psi, psi') (SPEC §6), first derivatives by AD
    Zk = ca.vertcat(v, v1, v2, ca.DM.zeros(9))  # the positions' rates (the velocities' do not enter)

    def first(f):
        return ca.jtimes(f, z, Zk)

    omegaN = ca.cross(nN, first(N) / normN)
    x = ca.vertcat(p, v, nN, omegaN, theta, first(theta), psi, first(psi))
    xs = ca.SX.sym("x", 16)  # the law on symbols (AD needs them), then at x = g(z)
    law = ca.substitute(_law(xs, jets, gains, g), xs, x)
    ucl, ucl_normal = ca.substitute(ubar, nu, law), ca.substitute(ubar_normal, nu, law)
    return dict(z=z, u=u, P=P, nu=nu, jets=jets, gains=gains, Z=Z, A_R=A_R, B_R=B_R, ubar=ubar,
                ubar_normal=ubar_normal, ucl=ucl, ucl_normal=ucl_normal)


def _ubar_closed(z, nu, P):
    """ū in the closed form of docs/math.md §5, written from the math with CasADi's AD."""
    import casadi as ca

    m, m1, m2, l1, l2, w1, w2, g = (P[i] for i in range(8))
    p, p1, p2, v, v1, v2 = (z[3 * i:3 * i + 3] for i in range(6))
    e3 = ca.DM([0, 0, 1])
    # the cables' directions as free symbols q, their rates qd and accelerations qdd
    q, qd, qdd = ca.SX.sym("q", 6), ca.SX.sym("qd", 6), ca.SX.sym("qdd", 6)
    n1, n2 = q[0:3], q[3:6]
    N = w1 * n1 + w2 * n2
    nN = N / ca.norm_2(N)
    omegaN = ca.cross(nN, ca.jtimes(N, q, qd)) / ca.norm_2(N)
    qq, qqd = ca.vertcat(q, qd), ca.vertcat(qd, qdd)
    tauN = ca.jtimes(omegaN, qq, qqd)  # d/dt omega_N along the cables' motion
    theta = ca.acos(ca.dot(n1, n2))
    d = n1 - n2
    psi = 0.5 * ca.atan2(2 * d[0] * d[1], d[0] ** 2 - d[1] ** 2)
    theta2 = ca.jtimes(ca.jtimes(theta, q, qd), qq, qqd)
    psi2 = ca.jtimes(ca.jtimes(psi, q, qd), qq, qqd)
    a = ca.cross(n1, n2)  # normal to the cable plane
    b = ca.cross(N, a)
    rows = ca.vertcat(ca.dot(a, tauN), theta2, ca.dot(b, tauN), psi2)
    # n̈_i = γ_i (n_i × a) + β_i a − |ṅ_i|² n_i keeps n_iᵀn̈_i = −|ṅ_i|² on the manifold
    gb = ca.SX.sym("gb", 4)
    ddn = [gb[i] * ca.cross(n, a) + gb[2 + i] * a - ca.sumsqr(qd[3 * i:3 * i + 3]) * n for i, n in enumerate((n1, n2))]
    rows = ca.substitute(rows, qdd, ca.vertcat(*ddn))
    tau = nu[1:4]
    target = ca.vertcat(ca.dot(a, tau), nu[4], ca.dot(b, tau), nu[5])
    M, r0 = ca.jacobian(rows, gb), ca.substitute(rows, gb, ca.DM.zeros(4))
    sol = ca.solve(M, target - r0)
    ddn = [ca.substitute(x, gb, sol) for x in ddn]
    # tensions from the load rows, the load's acceleration, the forces from the vehicle equation
    T1, T2 = m * nu[0] * w1 / ca.norm_2(N), m * nu[0] * w2 / ca.norm_2(N)
    acc = nu[0] * nN - g * e3
    u1 = m1 * (l1 * ddn[0] + acc + g * e3) + T1 * n1
    u2 = m2 * (l2 * ddn[1] + acc + g * e3) + T2 * n2
    at = ca.vertcat((p1 - p) / l1, (p2 - p) / l2, (v1 - v) / l1, (v2 - v) / l2)
    return ca.substitute(ca.vertcat(u1, u2), ca.vertcat(q, qd), at)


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
        "input_transform_normal": (ca.Function("cas_input_transform_normal", [s["z"], s["nu"], s["P"]],
                                               [s["ubar_normal"]], opts), ("z", "nu", "P")),
        "closed_loop_input": (ca.Function("cas_closed_loop_input", [s["z"], s["jets"], s["P"], s["gains"]], [s["ucl"]],
                                          opts), ("z", "jets", "P", "gains")),
    }


def check(functions, kernels, z, u, nu, P, jets=None, gains=None) -> float:
    """The largest relative difference between the natural port and our kernels at one state."""
    worst = 0.0
    for name, (f, names) in functions.items():
        args = {"z": z, "u": u, "nu": nu, "P": P, "jets": jets, "gains": gains}
        if any(args[n] is None for n in names):
            continue
        theirs = f(*[args[n] for n in names])
        theirs = theirs if isinstance(theirs, (tuple, list)) else (theirs,)
        ours = getattr(kernels, name.removesuffix("_normal"))(*[args[n] for n in names])
        ours = ours if isinstance(ours, tuple) else (ours,)
        for a, b in zip(ours, theirs):
            b = np.array(b).reshape(a.shape)
            worst = max(worst, float(np.abs(a - b).max() / (1 + np.abs(a).max())))
    return worst


def _law(x, jets, gains, grav):
    """nu_cl(t, x) of SPEC §7, with U^(1) and omega_c^(1) by CasADi's AD along the subsystem's flow."""
    import casadi as ca

    th_s, k_th, k_wth, k_ps, k_wps, kp, kv, sp_, sv, beta, ka, kd, kVp, kVd = (gains[i] for i in range(14))
    p, v, n, w = x[0:3], x[3:6], x[6:9], x[9:12]
    theta, w_theta, psi, w_psi = x[12], x[13], x[14], x[15]
    e3 = ca.DM([0, 0, 1])
    tau_theta = -k_th * (theta - th_s) / (theta * (ca.pi / 4 - theta)) - k_wth * w_theta
    tau_psi = -k_ps * ca.sin(2 * psi) - k_wps * w_psi
    pd = [jets[3 * k:3 * k + 3] for k in range(5)]

    def sat(s, e):
        return s * e / ca.sqrt(s**2 + e**2)

    e_p, e_v = p - pd[0], v - pd[1]
    U = -kp * sat(sp_, e_p) - kv * sat(sv, e_v) + grav * e3 + pd[2]
    T = ca.dot(U, n)
    V = ca.sum1(kp * (sp_ * ca.sqrt(e_p**2 + sp_**2) - sp_**2) + beta * sat(sp_, e_p) * sat(sv, e_v) + e_v**2 / 2)
    b = ca.cross(ca.gradient(V, v), n)
    # the subsystem's flow on s = (p, v, n, and the jets): omega enters only through the rate of n
    s = ca.vertcat(p, v, n, pd[0], pd[1], pd[2], pd[3])
    s_dot = ca.vertcat(v, T * n - grav * e3, ca.cross(w, n), pd[1], pd[2], pd[3], pd[4])
    U1 = ca.jtimes(U, s, s_dot)
    nU = ca.norm_2(U)
    n_c = U / nU
    w_c = ca.cross(n_c, U1) / nU - ka * ca.cross(n_c, n) + (nU / kVp) * b
    w_c1 = ca.jtimes(w_c, s, s_dot)  # the exact rate of omega_c: it depends on omega (through n), not on tau
    inner = w_c1 + ca.dot(w_c, n) * ca.cross(n, w_c) - kd * (w - w_c) + (kVp / kVd) * ca.cross(n, n_c)
    tau = inner - n * ca.dot(n, inner)
    return ca.vertcat(T, tau, tau_theta, tau_psi)
