"""Runs that cannot be computed are refused up front, and runs that stop say where and why, alike from both engines.

* the batch path refuses the attitude loop and a worker count that is not a positive integer;
* a stop inside an RK4 stage is reported with the same code, time (the step's start) and message
  by both engines;
* a reference trajectory that is not finite is refused before any step;
* a controller refuses (or, when asked, projects) a state off the manifold, rather than compute
  with n_i = (p_i - p)/l_i, a theta that is not the state's;
* huge velocities cannot overflow the manifold check into accepting anything.
"""
from __future__ import annotations

import ctypes

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen.kernels.clib import CStop as _CStop

P = slc.Params()
Z0 = slc.paper_initial_state(P)
ZB0 = slc.paper_initial_state(P, attitude=True)
t = sp.Symbol("t")
# the load is pulled down faster than the cables can follow: u_cl fails at an RK4 stage of a later step
FALLING = slc.trajectories.from_sympy([0, 0, -20 * t**2 * (t - 0.5)], t)
# an upward gust on the load, larger than its weight, from t = 0.5 s: the cables go slack after t = 0
GUST = slc.Plant(force=lambda tt: np.outer(tt >= 0.5, [0, 0, 6.0, 0, 0, 0, 0, 0, 0]))


# --- simulate_batch ------------------------------------------------------------------------------
def test_batch_refuses_the_attitude_controller():
    with pytest.raises(slc.ParameterError, match="attitude loop of AttitudeController is not batched"):
        slc.simulate_batch(slc.AttitudeController(P), np.tile(Z0, (2, 1)), t_final=0.1)


@pytest.mark.parametrize("workers", [0, -1, -8, 1.5, True, "2"])
def test_batch_refuses_a_worker_count_that_is_not_positive(workers):
    with pytest.raises(slc.ParameterError, match="workers must be a positive integer"):
        slc.simulate_batch(slc.PaperController(P), np.tile(Z0, (2, 1)), t_final=0.1, workers=workers)


def test_batch_with_one_worker_simulates_every_run():
    res = slc.simulate_batch(slc.PaperController(P), np.tile(Z0, (3, 1)), t_final=0.1, workers=1)
    assert all(s.ok and s.time == pytest.approx(0.1) for s in res.status)
    assert np.isfinite(res.z).all() and (res.n_valid == 11).all()


def test_batch_refuses_a_batch_that_would_not_fit_in_memory():
    z0s = np.broadcast_to(Z0, (100_000, 18))
    with pytest.raises(slc.ParameterError, match=r"would hold 19.4 GiB of samples \(100000 runs"):
        slc.simulate_batch(slc.PaperController(P), z0s, t_final=10.0)


def test_batch_names_the_first_bad_initial_state_from_one_vectorised_check():
    z0s = np.tile(Z0, (200, 1))
    z0s[137, 3:6] *= 1.1
    with pytest.raises(slc.DomainError, match=r"initial state of run 137: z is off the constraint manifold: "
                                              r"\|p1 - p\| = 0.55"):
        slc.simulate_batch(slc.PaperController(P), z0s, t_final=0.1)


# --- the C steppers check their arguments ----------------------------------------------------------
def _c_simulate(n_steps=2, dt=0.01, method=1, jets_width=15, plant=None):
    k = slc.load_kernels("c")
    ctrl = slc.PaperController(P)
    jets = np.ascontiguousarray(ctrl.jets(np.arange(2 * max(n_steps, 0) + 1) * 0.005))
    z, u, T = (np.zeros((max(n_steps, 0) + 1, w)) for w in (18, 6, 2))
    nv, stop = ctypes.c_long(-7), _CStop()
    code = k.lib.slungload_simulate_plant(n_steps, dt, method, Z0.ctypes.data, jets.ctypes.data, jets_width,
                                          ctrl.P.ctypes.data, ctrl.G.ctypes.data,
                                          ctypes.byref(plant) if plant is not None else None, z.ctypes.data,
                                          u.ctypes.data, T.ctypes.data, None, ctypes.byref(nv), ctypes.byref(stop))
    return code, nv.value


@pytest.mark.parametrize("kwargs", [dict(n_steps=-1), dict(method=2), dict(method=-1), dict(dt=float("nan")),
                                    dict(dt=0.0), dict(dt=-0.01), dict(dt=float("inf")), dict(jets_width=18),
                                    dict(jets_width=0)])
def test_c_stepper_refuses_bad_arguments(kwargs):
    assert _c_simulate(**kwargs) == (5, 0)  # SLUNGLOAD_SIM_BAD_ARGUMENT, nothing simulated


