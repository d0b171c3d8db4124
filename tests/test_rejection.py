"""Disturbance rejection (docs/math.md §12), against truths of its own: the observer's designed error
dynamics (a triple eigenvalue exp(-omega h), by NumPy's eigvals and by the textbook estimator written here),
the channels' true disturbances of a known force (the forced model), the position loop's closed-form
eigenvalues, the paper law's 1.4 N authority, and a thrust limit that must not wind the estimate up."""

from __future__ import annotations

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.layout import OBS, X

P = slc.Params()
PA = P.array()
HOVER = slc.trajectories.hover([0.0, 0.0, 0.0])
RATES = np.r_[X.v, X.omega, X.omega_theta, X.omega_psi]


def _error(ctrl, res):
    return np.linalg.norm(res.z[:, :3] - ctrl.trajectory.position(res.t), axis=1)


# --- the observer alone ------------------------------------------------------------------------------
def _textbook_step(state, y, b, omega, h):
    """One step of the current estimator of y' = b + d, d' = r, r' = 0 with the error's map (I - K C) Phi
    given its triple eigenvalue q = exp(-omega h) (the gains solved here from the characteristic polynomial
    by NumPy, not taken from derive/rejection.py)."""
    q = np.exp(-omega * h)
    Phi = np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    # det(lambda I - (I - K C) Phi) = (lambda - q)^3: three linear equations in K, solved numerically
    target = np.poly([q, q, q])
    A = np.zeros((3, 3))
    base = np.poly(Phi)  # the polynomial with K = 0
    for j in range(3):
        K = np.zeros(3)
        K[j] = 1.0
        M = (np.eye(3) - np.outer(K, [1.0, 0.0, 0.0])) @ Phi
        A[:, j] = (np.poly(M) - base)[1:]  # the coefficients are affine in K
    K = np.linalg.solve(A, (target - base)[1:])
    pred = Phi @ state + np.array([h * b, 0.0, 0.0])
    return pred + K * (y - pred[0]), K, q


def test_the_observers_gains_put_its_error_at_the_designed_triple_eigenvalue():
    kernels = slc.load_kernels("numpy")
    h, omega = 0.01, 12.0
    x = np.zeros(16)
    x[X.n] = [0.0, 0.0, 1.0]
    obs = np.zeros(OBS.size)
    b = np.zeros(8)
    settings = np.array([omega, omega, h])
    # a step disturbance on every channel, measured exactly: y_k = y_{k-1} + h (b + d)
    d = np.array([0.3, -0.2, 0.5, 1.0, -0.7, 0.0, 0.4, -0.9])
    y = np.zeros(8)
    ref = [np.zeros(3) for _ in range(8)]
    for _ in range(60):
        y = y + h * (b + d)
        x[RATES] = y
        obs = kernels.rejection_observer_step(x, b, obs, settings)
        for i in range(8):
            ref[i], K, q = _textbook_step(ref[i], y[i], b[i], omega, h)
    for i in range(8):
        assert np.allclose([obs[OBS.y][i], obs[OBS.d][i], obs[OBS.r][i]], ref[i], rtol=1e-9, atol=1e-12)
    M = (np.eye(3) - np.outer(K, [1.0, 0.0, 0.0])) @ np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    assert np.allclose(np.linalg.eigvals(M), q, atol=1e-4)  # a triple root: eigvals finds it to ~eps^(1/3)
    # the closed form of a triple eigenvalue: the estimate's error after k steps is q^k times a quadratic in k
    err = []
    state = np.zeros(3)
    yy = 0.0
    for _ in range(30):
        yy += h * 1.0
        state, _, _ = _textbook_step(state, yy, 0.0, omega, h)
        err.append(state[1] - 1.0)
    k = np.arange(1, 31)
    coef = np.polyfit(k, np.array(err) / q**k, 2)
    assert np.allclose(np.polyval(coef, k) * q**k, err, atol=1e-12)


def test_a_ramp_disturbance_is_estimated_without_steady_error():
    kernels = slc.load_kernels("c")
    h, omega = 0.01, 15.0
    x = np.zeros(16)
    x[X.n] = [0.0, 0.0, 1.0]
    obs, b, y = np.zeros(OBS.size), np.full(8, 0.2), np.zeros(8)
    rate = np.linspace(-1.0, 1.0, 8)
    settings = np.array([omega, omega, h])
    for k in range(400):
        t0 = k * h
        y = y + h * (b + rate * (t0 + h / 2))  # the exact increment of a ramp d = rate t over the step
        x[RATES] = y
        obs = kernels.rejection_observer_step(x, b, obs, settings)
    t = 400 * h
    assert np.abs(obs[OBS.d] - rate * t).max() < 1e-8 and np.abs(obs[OBS.r] - rate).max() < 1e-8


