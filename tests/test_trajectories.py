"""Trajectories supply p* and four exact derivatives."""

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen import trajectories
from slungload_codegen.errors import NonFiniteError, ParameterError


def fd_check(traj, ts, h=1e-4, tol=2e-5):
    for t in ts:
        j = traj.jets(t)
        for k in range(4):
            fd = (traj.jets(t + h)[k] - traj.jets(t - h)[k]) / (2 * h)
            assert np.abs(fd - j[k + 1]).max() < tol * (1 + np.abs(j[k + 1]).max()), (t, k)


def test_paper_trajectory_and_its_derivatives():
    traj = trajectories.paper()
    np.testing.assert_allclose(traj.position(0.0), [2, 0, 0.5], atol=1e-15)
    np.testing.assert_allclose(traj.position(1.25), [2 * np.cos(np.pi / 4), 2 * np.sin(np.pi / 4), 0.8], atol=1e-14)
    fd_check(traj, [0.0, 0.7, 3.3])
    assert traj.jets(np.linspace(0, 1, 7)).shape == (7, 5, 3)


def test_from_sympy_takes_derivatives_symbolically():
    t = sp.Symbol("t")
    traj = trajectories.from_sympy([t**4, sp.sin(t), 1], t)
    j = traj.jets(2.0)
    np.testing.assert_allclose(j[:, 0], [16, 32, 48, 48, 24])
    np.testing.assert_allclose(j[:, 1], [np.sin(2), np.cos(2), -np.sin(2), -np.cos(2), np.sin(2)])
    np.testing.assert_allclose(j[:, 2], [1, 0, 0, 0, 0])
    with pytest.raises(slc.ParameterError, match="symbols other than t"):
        trajectories.from_sympy([sp.Symbol("a") * t, 0, 0], t)
    with pytest.raises(slc.ShapeError, match="3-vector"):
        trajectories.from_sympy([t, t], t)


def test_waypoint_spline_is_c4_and_at_rest_at_the_ends():
    times = [0, 1, 2.5, 4]
    pts = [[0, 0, 0.5], [1, 0, 0.7], [1, 1, 0.6], [0, 1, 0.5]]
    traj = trajectories.from_waypoints(times, pts)
    np.testing.assert_allclose(traj.position(np.array(times)), pts, atol=1e-12)
    np.testing.assert_allclose(traj.jets(0.0)[1:3], 0, atol=1e-12)
    np.testing.assert_allclose(traj.jets(4.0)[1:3], 0, atol=1e-12)
    fd_check(traj, [0.3, 1.7, 3.1], tol=1e-4)
    # continuity of the fourth derivative across a knot
    eps = 1e-7
    assert np.abs(traj.jets(1 - eps)[4] - traj.jets(1 + eps)[4]).max() < 1e-4
    with pytest.raises(slc.ParameterError, match="strictly increasing"):
        trajectories.from_waypoints([0, 0, 1], pts[:3])


def test_a_user_trajectory_drives_the_same_generated_controller():
    traj = trajectories.from_waypoints([0, 3, 6], [[0, 0, 0], [0.5, 0.3, 0.4], [0.5, 0.3, 0.4]])
    ctrl = slc.PaperController(slc.Params(), trajectory=traj)
    res = slc.simulate(ctrl, slc.paper_initial_state(), t_final=12.0, dt=0.01)
    assert res.status.ok
    assert np.linalg.norm(res.z[-1, :3] - [0.5, 0.3, 0.4]) < 0.02


@pytest.mark.parametrize("period", [1e-300, 5e-324, 1e-70])
def test_a_period_too_short_for_a_float_is_named(period):
    """A period too short for a float is named (nsimplify alone would round 1e-300 to a period of 0)."""
    with pytest.raises(slc.ParameterError, match="is too short"):
        slc.trajectories.paper(period=period)


def test_a_trajectory_undefined_for_every_t_is_named():
    t = sp.Symbol("t")
    with pytest.raises(slc.ParameterError, match="undefined or infinite for every t"):
        slc.trajectories.from_sympy([1 / (t - t), 0, 0], t)


def test_a_short_period_keeps_its_exact_value():
    traj = slc.trajectories.paper(period=1e-20)
    assert traj.jets(0.0, order=1)[1, 1] == pytest.approx(2 * 2 * np.pi / 1e-20, rel=1e-12)


# --- the compiled jets of ctrl(t, z)'s hot path (sim/trajectory_c.py) ---------------------------------
def _compiled(traj):
    from slungload_codegen.sim import trajectory_c

    fast = trajectory_c.compile_jets(traj._flat, traj.t, (6, 3))
    if fast is None:
        pytest.skip("no fast-call extension or compiler here: the math path serves")
    return fast


def test_compiled_jets_give_the_math_paths_bits_for_the_paper_family():
    rng = np.random.default_rng(2)
    for traj in (trajectories.paper(), trajectories.paper(radius=1.3, period=7.5, height=0.8, amplitude=0.21)):
        call, kernel, _ = _compiled(traj)
        for t in rng.uniform(-5, 40, 500):
            assert np.array_equal(call(kernel, (float(t),)), np.array(traj._f_scalar(float(t))).reshape(6, 3))


def test_compiled_jets_agree_with_the_math_path_to_rounding_for_any_expression():
    """Other functions (atan, log, powers) may round once differently in C (1 ulp was seen)."""
    t = sp.Symbol("t", real=True)
    traj = trajectories.from_sympy([sp.atan(t) + sp.exp(-t / 3) * sp.cos(2 * t), sp.log(2 + t) - t**3 / 7,
                                    1 / (1 + t**2) + sp.sqrt(1 + t**2)], t)
    call, kernel, _ = _compiled(traj)
    for tt in np.random.default_rng(3).uniform(0, 20, 500):
        a, b = call(kernel, (float(tt),)), np.array(traj._f_scalar(float(tt))).reshape(6, 3)
        np.testing.assert_allclose(a, b, rtol=4e-16, atol=1e-300)


def test_a_hot_trajectory_switches_to_compiled_jets_and_declines_what_is_not_finite():
    """After HOT_CALLS single-time calls the jets come from C; where C gives NaN or inf (a pole, a
    square root of a negative number) it declines and the Python paths raise as before."""
    from slungload_codegen.sim import trajectory_c

    t = sp.Symbol("t", real=True)
    traj = trajectories.from_sympy([1 / (t - 1), sp.sqrt(t - 2), 1], t)
    for k in range(trajectory_c.HOT_CALLS):
        traj.jets(3.0 + k * 1e-3)
    if traj._c is None:
        pytest.skip("no fast-call extension or compiler here: the math path serves")
    np.testing.assert_allclose(traj.jets(3.5), traj.jets(np.array([3.5]))[0], rtol=4e-16)
    with pytest.raises(ParameterError, match="not real"):
        traj.jets(1.5)  # sqrt(t - 2) < 0: NaN in C, complex in the math path
    at_pole = traj.jets(1.0)  # inf at the pole, as in an array of times (the caller reports it)
    assert np.array_equal(at_pole, traj.jets(np.array([1.0]))[0], equal_nan=True) and not np.isfinite(at_pole).all()
    with pytest.raises(NonFiniteError):
        slc.simulate(slc.PaperController(slc.Params(), trajectory=traj), slc.paper_initial_state(), t_final=1.0)
