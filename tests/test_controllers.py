"""SPEC §7: the controllers, their exact derivatives, and their Lyapunov functions."""

import numpy as np
import pytest
import reference as ref
from conftest import PAPER_P, rel_err, states, transformed_states
from hypothesis import given
from hypothesis import strategies as st
from numdiff import assert_agrees, derivative

import slungload_codegen as slc

G = slc.Gains()
GA = G.array()
TRAJ = slc.trajectories.paper()
E3 = np.array([0.0, 0.0, 1.0])


def jets_flat(t):
    return TRAJ.jets(t).reshape(15)


def subsystem_rate(kernels, x, t):
    """ẋ1 along the thrust-propelled subsystem's own flow: (v, (Uᵀn) n − g e3, ω × n); ω̇ is not needed."""
    U = kernels.thrust_propelled_terms(x, jets_flat(t), PAPER_P, GA)[0]
    n, w = x[6:9], x[9:12]
    rate = np.zeros(16)
    rate[0:3] = x[3:6]
    rate[3:6] = (U @ n) * n - PAPER_P[7] * E3
    rate[6:9] = np.cross(w, n)
    return rate


@given(transformed_states(), st.floats(0, 10))
def test_U1_U2_b1_agree_with_finite_differences_along_the_flow(kernels, x, t):
    x = x.copy()
    x[0:3] = TRAJ.position(t) + 0.5 * (x[0:3] / 3)  # within a metre or so of p*
    rate = subsystem_rate(kernels, x, t)
    terms = lambda s: kernels.thrust_propelled_terms(x + s * rate, jets_flat(t + s), PAPER_P, GA)  # noqa: E731
    U, U1, U2, b, b1 = terms(0.0)
    fd = derivative(terms, 1e-4 / (1 + np.abs(rate).max()))
    assert_agrees(U1, fd[0], what="U'")
    assert_agrees(U2, fd[1], what="U''")
    assert_agrees(b1, fd[3], what="b'")


@given(transformed_states(), st.floats(0, 10))
def test_omega_c_rate_agrees_with_finite_differences_along_the_closed_loop_flow(kernels, x, t):
    """ω̇_c, the term of τ a dropped or mis-signed piece hides in, is d/dt ω_c along the flow of ν_cl.

    ω_c depends on (p, v, n, t), ω̇_c also on ω; the flow is the subsystem's under the law itself
    (ω̇ = τ of ν_cl), advanced with the trajectory's time, against Richardson-extrapolated central
    differences within their own error bound (tests/numdiff.py; ~1e-11 of the largest term here).
    """
    x = x.copy()
    x[0:3] = TRAJ.position(t) + 0.5 * (x[0:3] / 3)
    rate = subsystem_rate(kernels, x, t)
    rate[9:12] = kernels.nu_cl(x, jets_flat(t), PAPER_P, GA)[1:4]
    n_c, w_c, w_c1 = kernels.backstepping_terms(x, jets_flat(t), PAPER_P, GA)
    U = kernels.thrust_propelled_terms(x, jets_flat(t), PAPER_P, GA)[0]
    assert np.abs(n_c - U / np.linalg.norm(U)).max() < 1e-14

    fd = derivative(lambda s: kernels.backstepping_terms(x + s * rate, jets_flat(t + s), PAPER_P, GA)[1],
                    1e-3 / (1 + np.abs(rate).max()))
    assert_agrees(w_c1, fd, what="w_c'")


@given(transformed_states(), st.floats(0, 10))
def test_nu_cl_matches_the_reference(kernels, x, t):
    nu = kernels.nu_cl(x, jets_flat(t), PAPER_P, GA)
    expected = np.concatenate([
        ref.thrust_propelled(x[0:12], TRAJ.jets(t), PAPER_P[7], ref.PAPER_GAINS),
        [ref.theta_law(x[12], x[13], ref.PAPER_GAINS), ref.psi_law(x[14], x[15], ref.PAPER_GAINS)],
    ])
    assert rel_err(nu, expected) < 1e-9


