"""The rigid vehicles' SO(3) inner loop (sim/attitude_loop.py, Lee, Leok & McClamroch 2010) against
independent truths: Rodrigues against SciPy's rotations, the small-angle error dynamics against their
closed form, exact tracking of a steadily turning thrust direction, and the paper run it flies."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError
from slungload_codegen.layout import X, Z
from slungload_codegen.sim.attitude_loop import attitude_errors, desired_attitude, geometric_moment, rotate_about

J = np.array([0.02, 0.03, 0.05])
K_R, K_OM = 225.0, 27.0  # the defaults: ω_n = 15 rad/s, ζ = 0.9


def test_rotate_about_is_the_exponential_map():
    rng = np.random.default_rng(1)
    for _ in range(20):
        w, r, s = rng.normal(size=3), rng.normal(size=3), rng.uniform(0, 2)
        assert np.allclose(rotate_about(w, s, r), Rotation.from_rotvec(w * s).apply(r), atol=1e-13)
    assert np.array_equal(rotate_about(np.zeros(3), 1.0, np.array([0.0, 0.0, 1.0])), [0.0, 0.0, 1.0])


def test_desired_attitude_is_a_rotation_with_the_thrust_direction_as_its_z_axis():
    b3 = np.array([0.3, -0.2, 0.9])
    b3 /= np.linalg.norm(b3)
    R = desired_attitude(b3)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-15) and abs(np.linalg.det(R) - 1) < 1e-14
    assert np.allclose(R[:, 2], b3) and abs(R[0, 1]) < 1e-15 and R[0, 0] > 0  # b2d ⟂ e1: heading x
    e_R, e_Om = attitude_errors(R, np.zeros(3), R, np.zeros(3))
    assert np.abs(e_R).max() == 0 and np.abs(e_Om).max() == 0


def _fly(R0, Om0, r_star, w_star, t_final):
    """A free rigid body (principal inertias J) under the geometric moment: Euler's equations and
    Ṙ = R S(Ω), integrated to 1e-11 by SciPy; the sample taken at t = 0."""
    def rhs(t, y):
        R, Om = y[:9].reshape(3, 3), y[9:]
        tau = geometric_moment(R, Om, J, r_star, w_star, t, K_R, K_OM)
        S = np.array([[0, -Om[2], Om[1]], [Om[2], 0, -Om[0]], [-Om[1], Om[0], 0]])
        return np.concatenate([(R @ S).ravel(), (tau - np.cross(Om, J * Om)) / J])
    return solve_ivp(rhs, (0, t_final), np.concatenate([R0.ravel(), Om0]), rtol=1e-11, atol=1e-12,
                     dense_output=True)


def test_small_attitude_errors_decay_as_the_gains_second_order_system():
    """e_R about x from 1 degree: ë + k_Ω ė + k_R e = 0 (ζ = 0.9, ω_n = 20 rad/s) in closed form."""
    e0 = math.radians(1.0)
    R0 = Rotation.from_rotvec([e0, 0, 0]).as_matrix()
    sol = _fly(R0, np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), 0.5)
    zeta, wn = K_OM / (2 * math.sqrt(K_R)), math.sqrt(K_R)
    wd = wn * math.sqrt(1 - zeta**2)
    for t in np.linspace(0.0, 0.5, 26):
        y = sol.sol(t)
        angle = Rotation.from_matrix(y[:9].reshape(3, 3)).as_rotvec()[0]
        want = e0 * math.exp(-zeta * wn * t) * (math.cos(wd * t) + zeta * wn / wd * math.sin(wd * t))
        assert abs(angle - want) < 2e-3 * e0  # the closed form of the linearized error dynamics


def test_the_rate_error_obeys_lees_closed_loop_equation_everywhere():
    """With Lee's feed-forward, ė_Ω = −k_R e_R − k_Ω e_Ω along any flow (their eq. 12 makes it so),
    far from the desired attitude too; ė_Ω by central differences of the integrated flow."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        r_star = rng.normal(size=3)
        r_star /= np.linalg.norm(r_star)
        w_star = np.cross(r_star, rng.normal(size=3))
        R0 = Rotation.random(random_state=rng).as_matrix()
        sol = _fly(R0, rng.normal(size=3), r_star, w_star, 0.02)

        def errors(t):
            y = sol.sol(t)
            R, Om = y[:9].reshape(3, 3), y[9:]
            b3d = rotate_about(w_star, t, r_star)
            R_d = desired_attitude(b3d)
            return attitude_errors(R, Om, R_d, R_d.T @ w_star)

        for t in (0.005, 0.01, 0.015):
            e_R, e_Om = errors(t)
            h = 1e-5
            de = (errors(t + h)[1] - errors(t - h)[1]) / (2 * h)
            assert np.allclose(de, -K_R * e_R - K_OM * e_Om, rtol=1e-5, atol=1e-5 * np.abs(de).max())


def test_a_steadily_turning_thrust_direction_is_tracked_exactly():
    """r*(t) = exp(t S(ω*)) r*: after the transient the body z axis is on it, not lagging behind (a
    zero-order hold on r* would lag by |ω*|·(its delay))."""
    r_star = np.array([0.0, 0.0, 1.0])
    w_star = np.array([0.4, 0.0, 0.0])  # ⟂ r*
    sol = _fly(desired_attitude(r_star), desired_attitude(r_star).T @ w_star, r_star, w_star, 1.0)
    for t in (0.5, 0.75, 1.0):
        b3 = sol.sol(t)[:9].reshape(3, 3)[:, 2]
        assert np.degrees(math.acos(min(1.0, b3 @ rotate_about(w_star, t, r_star)))) < 1e-5
    lag = _fly(desired_attitude(r_star), np.zeros(3), r_star, np.zeros(3), 0.3)  # without the feed-forward
    assert np.allclose(lag.sol(0.3)[:9].reshape(3, 3)[:, 2], r_star, atol=1e-9)


def test_the_geometric_loop_meets_the_paper_claims_on_mujoco_at_100_hz():
    """SPEC §9's claims on rigid quadrotors with the default motors, sampled at 100 Hz, in the paper's
    world (no drag): the final error under 1 cm and |ψ(10 s)| under 0.1 deg (measured 0.26 cm and 0.025 deg;
    the thrust-direction + rate loop, Quadrotor(loop='rate'), gives 0.81 cm and 0.124 deg).  With the
    airframe's drag on (the default since issue 32) the paper's law drifts: tests/test_rejection.py."""
    P = slc.Params()
    att = slc.AttitudeController(P)
    res = slc.simulate(att, slc.paper_initial_state(P, attitude=True), t_final=10.0, control_rate=100,
                       plant=slc.MujocoPlant(vehicles="rigid", drag=False))
    assert res.status.ok and res.slack == ()
    assert not res.saturated.any()
    err = np.linalg.norm(res.z[-1, Z.p] - att.trajectory.position(10.0))
    assert err < 0.01
    assert abs(np.degrees(res.x[-1, X.psi])) < 0.1
    assert abs(np.degrees(res.x[-1, X.theta]) - 30.0) < 0.1
    assert np.degrees(res.gamma[res.t >= 3.0]).max() < 0.05  # measured 0.018 deg


def test_bad_inner_loops_are_named():
    with pytest.raises(ParameterError, match="Quadrotor.loop must be one of"):
        slc.Quadrotor(loop="pid")
    with pytest.raises(ParameterError, match="Quadrotor.k_R must be a positive number"):
        slc.Quadrotor(k_R=-1.0)