@pytest.mark.parametrize("limit", [float("nan"), -1.0, 0.0])
def test_c_stepper_refuses_a_thrust_limit_that_is_not_positive(limit):
    from slungload_codegen.kernels.clib import CPlant as _CPlant

    plant = _CPlant(None, None, None, (ctypes.c_double * 2)(limit, 30.0))
    assert _c_simulate(plant=plant) == (5, 0)
    assert _c_simulate(plant=_CPlant(None, None, None, (ctypes.c_double * 2)(30.0, 30.0)))[0] == 0


def test_c_attitude_stepper_checks_the_jets_width():
    k = slc.load_kernels("c")
    ctrl = slc.AttitudeController(P)
    jets = np.ascontiguousarray(ctrl.jets(np.arange(5) * 0.005))
    bufs = [np.zeros((3, w)) for w in (24, 8, 6, 6, 2)]
    nv = ctypes.c_long(0)
    for width, expected in ((15, 5), (18, 0)):
        code = k.lib.slungload_simulate_attitude(2, 0.01, 1, ZB0.ctypes.data, jets.ctypes.data, width,
                                                 ctrl.P.ctypes.data, ctrl.G.ctypes.data, None,
                                                 *[b.ctypes.data for b in bufs], ctypes.byref(nv), None)
        assert code == expected


# --- both engines report the same stop --------------------------------------------------------------
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_a_stop_inside_a_step_is_reported_alike_by_both_engines(method):
    runs = [slc.simulate(slc.PaperController(P, trajectory=FALLING), Z0, t_final=2.0, method=method, engine=e)
            for e in ("c", "python", "c")]
    a, b, again = runs
    assert a.status == b.status == again.status  # code, time and message, and deterministic
    assert not a.status.ok and a.status.time > 0.1
    assert len(a.t) > 10 and a.z.shape == b.z.shape
    assert np.abs(a.z - b.z).max() <= 1e-12 * np.abs(b.z).max()
    if method == "rk4":
        assert a.status.code is slc.StatusCode.LEFT_DOMAIN and a.status.time == pytest.approx(0.24)
        assert a.t[-1] == pytest.approx(a.status.time)  # the last sample kept is the one the failing step left
        assert "at RK4 stage 4 of the step from t = 0.24 s: z is outside the domain Z~: n1.e3 = " in a.status.message


def test_an_attitude_stop_inside_a_step_is_reported_alike_by_both_engines():
    a, b = (slc.simulate(slc.AttitudeController(P, trajectory=FALLING), ZB0, t_final=2.0, engine=e)
            for e in ("c", "python"))
    assert a.status == b.status and a.status.time > 0.1 and len(a.t) > 10
    assert a.status.code is slc.StatusCode.ATTITUDE_UNDEFINED and "RK4 stage" in a.status.message
    assert np.abs(a.zbar - b.zbar).max() <= 1e-11 * np.abs(b.zbar).max()


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_a_cable_that_goes_slack_after_the_start_stops_both_engines_alike(method):
    a, b = (slc.simulate(slc.PaperController(P), Z0, t_final=2.0, method=method, engine=e, plant=GUST)
            for e in ("c", "python"))
    assert a.status == b.status and a.status.code is slc.StatusCode.SLACK_CABLE
    assert a.status.time == pytest.approx(0.5) and len(a.t) == 50 and (a.tensions > 0).all()
    assert np.abs(a.z - b.z).max() <= 1e-12 * np.abs(b.z).max()


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_trajectory_that_is_not_finite_is_refused_before_any_step(engine):
    tr = slc.trajectories.from_sympy([sp.sqrt(1 - t), 0, 0.5], t)  # NaN after t = 1
    with pytest.raises(slc.NonFiniteError, match="the trajectory is not finite at t = 1 s"):
        slc.simulate(slc.PaperController(P, trajectory=tr), Z0, t_final=2.0, engine=engine)


def test_a_trajectory_that_turns_complex_is_named():
    tr = slc.trajectories.from_sympy([sp.sqrt(1 - t), 0, 0.5], t)
    f = slc.trajectories.SympyTrajectory(sp.Matrix([sp.sqrt(sp.Integer(1) - t) * sp.I, 0, 0]), t)
    with pytest.raises(slc.ParameterError, match="is not real at t = 0 s"):
        f.jets(np.array([0.0, 2.0]))
    with pytest.raises(slc.ParameterError, match=r"is not real at t = 2 s"):
        tr.jets(2.0)