@given(states(), st.floats(0, 10))
def test_the_fused_u_cl_is_the_chain_of_g_nu_cl_and_ubar(kernels, zP, t):
    """closed_loop_input_closed_form (g, the law and ū in one CSE'd form, the law's sin(2ψ) written as
    2 d_x d_y/(d_x² + d_y²)) equals state_transform -> nu_cl -> input_transform_closed_form, with
    random parameters and every gain distinct (a sign or factor lost in sin(2ψ)'s rewriting, or a
    gain read from the wrong slot, fails here)."""
    z, P = zP
    gains = slc.Gains(**DISTINCT).array()
    jets = jets_flat(t)
    u, margin = kernels.closed_loop_input_closed_form(z, jets, P, gains)
    nu = kernels.nu_cl(kernels.state_transform(z, P), jets, P, gains)
    u_chain, margin_chain = kernels.input_transform_closed_form(z, nu, P)
    assert rel_err(u, u_chain) < 1e-10 and rel_err(margin, margin_chain) < 1e-12
    assert rel_err(kernels.closed_loop_input(z, jets, P, gains), u_chain) < 1e-10


# every gain distinct from the others (the paper has s_p = s_v = 0.6: a law that swapped them would
# pass at the paper's gains; make mutation found that one)
DISTINCT = dict(ref.PAPER_GAINS, s_p=0.45, s_v=0.8, k_p=1.3, k_v=1.9, beta=0.07, k_a=2.6, k_d=2.2, k_Vp=90.0,
                k_Vd=230.0, k_theta=1.4, k_omega_theta=2.5, k_psi=1.7, k_omega_psi=1.6)


@given(transformed_states(), st.floats(0, 10))
def test_nu_cl_matches_the_reference_with_every_gain_distinct(kernels, x, t):
    gains = slc.Gains(**DISTINCT)
    nu = kernels.nu_cl(x, jets_flat(t), PAPER_P, gains.array())
    expected = np.concatenate([
        ref.thrust_propelled(x[0:12], TRAJ.jets(t), PAPER_P[7], DISTINCT),
        [ref.theta_law(x[12], x[13], DISTINCT), ref.psi_law(x[14], x[15], DISTINCT)],
    ])
    assert rel_err(nu, expected) < 1e-9


def test_gains_are_runtime_inputs(kernels):
    x = np.concatenate([[0.1, 0, 0.5], [0, 0, 0], [0, 0, 1], [0, 0, 0], [0.4, 0.0, 0.2, 0.0]])
    a = kernels.nu_cl(x, jets_flat(0.0), PAPER_P, GA)
    b = kernels.nu_cl(x, jets_flat(0.0), PAPER_P, slc.Gains(k_theta=2.0).array())
    assert a[4] != b[4] and a[0] == b[0]


def V_theta(th, w, g=G):
    c, ts = np.pi / 4, g.theta_star
    return g.k_theta * (-(ts / c) * np.log(th / ts) - ((c - ts) / c) * np.log((c - th) / (c - ts))) + 0.5 * w**2


def V_psi(ps, w, g=G):
    return g.k_psi * (1 - np.cos(2 * ps)) / 2 + 0.5 * w**2


@pytest.fixture(scope="module")
def paper_run():
    ctrl = slc.PaperController(slc.Params(), backend="c")
    return slc.simulate(ctrl, slc.paper_initial_state(), t_final=10.0, dt=0.005, method="rk4")


def test_lyapunov_functions_do_not_increase(paper_run):
    x = paper_run.x
    for V in (V_theta(x[:, 12], x[:, 13]), V_psi(x[:, 14], x[:, 15])):
        assert V[0] > 0.05
        assert np.all(np.diff(V) <= 1e-9 * V[0]), np.diff(V).max()
        assert V[-1] < 1e-4 * V[0]


