"""SPEC §7: the controllers, their exact derivatives, and their Lyapunov functions."""

import numpy as np
import pytest
import reference as ref
from conftest import PAPER_P, rel_err, transformed_states
from hypothesis import given
from hypothesis import strategies as st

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
    h = 1e-5
    rate = subsystem_rate(kernels, x, t)
    terms = lambda s: kernels.thrust_propelled_terms(x + s * rate, jets_flat(t + s), PAPER_P, GA)  # noqa: E731
    U, U1, U2, b, b1 = terms(0.0)
    plus, minus = terms(h), terms(-h)
    fd = [(p - m) / (2 * h) for p, m in zip(plus, minus)]
    assert np.abs(fd[0] - U1).max() < 1e-6 * (1 + np.abs(U1).max())
    assert np.abs(fd[1] - U2).max() < 1e-6 * (1 + np.abs(U2).max())
    assert np.abs(fd[3] - b1).max() < 1e-6 * (1 + np.abs(b1).max())


@given(transformed_states(), st.floats(0, 10))
def test_nu_cl_matches_the_reference(kernels, x, t):
    nu = kernels.nu_cl(x, jets_flat(t), PAPER_P, GA)
    expected = np.concatenate([
        ref.thrust_propelled(x[0:12], TRAJ.jets(t), PAPER_P[7], ref.PAPER_GAINS),
        [ref.theta_law(x[12], x[13], ref.PAPER_GAINS), ref.psi_law(x[14], x[15], ref.PAPER_GAINS)],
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