# --- the controller and states off the manifold --------------------------------------------------
def _stretched():
    z = Z0.copy()
    z[3:6] = 2.0 * z[3:6]  # |p1 - p| = 2 l1: a stretched cable (or a bad measurement)
    return z


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_the_controller_refuses_a_state_off_the_manifold(backend):
    ctrl = slc.PaperController(P, backend=backend)
    with pytest.raises(slc.DomainError, match=r"off the constraint manifold: \|p1 - p\| = 1, expected l1 = 0.5"):
        ctrl(0.0, _stretched())
    with pytest.raises(slc.DomainError, match="off_manifold='project'"):
        ctrl.nu(0.0, _stretched())
    batch = np.stack([Z0, _stretched()])
    with pytest.raises(slc.DomainError, match=r"at batch index \(1,\)"):
        ctrl(0.0, batch)
    with pytest.raises(slc.DomainError, match="off the constraint manifold"):
        slc.AttitudeController(P, backend=backend)(0.0, np.concatenate([_stretched(), ZB0[18:]]))


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_the_projecting_controller_computes_with_the_states_own_cable_directions(backend):
    refuse = slc.PaperController(P, backend=backend)
    proj = slc.PaperController(P, backend=backend, off_manifold="project")
    z = _stretched()
    on = slc.project(z, P.as_array() if hasattr(P, "as_array") else refuse.P)
    assert np.array_equal(proj(0.0, z), refuse(0.0, on))
    assert np.array_equal(proj(0.0, Z0), refuse(0.0, Z0))  # on the manifold: nothing changes
    # theta of the stretched state is the angle between its cables, not what l_i would make of it
    k = refuse.kernels
    n1, n2 = (z[3:6] - z[:3]) / np.linalg.norm(z[3:6] - z[:3]), (z[6:9] - z[:3]) / np.linalg.norm(z[6:9] - z[:3])
    assert k.state_transform(on, refuse.P)[12] == pytest.approx(np.arccos(n1 @ n2), rel=1e-12)
    with pytest.raises(slc.ParameterError, match="off_manifold must be one of"):
        slc.PaperController(P, off_manifold="ignore")


@pytest.mark.parametrize("engine", ["c", "python"])
def test_check_state_rejects_off_manifold_velocities_of_any_size(engine):
    for scale in (1.0, 1e100, 1e160, 1e300):
        z = Z0.copy()
        z[12:15] = scale * (z[3:6] - z[:3])  # v1 - v along the cable: not tangent
        if engine == "python":
            with pytest.raises(slc.DomainError, match=r"\(v1 - v\).\(p1 - p\)"):
                slc.check_state(z, P)
        else:
            k = slc.load_kernels("c")
            assert k.lib.slungload_check_state(z.ctypes.data, PaperP.ctypes.data) == 2  # SLUNGLOAD_OFF_MANIFOLD
        z = Z0.copy()
        n1 = (z[3:6] - z[:3]) / np.linalg.norm(z[3:6] - z[:3])
        tangent = np.cross(n1, [0.0, 0.0, 1.0])
        z[12:15] = scale * tangent  # tangent: on the manifold at any speed
        if engine == "python":
            slc.check_state(z, P, domain=False)
        else:
            assert slc.load_kernels("c").lib.slungload_check_state(z.ctypes.data, PaperP.ctypes.data) == 0


PaperP = np.ascontiguousarray(slc.PaperController(P, backend="numpy").P)


# --- sizes ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("t_final, dt, need", [(1e6, 0.01, "GiB"), (10.0, 5e-324, "an unbounded amount"),
                                               (10.0, 1e-300, "GiB"), (1e12, 1.0, "GiB")])
def test_simulate_refuses_a_run_too_large_to_hold(t_final, dt, need):
    with pytest.raises(slc.ParameterError, match=f"need .*{need}.* more than SIM_MEMORY_LIMIT"):
        slc.simulate(slc.PaperController(P), Z0, t_final=t_final, dt=dt)


# --- the edge of the domain: both backends give the same class and message -------------------------
def _pinched(theta, yaw=0.3, tilt=0.2):
    """A state on the manifold whose cables make the angle 2·theta, their plane at ``yaw``."""
    Pa = P.array()
    c = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    d = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    d -= c * (c @ d)
    d /= np.linalg.norm(d)
    z = np.zeros(18)
    z[3:6] = Pa[3] * (np.cos(theta) * c + np.sin(theta) * d)
    z[6:9] = Pa[4] * (np.cos(theta) * c - np.sin(theta) * d)
    return z


def _outcome(fn):
    try:
        fn()
        return "ok", ""
    except slc.SlungloadError as exc:
        return type(exc).__name__, str(exc)


