"""SPEC §8: vehicles that push along r_i — the augmented model, the exact u̇_cl, the attitude loop."""

import numpy as np
import pytest
import reference as ref
from conftest import PAPER_P, rel_err, states
from hypothesis import example, given
from hypothesis import strategies as st
from numdiff import ULPS, EPS, assert_agrees, derivative

import slungload_codegen as slc

P = slc.Params()
G = slc.Gains().array()
TRAJ = slc.trajectories.paper()


def jets5(t):
    return TRAJ.jets(t, order=5).reshape(18)


def tangent(z, zdot):
    """zdot made tangent to the manifold's first constraint: (ṗ_i − ṗ) ⊥ (p_i − p).

    The kernels are functions of any z; this only keeps the finite differences well conditioned
    (off the manifold n1.n2 can exceed 1 at small cable angles)."""
    zdot = zdot.copy()
    for i in (1, 2):
        r = z[3 * i : 3 * i + 3] - z[0:3]
        d = zdot[3 * i : 3 * i + 3] - zdot[0:3]
        zdot[3 * i : 3 * i + 3] -= r * (r @ d) / (r @ r)
    # a short tangent: the check is linear in zdot, and differences along it stay far from the
    # domain's edge (near it, higher derivatives blow up and spoil any finite difference)
    norm = np.linalg.norm(zdot)
    return zdot * (0.2 / norm) if norm > 0.2 else zdot


@given(states(paper_params=True), st.lists(st.floats(-2, 2), min_size=18, max_size=18).map(np.array),
       st.floats(0, 10))
def test_rate_kernels_agree_with_finite_differences_of_their_primals(kernels, zP, zdot, t):
    """Forward-mode kernels = directional derivatives of the primal kernels."""
    z, Pa = zP
    zdot = tangent(z, zdot)
    h = 1e-4
    x, xd = kernels.state_transform_rate(z, zdot, Pa)
    assert rel_err(x, kernels.state_transform(z, Pa)) < 1e-14
    assert_agrees(xd, derivative(lambda s: kernels.state_transform(z + s * zdot, Pa), h), what="x'")
    A, B, Ad, Bd = kernels.R_affine_rate(z, zdot, Pa)
    assert_agrees(Ad, derivative(lambda s: kernels.R_affine(z + s * zdot, Pa)[0], h), what="A_R'")
    assert_agrees(Bd, derivative(lambda s: kernels.R_affine(z + s * zdot, Pa)[1], h), what="B_R'")
    jets = TRAJ.jets(t).reshape(15)
    jets_dot = TRAJ.jets(t, order=5)[1:].reshape(15)
    nu, nud = kernels.nu_cl_rate(x, xd, jets, jets_dot, Pa, G)
    assert_agrees(nud, derivative(lambda s: kernels.nu_cl(x + s * xd, TRAJ.jets(t + s).reshape(15), Pa, G), h),
                  what="nu_cl'")


@given(states(paper_params=True), st.lists(st.floats(-2, 2), min_size=18, max_size=18).map(np.array),
       st.floats(0, 10))
def test_u_cl_rate_agrees_with_a_central_difference_along_the_flow(kernels, zP, zdot, t):
    """Test 1: u̇_cl against a central difference of t ↦ u_cl(t, z(t)), ż = zdot."""
    z, Pa = zP
    zdot = tangent(z, zdot)
    u, ud = kernels.closed_loop_input_rate(z, zdot, jets5(t), Pa, G)
    assert rel_err(u, kernels.closed_loop_input(z, TRAJ.jets(t).reshape(15), Pa, G)) < 1e-12
    fd = derivative(lambda s: kernels.closed_loop_input(z + s * zdot, TRAJ.jets(t + s).reshape(15), Pa, G), 1e-4)
    assert_agrees(ud, fd, what="u_cl'")


def random_zbar(z, Pa, rng, spread=0.4):
    r = []
    for i in (1, 2):
        n = (z[3 * i : 3 * i + 3] - z[0:3]) / Pa[2 + i]
        ri = n + rng.normal(0, spread, 3)
        r.append(ri / np.linalg.norm(ri))
    return np.concatenate([z] + r)


