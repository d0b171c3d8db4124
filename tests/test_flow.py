"""SPEC §3: f⁽¹⁾, f⁽²⁾ = A_f + B_f u, ω_f and τ_f agree with finite differences along the flow.

Along ż = Z(z, u) the kinematic state follows z_k(t) = z_k + t z_d + ½ t² ż_d + O(t³)
and z_d(t) = z_d + t ż_d + O(t²); first and second derivatives at t = 0 depend only on
that jet, so central differences along it converge to the exact values at O(h²), O(h⁴) after one Richardson step;
each is compared within the difference's own error bound (tests/numdiff.py).
"""

import numpy as np
import reference as ref
from conftest import INPUTS, rel_err, states
from hypothesis import given
from numdiff import assert_agrees, derivative, second_derivative

H1, H2 = 1e-4, 1e-3  # first and second differences (the second's rounding grows as 1/h²)


def curve(z, zdot, s):
    out = z.copy()
    out[:9] = z[:9] + s * z[9:] + 0.5 * s * s * zdot[9:]
    out[9:] = z[9:] + s * zdot[9:]
    return out


def d1(f, z, zdot):
    """First derivative along the flow's 2-jet, with its own error bound (tests/numdiff.py)."""
    return derivative(lambda s: f(curve(z, zdot, s)), H1)


def d2(f, z, zdot):
    return second_derivative(lambda s: f(curve(z, zdot, s)), H2)


@given(states(), INPUTS)
def test_N_flow(kernels, zP, u):
    z, P = zP
    zdot = kernels.vector_field(z, u, P)
    N, N1, A_N, B_N = kernels.N_flow(z, P)
    fN = lambda s: kernels.N_flow(s, P)[0]  # noqa: E731
    assert_agrees(N1, d1(fN, z, zdot), what="N1")
    N2 = A_N + B_N @ u
    assert_agrees(N2, d2(fN, z, zdot), what="N2")


@given(states(), INPUTS)
def test_n_N_omega_N_tau_N(kernels, zP, u):
    z, P = zP
    zdot = kernels.vector_field(z, u, P)
    n, omega, A_n, B_n = kernels.n_N_flow(z, P)
    assert abs(n @ n - 1) < 1e-12 and abs(omega @ n) < 1e-12
    fn = lambda s: kernels.n_N_flow(s, P)[0]  # noqa: E731
    fw = lambda s: kernels.n_N_flow(s, P)[1]  # noqa: E731
    ndot = np.cross(omega, n)
    assert_agrees(ndot, d1(fn, z, zdot), what="ndot")
    tau = kernels.tau_N(z, u, P)
    assert rel_err(tau, A_n + B_n @ u) < 1e-12
    assert_agrees(tau, d1(fw, z, zdot), what="tau")
    # n_N⁽²⁾ = τ × n + ω × (ω × n), by the second difference
    n2 = np.cross(tau, n) + np.cross(omega, ndot)
    assert_agrees(n2, d2(fn, z, zdot), what="n2")


@given(states(), INPUTS)
def test_theta_flow(kernels, zP, u):
    z, P = zP
    zdot = kernels.vector_field(z, u, P)
    th, th1, A, B = kernels.theta_flow(z, P)
    f = lambda s: kernels.theta_flow(s, P)[0]  # noqa: E731
    assert_agrees(th1, d1(f, z, zdot), what="th1")
    th2 = A + B @ u
    assert_agrees(th2, d2(f, z, zdot), what="th2")
    r = ref.theta_jets(z, u, P)
    assert rel_err([th, th1, th2], r) < 1e-9


@given(states(), INPUTS)
def test_psi_flow(kernels, zP, u):
    z, P = zP
    zdot = kernels.vector_field(z, u, P)
    ps, ps1, A, B = kernels.psi_flow(z, P)
    f = lambda s: kernels.psi_flow(s, P)[0]  # noqa: E731
    assert_agrees(ps1, d1(f, z, zdot), what="ps1")
    ps2 = A + B @ u
    assert_agrees(ps2, d2(f, z, zdot), what="ps2")
    r = ref.psi_jets(z, u, P)
    assert rel_err([ps, ps1, ps2], r) < 1e-9


@given(states(), INPUTS)
def test_n_N_matches_reference(kernels, zP, u):
    z, P = zP
    n, omega, A_n, B_n = kernels.n_N_flow(z, P)
    rn, rw, rt = ref.nN_jets(z, u, P)
    assert rel_err(n, rn) < 1e-9 and rel_err(omega, rw) < 1e-9 and rel_err(A_n + B_n @ u, rt) < 1e-9


def test_lie_forward_is_the_lie_derivative():
    """derive.flow.lie_forward (forward mode over the CSE'd graph, used for the controller's U⁽¹⁾,
    U⁽²⁾, ḃ) equals D expr · rates, here on an expression whose subexpressions repeat, and twice."""
    import sympy as sp
    from derive.flow import lie, lie_forward

    a, b, c, da, db, dc = sp.symbols("a b c da db dc", real=True)
    r = sp.sqrt(a**2 + b**2 + 1)
    e = sp.Matrix([a * b / r, sp.atan2(b, a) * r + sp.exp(c * r), c / (r * (1 - a / r))])
    coords, rates = sp.Matrix([a, b, c]), sp.Matrix([da, db, dc])
    # a second derivative along a flow that depends on the state: rates' own rates are chained through
    flow = sp.Matrix([b * c, -a, a * b])
    rng = np.random.default_rng(5)
    for ours, exact in ((lie_forward(e, coords, rates), lie(e, coords, rates)),
                        (lie_forward(lie_forward(e, coords, flow), coords, flow), lie(lie(e, coords, flow), coords, flow))):
        f, g = (sp.lambdify([a, b, c, da, db, dc], m, "numpy") for m in (ours, exact))
        for _ in range(20):
            v = rng.uniform(0.2, 0.9, 6)
            np.testing.assert_allclose(np.asarray(f(*v), float), np.asarray(g(*v), float), rtol=1e-12, atol=1e-12)