@pytest.mark.parametrize("half_angle", np.logspace(-12, -3, 19).tolist())
def test_both_backends_agree_at_the_edge_of_the_domain(half_angle):
    """Below DEGENERACY_TOL cond(B_R) ~ 1/theta^2 leaves u-bar no correct digit; the domain ends there.

    Closer to the edge two solves that round differently could disagree on whether B_R is singular,
    or compute inputs so different that each backend reported the other cable slack.
    """
    z = _pinched(half_angle)
    nu = np.array([9.81, 0.1, -0.2, 0.05, 0.3, -0.1])
    results = {}
    for backend in ("c", "numpy"):
        k = slc.load_kernels(backend)
        ctrl = slc.PaperController(P, backend=backend)
        results[backend] = [_outcome(lambda: k.input_transform(z, nu, P.array())),
                            _outcome(lambda: k.state_transform(z, P.array())),
                            _outcome(lambda: ctrl(0.0, z)),
                            str(slc.simulate(ctrl, z, t_final=0.02, dt=0.01).status)
                            if _outcome(lambda: slc.check_state(z, P))[0] == "ok" else "refused"]
    assert results["c"] == results["numpy"]
    theta = 2 * half_angle
    if theta <= slc.validate.DEGENERACY_TOL:
        assert [r[0] for r in results["c"][:3]] == ["DomainError"] * 3, results["c"]


def test_a_parameter_too_large_for_a_float_is_named():
    with pytest.raises(slc.ParameterError, match="Params.m is an integer of 401 digits"):
        slc.Params(m=10**400)
    with pytest.raises(slc.ParameterError, match="Gains.k_p is an integer"):
        slc.Gains(k_p=10**400)
    for backend in ("c", "numpy"):
        with pytest.raises(slc.NonFiniteError, match="P holds an integer too large for a float64"):
            slc.load_kernels(backend).tensions(Z0, np.zeros(6), [10**400] + [1] * 7)


def test_a_parameter_array_changed_after_a_checked_call_is_checked_again():
    """Valid P and gains are remembered by their bytes (checked once per set): a mutation is new bytes."""
    k = slc.load_kernels("c")
    Pa, G = P.array(), slc.Gains().array()
    jets = slc.trajectories.paper().jets(0.0).reshape(15)
    k.closed_loop_input(Z0, jets, Pa, G)
    Pa[3] = -0.5
    with pytest.raises(slc.ParameterError, match="cable length l1 must be positive"):
        k.closed_loop_input(Z0, jets, Pa, G)
    Pa[3], G[0] = 0.5, 1.0  # theta* = 1 rad is outside (0, pi/4)
    with pytest.raises(slc.ParameterError, match="theta_star must lie in"):
        k.closed_loop_input(Z0, jets, Pa, G)


def test_a_batch_kept_as_summaries_agrees_with_the_samples_and_is_bounded():
    rng = np.random.default_rng(3)
    z0s = np.stack([Z0] * 6)
    Ps = np.stack([P.array()] * 6)
    Ps[:, 0] *= rng.uniform(0.8, 1.2, 6)  # load masses
    ctrl = slc.PaperController(P)
    x = ctrl.kernels.state_transform(Z0, P)
    x[13] = 3.0  # the cable angle opening at 3 rad/s: this run leaves the domain at t = 0.17 s
    z0s[2] = ctrl.kernels.state_transform_inverse(x, P)
    full = slc.simulate_batch(ctrl, z0s, t_final=2.0, P=Ps, workers=2)
    summ = slc.simulate_batch(ctrl, z0s, t_final=2.0, P=Ps, workers=2, keep="summary")
    assert [str(s) for s in full.status] == [str(s) for s in summ.status]
    assert not summ.status[2].ok and summ.n_valid[2] < full.t.size
    assert all(s.ok for i, s in enumerate(summ.status) if i != 2)
    for r in range(6):
        n = full.n_valid[r]
        assert summ.n_valid[r] == n and np.array_equal(summ.final_z[r], full.z[r, n - 1])
        assert np.array_equal(summ.min_tension[r], full.tensions[r, :n].min(axis=0))
    # 1e5 runs of 10 s would need 20 GB as samples: refused; as summaries it is a few MB
    with pytest.raises(slc.ParameterError, match="would hold 19.4 GiB"):
        slc.simulate_batch(ctrl, np.broadcast_to(Z0, (100_000, 18)), t_final=10.0)
    with pytest.raises(slc.ParameterError, match="keep must be"):
        slc.simulate_batch(ctrl, z0s, keep="all")


def test_a_batch_beyond_its_documented_memory_is_refused_before_it_allocates():
    """sim/setup.py's BATCH_MEMORY_LIMIT = 4 GiB: 3000 runs of 10^4 steps keep 3000 x 10001 x 26 doubles = 5.81 GiB."""
    z0s = np.repeat(slc.paper_initial_state()[None], 3000, axis=0)
    with pytest.raises(slc.ParameterError, match=r"would hold 5.81 GiB of samples \(3000 runs of 10001 samples\), "
                                                 r"more than BATCH_MEMORY_LIMIT = 4 GiB"):
        slc.simulate_batch(slc.PaperController(), z0s, t_final=100.0, dt=0.01)
    assert len(slc.simulate_batch(slc.PaperController(), z0s[:2], t_final=100.0, dt=0.01, keep="summary").final_t) == 2