# issue 38: drawn by the default profile, the reference's u̇_cl (Richardson, h = 1e-3) erred by 1.6e-6 here, where
# the commanded rates reach ~950: a fixed 1e-6 failed; the reference's own error bound holds
_ISSUE_38_Z = np.array([0, 0, 0, 0.03747266, 0, 0.49859382, -0.03497448, 0, 0.69912573,
                        0, 0, 0, 0.79793755, 0, -0.05997034, 0.41973825, 0, 0.02099783])


@given(states(paper_params=True), st.integers(0, 2**32 - 1), st.floats(0, 10))
@example((ref.project(_ISSUE_38_Z, PAPER_P), PAPER_P), 84, 0.0)
def test_throttle_keeps_the_tensions_and_errs_only_across_the_cables(kernels, zP, seed, t):
    """Test 2: T(z, (U_i r_i)) = T(z, u_cl) exactly; U_i r_i − u_cl,i ⊥ n_i; the law = the reference's,
    within the reference's own finite-difference error (tests/numdiff.py)."""
    z, Pa = zP
    zbar = random_zbar(z, Pa, np.random.default_rng(seed))
    try:
        v, u, r_star = kernels.attitude_input(zbar, jets5(t), Pa, G)
    except slc.AttitudeLawError:
        return  # r_i.n_i <= 0 for this draw: the law is undefined, as documented
    forces = np.concatenate([v[0] * zbar[18:21], v[1] * zbar[21:24]])
    assert rel_err(kernels.tensions(z, forces, Pa), kernels.tensions(z, u, Pa)) < 1e-12
    for i in (0, 1):
        n = (z[3 + 3 * i : 6 + 3 * i] - z[0:3]) / Pa[3 + i]
        assert abs(n @ (forces[3 * i : 3 * i + 3] - u[3 * i : 3 * i + 3])) < 1e-10 * (1 + np.abs(u).max())
    expected, _, _, error = ref.attitude_law(t, zbar, Pa)
    gap = np.abs(v - expected).max()
    bound = error + ULPS * EPS * max(1.0, np.abs(expected).max())
    assert gap <= bound, f"|law - reference| = {gap:.3g} > the reference's error bound {bound:.3g}"


def test_attitude_vector_field(kernels):
    rng = np.random.default_rng(5)
    z = slc.paper_initial_state(P)
    zbar = random_zbar(z, PAPER_P, rng)
    v = np.concatenate([[17.0, 25.0], rng.normal(size=6)])
    out = kernels.attitude_vector_field(zbar, v, P)
    forces = np.concatenate([v[0] * zbar[18:21], v[1] * zbar[21:24]])
    assert rel_err(out[:18], kernels.vector_field(z, forces, P)) < 1e-13
    assert rel_err(out[18:21], np.cross(v[2:5], zbar[18:21])) < 1e-14
    assert rel_err(out[21:24], np.cross(v[5:8], zbar[21:24])) < 1e-14


@pytest.fixture(scope="module", params=["rk4", "euler"])
def attitude_run(request):
    ctrl = slc.AttitudeController(P)
    return ctrl, slc.simulate(ctrl, slc.paper_initial_state(P, attitude=True), t_final=10.0, dt=0.01,
                              method=request.param)


def test_paper_scenario_with_attitude(attitude_run):
    """Test 3: γ_i < 0.05° after 3 s; tracking < 2 cm after 10 s; θ → 30°, ψ → 0; tensions positive."""
    ctrl, res = attitude_run
    assert res.status.ok, res.status
    assert res.zbar.shape == (1001, 24) and res.thrust.shape == (1001, 2) and res.omega_r.shape == (1001, 6)
    assert res.gamma.shape == (1001, 2)
    assert np.degrees(res.gamma[res.t >= 3.0]).max() < 0.05
    assert np.degrees(res.gamma[0]).max() > 1.0  # it starts misaligned (r_i = e3) and the error decays
    assert np.linalg.norm(res.z[-1, :3] - ctrl.trajectory.position(res.t[-1])) < 0.02
    assert abs(np.degrees(res.x[-1, 12]) - 30) < 0.1 and abs(np.degrees(res.x[-1, 14])) < 0.1
    assert np.all(res.tensions > 0)
    np.testing.assert_allclose(np.linalg.norm(res.zbar[:, 18:21], axis=1), 1, atol=1e-12)