def test_lyapunov_derivative_is_minus_damping_times_rate_squared():
    """dV/dθ·ω_θ + ω_θ τ_θ = −k_ωθ ω_θ² for the law of SPEC §7 (and likewise for ψ)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        th, w = rng.uniform(0.05, 0.74), rng.normal()
        h = 1e-6
        dVdth = (V_theta(th + h, 0) - V_theta(th - h, 0)) / (2 * h)
        vdot = dVdth * w + w * ref.theta_law(th, w, ref.PAPER_GAINS)
        assert abs(vdot + G.k_omega_theta * w**2) < 1e-6


# --- the backstepping law, checked against its own Lyapunov argument ------------------------------
# Independent of SPEC's term-by-term text for ω̇_c and τ (and of tests/reference.py): with
#   W = V(e_p, e_v) + k_Vp (1 − nᵀn_c) + (k_Vd/2) |ω − Π(n) ω_c|²,
# the thrust-propelled subsystem ė_p = e_v, ė_v = T n − γ, ṅ = ω × n, ω̇ = τ under the law gives
#   Ẇ = V̇_DI − k_Vp k_a |n × n_c|² − k_Vd k_d |ω − Π(n) ω_c|²,
# where V̇_DI = ∂V/∂e_p·e_v + ∂V/∂e_v·u_DI is the bounded double integrator's own decrease: the
# (k_Vp/k_Vd) S(n) n_c term of τ cancels the cross term −k_Vp (ω − ω_c)ᵀ S(n) n_c that 1 − nᵀn_c
# produces, and τ must contain the exact ω̇_c.  A sign flip or a dropped term anywhere in
# ω_c, ω̇_c or τ leaves a residual of the size of that term.
def _sat(s, x):
    return s * x / np.sqrt(s**2 + x**2)


def _dsat(s, x):
    return s**3 / (s**2 + x**2) ** 1.5


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _backstepping_W(x, t, g=G, grav=PAPER_P[7]):
    """W of the comment above, from SPEC §7's definitions of V, U, n_c, ω_nc, b and ω_c only."""
    jets = TRAJ.jets(t)
    p, v, n, w = x[0:3], x[3:6], x[6:9], x[9:12]
    e_p, e_v = p - jets[0], v - jets[1]
    gamma = grav * E3 + jets[2]
    u_di = -g.k_p * _sat(g.s_p, e_p) - g.k_v * _sat(g.s_v, e_v)
    U = u_di + gamma
    T = U @ n
    de_v = T * n - gamma
    U1 = -g.k_p * _dsat(g.s_p, e_p) * e_v - g.k_v * _dsat(g.s_v, e_v) * de_v + jets[3]
    V = np.sum(g.k_p * (g.s_p * np.sqrt(e_p**2 + g.s_p**2) - g.s_p**2) + g.beta * _sat(g.s_p, e_p)
               * _sat(g.s_v, e_v) + 0.5 * e_v**2)
    dV_dep = g.k_p * g.s_p * e_p / np.sqrt(e_p**2 + g.s_p**2) + g.beta * _dsat(g.s_p, e_p) * _sat(g.s_v, e_v)
    dV_dev = g.beta * _sat(g.s_p, e_p) * _dsat(g.s_v, e_v) + e_v
    nU = np.linalg.norm(U)
    n_c = U / nU
    w_nc = np.cross(n_c, U1) / nU
    b = np.cross(dV_dev, n)
    w_c = w_nc - g.k_a * np.cross(n_c, n) + (nU / g.k_Vp) * b
    e_w = w - (w_c - n * (n @ w_c))
    W = V + g.k_Vp * (1 - n @ n_c) + 0.5 * g.k_Vd * e_w @ e_w
    Wdot = dV_dep @ e_v + dV_dev @ u_di - g.k_Vp * g.k_a * np.sum(np.cross(n, n_c) ** 2) - g.k_Vd * g.k_d * e_w @ e_w
    return W, Wdot


@pytest.mark.parametrize("seed", range(6))
def test_backstepping_lyapunov_derivative_matches_its_closed_form(kernels, seed):
    rng = np.random.default_rng(seed)
    for _ in range(5):
        t = rng.uniform(0, 10)
        n = rng.normal(size=3) + [0, 0, 3]
        n /= np.linalg.norm(n)
        w = rng.normal(size=3)
        w -= n * (n @ w)  # ω is the angular velocity of n: ω ⊥ n
        x = np.concatenate([TRAJ.position(t) + 0.4 * rng.normal(size=3), TRAJ.jets(t)[1] + 0.4 * rng.normal(size=3),
                            n, w, [0.4, 0.1, 0.3, -0.2]])
        nu = kernels.nu_cl(x, jets_flat(t), PAPER_P, GA)
        T, tau = nu[0], nu[1:4]
        rate = np.zeros(16)
        rate[0:3], rate[3:6] = x[3:6], T * n - PAPER_P[7] * E3
        rate[6:9], rate[9:12] = np.cross(w, n), tau

        def dW(h):
            return (_backstepping_W(x + h * rate, t + h)[0] - _backstepping_W(x - h * rate, t - h)[0]) / (2 * h)

        measured = (4 * dW(1e-4) - dW(2e-4)) / 3  # Richardson: O(h⁴)
        W, expected = _backstepping_W(x, t)
        scale = 1 + abs(expected) + G.k_Vd * np.abs(tau).max()
        assert abs(measured - expected) < 1e-7 * scale, (measured, expected)