def test_the_observer_finds_the_channels_true_disturbances_of_a_known_force():
    """A force on the load and on each vehicle, on our model at hover: the estimate converges to the channel
    disturbance the forced model gives (R with the forces less R without, independent of the input)."""
    F = np.array([1.5, -0.5, 0.3, 0.4, 0.2, 0.0, -0.3, 0.5, 0.1])
    ctrl = slc.PaperController(P, trajectory=HOVER, rejection="observer")
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=8.0, control_rate=100, plant=slc.Plant(force=F))
    assert res.status.ok
    k = slc.load_kernels("c")
    z, u = res.z[-1], res.u[-1]
    x, xd = k.state_transform_rate(z, k.forced_vector_field(z, u, F, PA), PA)
    true = xd[RATES] - k.rejection_channels(z, u, PA)
    assert np.abs(ctrl.estimate - true).max() < 2e-3 * (1 + np.abs(true).max())


# --- the closed loop ---------------------------------------------------------------------------------
def test_a_force_beyond_the_paper_laws_authority_is_held_and_the_error_decays_at_its_eigenvalue():
    """2.5 N on the load at hover: beyond the bounded loop's k_p s_p authority (about 1.4 N on 3.9 kg) the
    paper's law runs away; the rejecting law holds, and once the observer has converged (poles at -15 rad/s)
    the error decays at the position loop's closed-form rate, Re(s) = -k_v/2 of s^2 + k_v s + k_p."""
    force = slc.Plant(force=[2.5, 0, 0, 0, 0, 0, 0, 0, 0])
    paper = slc.PaperController(P, trajectory=HOVER)
    lost = slc.simulate(paper, slc.paper_initial_state(P), t_final=20.0, control_rate=100, plant=force)
    assert _error(paper, lost).max() > 1.0  # metres away, or out of its domain
    ctrl = slc.PaperController(P, trajectory=HOVER, rejection="observer")
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=20.0, control_rate=100, plant=force)
    e = _error(ctrl, res)
    assert res.status.ok and e[-1] < 1e-4
    G = slc.Gains()
    decay = G.k_v / 2  # s^2 + k_v s + k_p: Re = -k_v/2 (underdamped: k_v^2 < 4 k_p)
    assert G.k_v**2 < 4 * G.k_p
    t = res.t
    window = (t >= 9.0) & (t <= 15.0)
    # the envelope of an underdamped decay: the peaks of |e| fall as exp(-decay t)
    peaks = [i for i in np.flatnonzero(window)[1:-1] if e[i] >= e[i - 1] and e[i] >= e[i + 1]]
    slope = np.polyfit(t[peaks], np.log(e[peaks]), 1)[0]
    assert abs(-slope / decay - 1) < 0.15, (slope, decay)


def test_the_paper_scenario_holds_a_steady_load_force():
    ctrl = slc.PaperController(P, rejection="observer")
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=10.0, control_rate=100,
                       plant=slc.Plant(force=[2.5, 0, 0, 0, 0, 0, 0, 0, 0]))
    assert res.status.ok and _error(ctrl, res)[-1] < 0.005


def test_a_thrust_limit_does_not_wind_the_estimate_up():
    """The paper scenario's transient asks up to ~26 N of vehicle 2; at a 23.5 N limit the rejecting law that
    knows the limit (its prediction takes the applied forces) recovers, its estimate bounded by the true
    disturbance's size; told nothing, the estimate takes the missing thrust for a disturbance."""
    limit = slc.Plant(thrust_limit=23.5)
    aware = slc.PaperController(P, rejection="observer", thrust_limit=23.5)
    res = slc.simulate(aware, slc.paper_initial_state(P), t_final=12.0, control_rate=100, plant=limit)
    assert res.status.ok and res.saturated.any() and _error(aware, res)[-1] < 0.01
    assert np.abs(aware.estimate).max() < 0.5


def test_the_default_law_is_the_papers_bit_for_bit():
    a = slc.simulate(slc.PaperController(P), slc.paper_initial_state(P), t_final=2.0, control_rate=100)
    b = slc.simulate(slc.PaperController(P, rejection=None), slc.paper_initial_state(P), t_final=2.0,
                     control_rate=100)
    assert np.array_equal(a.z, b.z) and np.array_equal(a.u, b.u)


@pytest.mark.parametrize("make, match", [
    (lambda: slc.PaperController(rejection="kalman"), r"rejection must be None or one of \('observer', 'integral'\)"),
    (lambda: slc.PaperController(thrust_limit=20.0), "thrust_limit is the rejecting law's model"),
    (lambda: slc.PaperController(rejection="observer", thrust_limit=-1.0), "thrust_limit must be > 0"),
    (lambda: slc.PaperController(rejection="integral", rejection_gains=slc.RejectionGains(k_i_p=3.0)),
     "k_i_p must be below k_p k_v"),
    (lambda: slc.RejectionGains(omega_p=0.0), "RejectionGains.omega_p must be a positive number"),
])
def test_bad_rejection_settings_are_named(make, match):
    with pytest.raises(slc.ParameterError, match=match):
        make()


def test_a_stateful_law_refuses_continuous_feedback():
    with pytest.raises(slc.ParameterError, match="stateful .* runs sampled-data control only"):
        slc.simulate(slc.PaperController(rejection="observer"), slc.paper_initial_state(), t_final=0.1, dt=0.01)
