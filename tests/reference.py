"""An independent, hand-written NumPy implementation of SPEC §2–7 and §9.

Nothing here comes from derive/ or generated/: the derivatives along the flow
are written out by hand (chain rule on n1, n2), ū uses ``numpy.linalg.lstsq``,
and the controllers follow SPEC §7 line by line with hand-derived U⁽¹⁾, U⁽²⁾, ḃ.
It serves as the oracle the generated kernels are checked against.
Single states only (1-D arrays); clarity over speed.
"""

from __future__ import annotations

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])
PAPER_P = np.array([0.5, 1.4, 2.0, 0.5, 0.7, 0.4, 0.6, 9.81])


def S(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def split(z):
    return z[0:3], z[3:6], z[6:9], z[9:12], z[12:15], z[15:18]


def tensions(z, u, P):
    m, m1, m2, l1, l2, w1, w2, g = P
    p, p1, p2, v, v1, v2 = split(z)
    n1, n2 = (p1 - p) / l1, (p2 - p) / l2
    c = n1 @ n2
    M = np.array([[m / m1 + 1, c], [c, m / m2 + 1]])
    rhs = np.array(
        [
            m / m1 * n1 @ u[:3] + m * (v1 - v) @ (v1 - v) / l1,
            m / m2 * n2 @ u[3:] + m * (v2 - v) @ (v2 - v) / l2,
        ]
    )
    return np.linalg.solve(M, rhs)


def vector_field(z, u, P):
    m, m1, m2, l1, l2, w1, w2, g = P
    p, p1, p2, v, v1, v2 = split(z)
    n1, n2 = (p1 - p) / l1, (p2 - p) / l2
    T1, T2 = tensions(z, u, P)
    a = (T1 * n1 + T2 * n2) / m - g * E3
    a1 = u[:3] / m1 - T1 * n1 / m1 - g * E3
    a2 = u[3:] / m2 - T2 * n2 / m2 - g * E3
    return np.concatenate([v, v1, v2, a, a1, a2])


def cable_jets(z, u, P):
    """n_i, ṅ_i, n̈_i along ż = Z(z, u)."""
    m, m1, m2, l1, l2, w1, w2, g = P
    p, p1, p2, v, v1, v2 = split(z)
    acc = vector_field(z, u, P)[9:]
    a, a1, a2 = acc[0:3], acc[3:6], acc[6:9]
    return (
        ((p1 - p) / l1, (p2 - p) / l2),
        ((v1 - v) / l1, (v2 - v) / l2),
        ((a1 - a) / l1, (a2 - a) / l2),
    )


def N_jets(z, u, P):
    w1, w2 = P[5], P[6]
    (n1, n2), (d1, d2), (dd1, dd2) = cable_jets(z, u, P)
    return w1 * n1 + w2 * n2, w1 * d1 + w2 * d2, w1 * dd1 + w2 * dd2


def nN_jets(z, u, P):
    """n_N, ω_N, τ_N (SPEC §3)."""
    N, Nd, Ndd = N_jets(z, u, P)
    r = np.linalg.norm(N)
    n = N / r
    omega = S(n) @ Nd / r
    tau = S(n) @ (Ndd / r - 2 * (n @ Nd) * Nd / r**2)
    return n, omega, tau


def theta_jets(z, u, P):
    (n1, n2), (d1, d2), (dd1, dd2) = cable_jets(z, u, P)
    c = n1 @ n2
    cd = d1 @ n2 + n1 @ d2
    cdd = dd1 @ n2 + 2 * d1 @ d2 + n1 @ dd2
    th = np.arccos(c)
    thd = -cd / np.sin(th)
    thdd = -(cdd + np.cos(th) * thd**2) / np.sin(th)
    return th, thd, thdd


def psi_jets(z, u, P):
    (n1, n2), (d1, d2), (dd1, dd2) = cable_jets(z, u, P)
    d, dd, ddd = n1 - n2, d1 - d2, dd1 - dd2
    phi = np.arctan2(d[1], d[0])
    psi = (phi + np.pi / 2) % np.pi - np.pi / 2  # heading modulo π, in [−π/2, π/2)
    if psi == -np.pi / 2:
        psi = np.pi / 2
    rho2 = d[0] ** 2 + d[1] ** 2
    cross = d[0] * dd[1] - d[1] * dd[0]
    psid = cross / rho2
    psidd = (d[0] * ddd[1] - d[1] * ddd[0]) / rho2 - 2 * (d[0] * dd[0] + d[1] * dd[1]) * cross / rho2**2
    return psi, psid, psidd


def R(z, u, P):
    m = P[0]
    (n1, n2), _, _ = cable_jets(z, u, P)
    T1, T2 = tensions(z, u, P)
    return np.concatenate(
        [(T1 * n1 + T2 * n2) / m, nN_jets(z, u, P)[2], [theta_jets(z, u, P)[2]], [psi_jets(z, u, P)[2]]]
    )


def R_affine(z, P):
    A = R(z, np.zeros(6), P)
    B = np.column_stack([R(z, e, P) - A for e in np.eye(6)])
    return A, B


def nu_bar(z, nu, P):
    n = nN_jets(z, np.zeros(6), P)[0]
    tau = nu[1:4]
    return np.concatenate([nu[0] * n, tau - n * (n @ tau), nu[4:6]])


def input_transform(z, nu, P):
    A, B = R_affine(z, P)
    return np.linalg.lstsq(B, nu_bar(z, nu, P) - A, rcond=None)[0]


def state_transform(z, P):
    zero = np.zeros(6)
    n, omega, _ = nN_jets(z, zero, P)
    th, thd, _ = theta_jets(z, zero, P)
    ps, psd, _ = psi_jets(z, zero, P)
    return np.concatenate([z[0:3], z[9:12], n, omega, [th, thd, ps, psd]])


def in_domain(z, P):
    """SPEC §4: |δ| > 0, 0 < θ < π/4, n_iᵀe3 > 0, n1ᵀn2 > 0."""
    (n1, n2), _, _ = cable_jets(z, np.zeros(6), P)
    d = n1 - n2
    th = np.arccos(np.clip(n1 @ n2, -1, 1))
    return bool(np.hypot(d[0], d[1]) > 0 and 0 < th < np.pi / 4 and n1[2] > 0 and n2[2] > 0 and n1 @ n2 > 0)


# ---------------------------------------------------------------------------
# Controllers (SPEC §7), hand-derived derivatives
# ---------------------------------------------------------------------------
PAPER_GAINS = dict(
    k_r=2.5,
    theta_star=np.pi / 6,
    k_theta=1.1**2,
    k_omega_theta=2 * 1 * 1.1,
    k_psi=1.2**2,
    k_omega_psi=2 * 0.8 * 1.2,
    k_p=1.5,
    k_v=np.sqrt(2) * np.sqrt(1.5),
    s_p=0.6,
    s_v=0.6,
    beta=0.1,
    k_a=3.0,
    k_d=np.sqrt(2) * np.sqrt(3),
    k_Vp=100.0,
    k_Vd=200.0,
)


def paper_jets(t):
    w1, w2 = np.pi / 5, np.pi / 2.5
    out = np.zeros((6, 3))
    for k in range(6):
        # d^k/dt^k of cos(w t) is w^k cos(w t + k π/2); likewise for sin
        out[k, 0] = 2 * w1**k * np.cos(w1 * t + k * np.pi / 2)
        out[k, 1] = 2 * w1**k * np.sin(w1 * t + k * np.pi / 2)
        out[k, 2] = 0.3 * w2**k * np.sin(w2 * t + k * np.pi / 2)
    out[0, 2] += 0.5
    return out


def _sat(s, x):
    """σ_s(x) and its first two derivatives, element-wise."""
    r = np.sqrt(s * s + x * x)
    return s * x / r, s**3 / r**3, -3 * s**3 * x / r**5


def thrust_propelled(x1, jets, g, G):
    """ν1 = (T, τ) of SPEC §7 with U⁽¹⁾, U⁽²⁾, ḃ worked out by hand."""
    p, v, n, w = x1[0:3], x1[3:6], x1[6:9], x1[9:12]
    kp, kv, sp_, sv, beta = G["k_p"], G["k_v"], G["s_p"], G["s_v"], G["beta"]
    ka, kd, kVp, kVd = G["k_a"], G["k_d"], G["k_Vp"], G["k_Vd"]
    ep, ev = p - jets[0], v - jets[1]
    gam, gam1, gam2 = g * E3 + jets[2], jets[3], jets[4]
    sp0, sp1, sp2 = _sat(sp_, ep)
    sv0, sv1, sv2 = _sat(sv, ev)
    U = -kp * sp0 - kv * sv0 + gam
    T = U @ n
    nd = np.cross(w, n)
    ep1 = ev
    ev1 = T * n - gam
    U1 = -kp * sp1 * ep1 - kv * sv1 * ev1 + gam1
    T1 = U1 @ n + U @ nd
    ev2 = T1 * n + T * nd - gam1
    U2 = -kp * (sp2 * ep1**2 + sp1 * ev1) - kv * (sv2 * ev1**2 + sv1 * ev2) + gam2
    # ∂V/∂e_v = β σ_sp(e_p) σ'_sv(e_v) + e_v
    dV = beta * sp0 * sv1 + ev
    dV1 = beta * (sp1 * ep1 * sv1 + sp0 * sv2 * ev1) + ev1
    b = np.cross(dV, n)
    b1 = np.cross(dV1, n) + np.cross(dV, nd)
    nU = np.linalg.norm(U)
    nc = U / nU
    w_nc = S(nc) @ U1 / nU
    wc = w_nc - ka * S(nc) @ n + nU / kVp * b
    tau_nc = S(nc) @ (U2 / nU - 2 * (U1 @ U) * U1 / nU**3)
    wc1 = (
        tau_nc
        - ka * S(S(w_nc) @ nc) @ n
        - ka * S(nc) @ S(w) @ n
        + (U @ U1) / (nU * kVp) * b
        + nU / kVp * b1
    )
    Pi = np.eye(3) - np.outer(n, n)
    tau = Pi @ (wc1 + (wc @ n) * S(n) @ wc - kd * (w - wc) + kVp / kVd * S(n) @ nc)
    return np.concatenate([[T], tau])


def theta_law(th, wth, G):
    return -G["k_theta"] * (th - G["theta_star"]) / (th * (np.pi / 4 - th)) - G["k_omega_theta"] * wth


def psi_law(ps, wps, G):
    return -G["k_psi"] * np.sin(2 * ps) - G["k_omega_psi"] * wps


def closed_loop_input(t, z, P, G=PAPER_GAINS, jets_fn=paper_jets):
    x = state_transform(z, P)
    nu = np.concatenate(
        [thrust_propelled(x[0:12], jets_fn(t)[:5], P[7], G), [theta_law(x[12], x[13], G)], [psi_law(x[14], x[15], G)]]
    )
    return input_transform(z, nu, P)


def paper_initial_state(P=PAPER_P):
    def nvec(a, b):
        return np.array([np.cos(b) * np.sin(a), np.sin(b), np.cos(a) * np.cos(b)])

    l1, l2 = P[3], P[4]
    z = np.zeros(18)
    z[3:6] = l1 * nvec(0.1, 0.15)
    z[6:9] = l2 * nvec(-0.1, -0.15)
    return z


def project(z, P):
    l1, l2 = P[3], P[4]
    z = z.copy()
    p, v = z[0:3], z[9:12]
    for i, l in ((0, l1), (1, l2)):
        pi, vi = z[3 + 3 * i : 6 + 3 * i], z[12 + 3 * i : 15 + 3 * i]
        r = np.linalg.norm(pi - p)
        n = (pi - p) / r
        z[3 + 3 * i : 6 + 3 * i] = p + l * n
        z[12 + 3 * i : 15 + 3 * i] = v + (l / r) * ((vi - v) - n * (n @ (vi - v)))
    return z


def simulate_euler(z0, P=PAPER_P, t_final=10.0, dt=0.01, G=PAPER_GAINS):
    """The companion's scheme: z ← project(z + dt Z(z, u_cl(t, z)))."""
    n = int(round(t_final / dt))
    Z = np.zeros((n + 1, 18))
    U = np.zeros((n + 1, 6))
    Tn = np.zeros((n + 1, 2))
    Z[0] = z0
    for k in range(n + 1):
        U[k] = closed_loop_input(k * dt, Z[k], P, G)
        Tn[k] = tensions(Z[k], U[k], P)
        if k < n:
            Z[k + 1] = project(Z[k] + dt * vector_field(Z[k], U[k], P), P)
    return np.arange(n + 1) * dt, Z, U, Tn


# ---------------------------------------------------------------------------
# Attitude extension (SPEC §8), with u̇_cl by Richardson-extrapolated central differences
# ---------------------------------------------------------------------------
def closed_loop_rate(t, z, zdot, P, G=PAPER_GAINS, h=1e-3):
    """d/dt u_cl(t, z(t)) along ż = zdot, by finite differences (the companion files' way, refined)."""
    return closed_loop_rate_estimate(t, z, zdot, P, G, h).value


def closed_loop_rate_estimate(t, z, zdot, P, G=PAPER_GAINS, h=1e-3):
    """u̇_cl as above with the difference's own error bound (numdiff.derivative: R(h/2), |R(h) − R(h/2)|)."""
    from numdiff import derivative

    return derivative(lambda s: closed_loop_input(t + s, z + s * zdot, P, G), h)


def attitude_law(t, zbar, P, G=PAPER_GAINS, h=1e-3):
    """(U1, U2, ω_r1, ω_r2), u_cl, r* of SPEC §8, and a bound on the first's error (max norm).

    Only ω_ri reads u̇_cl, through S(r_i*) u̇_cl,i/|u_cl,i|: its error is at most u̇_cl's bound over |u_cl,i|."""
    z, r = zbar[:18], (zbar[18:21], zbar[21:24])
    u = closed_loop_input(t, z, P, G)
    (n1, n2), _, _ = cable_jets(z, np.zeros(6), P)
    U = [n @ u[3 * i : 3 * i + 3] / (n @ r[i]) for i, n in enumerate((n1, n2))]
    forces = np.concatenate([U[0] * r[0], U[1] * r[1]])
    udot = closed_loop_rate_estimate(t, z, vector_field(z, forces, P), P, G, h)
    w, rs, error = [], [], 0.0
    for i in range(2):
        ui, udi = u[3 * i : 3 * i + 3], udot.value[3 * i : 3 * i + 3]
        r_star = ui / np.linalg.norm(ui)
        w.append(np.cross(r_star, udi) / np.linalg.norm(ui) + G["k_r"] * np.cross(r[i], r_star))
        rs.append(r_star)
        error = max(error, udot.error / np.linalg.norm(ui))
    return np.concatenate([U, w[0], w[1]]), u, np.concatenate(rs), error


def simulate_attitude_euler(zbar0, P=PAPER_P, t_final=10.0, dt=0.01, G=PAPER_GAINS):
    """The companion's scheme: z ← project(z + dt Z(z, (U1 r1, U2 r2))), r_i ← normalise(r_i + dt ω_ri × r_i)."""
    n = int(round(t_final / dt))
    ZB = np.zeros((n + 1, 24))
    V = np.zeros((n + 1, 8))
    Tn = np.zeros((n + 1, 2))
    ZB[0] = zbar0
    for k in range(n + 1):
        zb = ZB[k]
        V[k] = attitude_law(k * dt, zb, P, G)[0]
        forces = np.concatenate([V[k, 0] * zb[18:21], V[k, 1] * zb[21:24]])
        Tn[k] = tensions(zb[:18], forces, P)
        if k < n:
            z = project(zb[:18] + dt * vector_field(zb[:18], forces, P), P)
            r = [zb[18:21] + dt * np.cross(V[k, 2:5], zb[18:21]), zb[21:24] + dt * np.cross(V[k, 5:8], zb[21:24])]
            ZB[k + 1] = np.concatenate([z, r[0] / np.linalg.norm(r[0]), r[1] / np.linalg.norm(r[1])])
    return np.arange(n + 1) * dt, ZB, V, Tn