@pytest.mark.parametrize("t_final", [3.0, pytest.param(10.0, marks=pytest.mark.slow)])
def test_euler_matches_an_independent_implementation(t_final):
    """What it must show: Euler, dt = 0.01, against tests/reference.py (u̇_cl there by differences).

    The first 3 s hold the transient (θ from 21° through its 31° overshoot, the largest thrust);
    the whole 10 s run, ~8 s of the reference's finite differences, is in ``make test-all``.
    """
    ctrl = slc.AttitudeController(P)
    zb0 = slc.paper_initial_state(P, attitude=True)
    res = slc.simulate(ctrl, zb0, t_final=t_final, dt=0.01, method="euler")
    t, ZB, V, T = ref.simulate_attitude_euler(zb0, PAPER_P, t_final=t_final, dt=0.01)
    for ours, theirs in ((res.zbar, ZB), (np.concatenate([res.thrust, res.omega_r], axis=1), V), (res.tensions, T)):
        scale = np.maximum(1.0, np.abs(theirs).max(axis=1, keepdims=True))
        assert (np.abs(ours - theirs) / scale).max() < 1e-5


def test_undefined_law_stops_with_a_status(kernels):
    zbar = slc.paper_initial_state(P, attitude=True)
    zbar[18:21] = [0.0, 0.0, -1.0]  # vehicle 1 pushing down, away from its cable: r1.n1 < 0
    with pytest.raises(slc.AttitudeLawError, match=r"attitude law is undefined: r_i\.n_i <= 0"):
        kernels.attitude_input(zbar, jets5(0.0), P, G)
    res = slc.simulate(slc.AttitudeController(P, backend=kernels.backend), zbar, t_final=1.0)
    assert res.status.code is slc.StatusCode.ATTITUDE_UNDEFINED and res.status.time == 0 and len(res.t) == 0
    bad = slc.paper_initial_state(P, attitude=True)
    bad[18:21] = [0, 0, 2.0]
    with pytest.raises(slc.DomainError, match=r"\|r1\| = 2, expected 1"):
        slc.simulate(slc.AttitudeController(P), bad)


def test_cli_attitude(tmp_path):
    import json

    from slungload_codegen.cli import main

    out = tmp_path / "att"
    assert main(["simulate", "--scenario", "paper", "--attitude", "--method", "euler", "--dt", "0.01",
                 "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"attitude_a_errors.png", "attitude_b_thrusts.png", "attitude_c_angular_velocities.png",
            "fig3f_tensions.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    assert summary["attitude"] and summary["max_gamma_after_3s_deg"] < 0.05
    data = np.load(out / "trajectory.npz")
    assert data["zbar"].shape == (1001, 24) and data["gamma"].shape == (1001, 2)


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_compiled_attitude_stepper_matches_the_python_loop(method):
    ctrl = slc.AttitudeController(P)
    zb0 = slc.paper_initial_state(P, attitude=True)
    a = slc.simulate(ctrl, zb0, t_final=10.0, method=method, engine="c")
    b = slc.simulate(ctrl, zb0, t_final=10.0, method=method, engine="python")
    assert a.status == b.status and np.array_equal(a.t, b.t)
    for name in ("zbar", "u", "tensions", "x", "thrust", "omega_r", "gamma", "u_cl"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max()), name


def test_compiled_attitude_stepper_stops_where_the_python_loop_stops():
    ctrl = slc.AttitudeController(P)
    zbar = slc.paper_initial_state(P, attitude=True)
    zbar[18:21] = [0.0, 0.0, -1.0]
    a = slc.simulate(ctrl, zbar, t_final=1.0, engine="c")
    b = slc.simulate(ctrl, zbar, t_final=1.0, engine="python")
    assert a.status == b.status and a.status.code is slc.StatusCode.ATTITUDE_UNDEFINED
