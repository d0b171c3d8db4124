"""Trajectories supply p* and four exact derivatives."""

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen import trajectories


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
