"""Disturbance rejection (docs/math.md §12), against truths of its own: the observer's designed error
dynamics (a triple eigenvalue exp(-omega h), by NumPy's eigvals and by the textbook estimator written here),
the channels' true disturbances of a known force (the forced model), the position loop's closed-form
eigenvalues, the paper law's 1.4 N authority, and a thrust limit that must not wind the estimate up."""

from __future__ import annotations

import math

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
ORDER = 4  # the observer's model per channel: y' = b + d, d' = r, r' = s, s' = 0


def _phi(h):
    """The exact transition of the chain of integrators (y, d, r, s) over h."""
    Phi = np.eye(ORDER)
    for i in range(ORDER):
        for j in range(i + 1, ORDER):
            Phi[i, j] = h ** (j - i) / math.factorial(j - i)
    return Phi


def _textbook_gains(omega, h):
    """K of the current estimator whose error map (I - K C) Phi has the ORDER-fold eigenvalue exp(-omega h):
    the characteristic polynomial is affine in K, so its coefficients are solved for numerically here (not
    taken from derive/rejection.py's closed form)."""
    q, Phi = np.exp(-omega * h), _phi(h)
    C = np.eye(ORDER)[0]
    base = np.poly(Phi)
    A = np.column_stack([(np.poly((np.eye(ORDER) - np.outer(e, C)) @ Phi) - base)[1:] for e in np.eye(ORDER)])
    return np.linalg.solve(A, (np.poly([q] * ORDER) - base)[1:]), q


def _textbook_step(state, y, b, K, h):
    pred = _phi(h) @ state + np.r_[h * b, np.zeros(ORDER - 1)]
    return pred + K * (y - pred[0])


def test_the_observers_gains_put_its_error_at_the_designed_eigenvalue():
    kernels = slc.load_kernels("numpy")
    h, omega = 0.01, 12.0
    K, q = _textbook_gains(omega, h)
    x = np.zeros(16)
    x[X.n] = [0.0, 0.0, 1.0]
    obs = np.zeros(OBS.size)
    b = np.zeros(8)
    settings = np.array([omega, omega, h])
    # a step disturbance on every channel, measured exactly: y_k = y_{k-1} + h (b + d)
    d = np.array([0.3, -0.2, 0.5, 1.0, -0.7, 0.0, 0.4, -0.9])
    y = np.zeros(8)
    ref = [np.zeros(ORDER) for _ in range(8)]
    for _ in range(60):
        y = y + h * (b + d)
        x[RATES] = y
        obs = kernels.rejection_observer_step(x, b, obs, settings)
        ref = [_textbook_step(ref[i], y[i], b[i], K, h) for i in range(8)]
    blocks = (OBS.y, OBS.d, OBS.r, OBS.s)
    for i in range(8):
        assert np.allclose([obs[blk][i] for blk in blocks], ref[i], rtol=1e-9, atol=1e-12)
    M = (np.eye(ORDER) - np.outer(K, np.eye(ORDER)[0])) @ _phi(h)
    assert np.allclose(np.linalg.eigvals(M), q, atol=1e-3)  # a 4-fold root: eigvals finds it to ~eps^(1/4)
    # the closed form of a 4-fold eigenvalue: the estimate's error after k steps is q^k times a cubic in k
    state, yy, err = np.zeros(ORDER), 0.0, []
    for _ in range(30):
        yy += h * 1.0
        state = _textbook_step(state, yy, 0.0, K, h)
        err.append(state[1] - 1.0)
    k = np.arange(1, 31)
    coef = np.polyfit(k, np.array(err) / q**k, 3)
    assert np.allclose(np.polyval(coef, k) * q**k, err, atol=1e-12)


def test_a_ramp_and_a_parabola_are_estimated_without_steady_error():
    kernels = slc.load_kernels("c")
    h, omega = 0.01, 15.0
    x = np.zeros(16)
    x[X.n] = [0.0, 0.0, 1.0]
    obs, b, y = np.zeros(OBS.size), np.full(8, 0.2), np.zeros(8)
    rate, acc = np.linspace(-1.0, 1.0, 8), np.linspace(0.5, -0.5, 8)
    settings = np.array([omega, omega, h])
    for k in range(400):
        t0 = k * h  # the exact increment of d = rate t + acc t^2/2 over the step
        y = y + h * b + rate * ((t0 + h) ** 2 - t0**2) / 2 + acc * ((t0 + h) ** 3 - t0**3) / 6
        x[RATES] = y
        obs = kernels.rejection_observer_step(x, b, obs, settings)
    t = 400 * h
    assert np.abs(obs[OBS.d] - (rate * t + acc * t * t / 2)).max() < 1e-7
    assert np.abs(obs[OBS.r] - (rate + acc * t)).max() < 1e-7 and np.abs(obs[OBS.s] - acc).max() < 1e-7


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
    the error decays at the position loop's closed-form rate, Re(s) = -k_v/2 of s^2 + k_v s + k_p (docs/math.md §12)."""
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
    window = (t >= 8.0) & (t <= 12.5)  # after the observer's and the attitude's transients, above the rounding floor
    slope = np.polyfit(t[window], np.log(e[window]), 1)[0]  # |e| falls as exp(-decay t), oscillating about it
    assert abs(-slope / decay - 1) < 0.15, (slope, decay)


def test_the_paper_scenario_holds_a_steady_load_force():
    ctrl = slc.PaperController(P, rejection="observer")
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=10.0, control_rate=100,
                       plant=slc.Plant(force=[2.5, 0, 0, 0, 0, 0, 0, 0, 0]))
    assert res.status.ok and _error(ctrl, res)[-1] < 0.005


def test_a_run_driven_into_a_thrust_limit_recovers_without_windup():
    """A 4 N downward gust on the load for 1 s at hover, vehicles limited to 24 N (vehicle 2 hovers at 22.6 N):
    the thrust saturates.  The rejecting law that knows the limit predicts with the forces applied, so the
    saturation is no disturbance to it (anti-windup) and it is back within 5 cm 2 s after the gust; told
    nothing, its estimate takes the missing thrust for a disturbance and cancels it once the limit lets go:
    an overshoot several times larger.  Both settle (the observer is no integrator of the error)."""
    plant = slc.Plant(thrust_limit=24.0, force=slc.gust((0.0, 0.0, -4.0), 2.0, 1.0))
    runs = {}
    for name, kw in (("aware", dict(thrust_limit=24.0)), ("unaware", {})):
        ctrl = slc.PaperController(P, trajectory=HOVER, rejection="observer", **kw)
        res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=12.0, control_rate=100, plant=plant)
        assert res.status.ok and res.saturated[200:300].any()
        runs[name] = _error(ctrl, res)
    at5 = 500  # 2 s after the gust
    assert runs["aware"][at5] < 0.05 and runs["unaware"][at5] > 4 * runs["aware"][at5]
    assert runs["aware"][-1] < 5e-4 and runs["unaware"][-1] < 5e-3


def test_integral_action_removes_the_offset_of_a_force_within_the_paper_laws_authority():
    """0.5 N on the load at hover, within the bounded loop's 1.4 N: the paper's law settles 24 cm off with the
    cable angle at 27.3°; integral action (gated to the loops' linear ranges) brings both back: the position
    error under 0.5 mm and θ within 1.5° of θ* = 30° after 30 s (measured 0.33 mm, 28.7°)."""
    out = {}
    for rej in (None, "integral"):
        ctrl = slc.PaperController(P, trajectory=HOVER, rejection=rej)
        res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=30.0, control_rate=100,
                           plant=slc.Plant(force=[0.5, 0, 0, 0, 0, 0, 0, 0, 0]))
        assert res.status.ok
        out[rej] = (_error(ctrl, res)[-1], np.degrees(res.x[-1, X.theta]))
    assert out[None][0] > 0.2 and abs(out[None][1] - 30.0) > 2.0
    assert out["integral"][0] < 5e-4 and abs(out["integral"][1] - 30.0) < 1.5


def test_the_default_law_is_the_papers_bit_for_bit():
    a = slc.simulate(slc.PaperController(P), slc.paper_initial_state(P), t_final=2.0, control_rate=100)
    b = slc.simulate(slc.PaperController(P, rejection=None), slc.paper_initial_state(P), t_final=2.0,
                     control_rate=100)
    assert np.array_equal(a.z, b.z) and np.array_equal(a.u, b.u)


def test_the_law_cancels_each_estimate_where_docs_math_12_says_it_enters():
    """The documented contract of nu_rejecting, from outside its expressions: d̂_v enters only as p̈* − d̂_v (so
    the law equals the paper's nu_cl on jets whose acceleration is shifted by −d̂_v, p*⁽³⁾ by −r̂_v and p*⁽⁴⁾ by
    −ŝ_v), and the angular estimates as τ − Π(n) d̂_ω, τ_θ − d̂_θ, τ_ψ − d̂_ψ: a d̂_ω along n moves nothing."""
    from slungload_codegen.layout import JETS, NU

    k, G = slc.load_kernels(), slc.Gains().array()
    rng = np.random.default_rng(7)
    trajectory = slc.trajectories.paper()
    for t in (0.3, 1.7, 4.2):
        x = k.state_transform(slc.paper_initial_state(P), PA) + rng.normal(0, 0.02, 16)
        x[X.n] /= np.linalg.norm(x[X.n])
        x[X.omega] -= x[X.n] * (x[X.n] @ x[X.omega])
        jets = trajectory.jets(t).reshape(-1)
        d, r, a = rng.normal(0, 0.5, 8), rng.normal(0, 0.5, 8), rng.normal(0, 0.5, 8)
        zero = np.zeros(8)
        shifted = jets.copy()
        shifted[JETS.d2] -= d[0:3]
        shifted[JETS.d3] -= r[0:3]
        shifted[JETS.d4] -= a[0:3]
        want = k.nu_cl(x, shifted, PA, G)
        n = x[X.n]
        want[NU.tau] -= d[3:6] - n * (n @ d[3:6])
        want[NU.tau_theta] -= d[6]
        want[NU.tau_psi] -= d[7]
        got = k.nu_rejecting(x, jets, d, r, a, PA, G)
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
        along = zero.copy()
        along[3:6] = n
        assert np.allclose(k.nu_rejecting(x, jets, along, zero, zero, PA, G), k.nu_cl(x, jets, PA, G),
                           rtol=1e-12, atol=1e-12)


def test_the_law_is_handed_the_warmed_up_estimate_and_its_exact_derivatives():
    """RejectionGains.warmup: the law gets w(t) d̂ with the product rule's rate and second derivative, w the
    smootherstep of the warm-up, which is a C² ramp (its derivatives against central differences of w) from 0 at
    the first sample to 1 at the warm-up's end; the observer's own state is not scaled."""
    from slungload_codegen.sim.rejection import warmup_weight

    for length in (1.0, 0.37):
        ts = np.linspace(-0.1, 1.2 * length, 301)
        h = 1e-6
        for t in ts:
            w, dw, ddw = warmup_weight(t, length)
            if h < t < length - h:
                wp, wm = warmup_weight(t + h, length), warmup_weight(t - h, length)
                assert abs((wp[0] - wm[0]) / (2 * h) - dw) < 1e-6 and abs((wp[1] - wm[1]) / (2 * h) - ddw) < 1e-4
        assert warmup_weight(0.0, length) == (0.0, 0.0, 0.0) and warmup_weight(length, length) == (1.0, 0.0, 0.0)
        assert warmup_weight(length * (1 - 1e-9), length)[0] == pytest.approx(1.0)
    assert warmup_weight(0.0, 0.0) == (1.0, 0.0, 0.0)

    ctrl = slc.PaperController(P, rejection="observer", rejection_gains=slc.RejectionGains(warmup=0.5))
    z0 = slc.paper_initial_state(P)
    x = ctrl.kernels.state_transform(z0, P)
    est = ctrl.estimator
    est.estimate(1.0, x)  # the first sample: w = 0 however large the estimate
    rng = np.random.default_rng(3)
    for k in range(1, 80):
        est.applied(z0, np.zeros(6), False)
        x = x.copy()
        x[RATES] += rng.normal(0, 0.01, 8)
        d, r, a = est.estimate(1.0 + 0.01 * k, x)
        w, dw, ddw = warmup_weight((1.0 + 0.01 * k) - 1.0, 0.5)
        o = est.obs
        assert np.allclose(d, w * o[OBS.d], rtol=1e-14, atol=0)
        assert np.allclose(r, w * o[OBS.r] + dw * o[OBS.d], rtol=1e-14, atol=1e-300)
        assert np.allclose(a, w * o[OBS.s] + 2 * dw * o[OBS.r] + ddw * o[OBS.d], rtol=1e-14, atol=1e-300)
        if k * 0.01 >= 0.5:
            assert np.array_equal(d, o[OBS.d]) and np.array_equal(a, o[OBS.s])


def test_an_outlier_measurement_moves_the_estimate_no_further_than_d_max():
    """RejectionGains.d_max (documented: 20 m/s², about 2 g) bounds the estimate: a reading 100 m/s off (a
    glitch of the sensor) takes that channel's d̂ to the bound, its rate to 0, and leaves the others alone."""
    ctrl = slc.PaperController(P, rejection="observer", rejection_gains=slc.RejectionGains(warmup=0.0))
    z0 = slc.paper_initial_state(P)
    x0 = ctrl.kernels.state_transform(z0, P)
    ctrl.estimator.estimate(0.0, x0)
    ctrl.estimator.applied(z0, np.zeros(6), False)
    x1 = x0.copy()
    x1[X.v] += [100.0, 0.0, 0.0]
    d, r, _ = ctrl.estimator.estimate(0.01, x1)
    assert d[0] == ctrl.rejection_gains.d_max == 20.0 and r[0] == 0.0
    assert np.all(np.abs(d[1:]) < 1.0)


@pytest.mark.parametrize("make, match", [
    (lambda: slc.PaperController(rejection="kalman"), r"rejection must be None or one of \('observer', 'integral'\)"),
    (lambda: slc.PaperController(thrust_limit=20.0), "thrust_limit is the rejecting law's model"),
    (lambda: slc.PaperController(rejection="observer", thrust_limit=-1.0), "thrust_limit must be > 0"),
    (lambda: slc.PaperController(rejection="integral", rejection_gains=slc.RejectionGains(k_i_p=3.0)),
     "k_i_p must be below k_p k_v"),
    (lambda: slc.RejectionGains(omega_p=0.0), "RejectionGains.omega_p must be a positive number"),
    (lambda: slc.RejectionGains(warmup=-1.0), "RejectionGains.warmup must be a number of seconds >= 0"),
])
def test_bad_rejection_settings_are_named(make, match):
    with pytest.raises(slc.ParameterError, match=match):
        make()


def test_a_stateful_law_refuses_continuous_feedback():
    with pytest.raises(slc.ParameterError, match="stateful .* runs sampled-data control only"):
        slc.simulate(slc.PaperController(rejection="observer"), slc.paper_initial_state(), t_final=0.1, dt=0.01)


# --- wind and drag a user can say (issue 32) ------------------------------------------------------
def _hover_forces():
    """Hover forces for the paper's system at rest: each vehicle its weight and its share of the load."""
    g = np.array([0.0, 0.0, P.g])
    return slc.controller(lambda t, z: np.concatenate([(P.m1 + P.w1 * P.m) * g, (P.m2 + P.w2 * P.m) * g]),
                          state_width=18)


@pytest.mark.parametrize("plant_cls", [slc.Plant, slc.MujocoPlant], ids=["model", "mujoco"])
def test_a_mean_wind_carries_a_free_system_along_at_its_speed(plant_cls):
    """Hover thrusts and a 2 m/s wind acting through drag: the only horizontal force is drag, so the centre of
    mass accelerates until it moves with the air, at the rate the drag coefficients set: M v' = -C (v - w)."""
    drag = slc.Drag(c_xy=1.5, c_z=1.5, load=0.5)
    res = slc.simulate(_hover_forces(), slc.paper_initial_state(P), t_final=10.0, control_rate=100, P=P,
                       plant=plant_cls(drag=drag, mean_wind=(2.0, 0.0, 0.0)))
    assert res.status.ok, res.status
    m = np.array([P.m, P.m1, P.m2])
    v = (m[0] * res.z[:, 9:12] + m[1] * res.z[:, 12:15] + m[2] * res.z[:, 15:18]) / m.sum()
    tau = m.sum() / (2 * 1.5 + 0.5)  # [s] the time constant of the centre of mass's speed
    want = 2.0 * (1 - np.exp(-res.t / tau))
    # to 1 % of the wind (the bodies swing relative to each other, and drag acts on each one's own speed)
    assert np.abs(v[:, 0] - want).max() < 0.01 * 2.0 and np.abs(v[:, 1]).max() < 0.01 * 2.0


def test_the_generic_airframes_drag_is_rotorpys_rule_at_its_own_hover():
    """RotorPy (rotorpy/vehicles/hummingbird_params.py): k_d = 1.19e-4 and k_z = 2.32e-4 N s/m per rad/s of
    summed rotor speed; the generic vehicles hover on four rotors of k_f = 8.5e-6 N/(rad/s)^2 carrying their
    weight and their share w_i of the load."""
    frame = slc.airframe("generic")
    k_f = frame.motors.k_f
    for i, (mi, wi) in enumerate(((P.m1, P.w1), (P.m2, P.w2))):
        speed = 4 * np.sqrt((mi + wi * P.m) * P.g / (4 * k_f))
        assert np.allclose(frame.drag.vehicle(i), [1.19e-4 * speed, 1.19e-4 * speed, 2.32e-4 * speed], rtol=2e-4)
    assert frame.drag == slc.Drag() and frame.quadrotor().drag == slc.Drag()


def test_rigid_vehicles_feel_their_drag_in_still_air_and_drag_off_removes_it():
    plain = slc.MujocoPlant(vehicles="rigid")
    assert plain.drag_model() == slc.Drag() and slc.MujocoPlant(vehicles="rigid", drag=False).drag_model() is None
    assert slc.MujocoPlant().drag_model() is None and slc.Plant().drag_model() is None  # point masses in still air
    assert slc.Plant(mean_wind=(1.0, 0.0, 0.0)).drag_model() == slc.Drag()  # moving air acts through drag
    with pytest.raises(slc.ParameterError, match="without drag the air cannot act"):
        slc.Plant(drag=False, mean_wind=(1.0, 0.0, 0.0))
    with pytest.raises(slc.ParameterError, match="mean_wind must be a finite"):
        slc.Plant(mean_wind="east")


def test_rigid_vehicles_on_mujoco_hold_their_course_in_still_air_with_drag():
    """The airframe's drag alone (still air) drags the paper's law ~44 cm off the circle on rigid vehicles; the
    rejecting law holds it to ~1.3 cm at a 1 ms engine step (docs/robustness.md has the numbers)."""
    zb0 = slc.paper_initial_state(P, attitude=True)
    out = {}
    for name, rej in (("paper", None), ("observer", "observer")):
        ctrl = slc.AttitudeController(P, rejection=rej, off_manifold="project")
        res = slc.simulate(ctrl, zb0, t_final=10.0, control_rate=100, plant=slc.MujocoPlant(vehicles="rigid",
                                                                                           timestep=1e-3))
        assert res.status.ok
        out[name] = (_error(ctrl, res)[-1], abs(np.degrees(res.x[-1, X.psi])))
    assert out["paper"][0] > 0.2 and out["observer"][0] < 0.03 and out["observer"][1] < 0.1


def test_the_command_line_flies_in_wind_with_rejection_and_records_it(tmp_path, capsys):
    import json

    from slungload_codegen.cli import load_scenario, main

    out = tmp_path / "run"
    assert main(["simulate", "--control-rate", "100", "--rejection", "observer", "--mean-wind", "1", "0", "0",
                 "--load-force", "0.5", "0", "0", "--t-final", "2", "--no-figures", "--out", str(out)]) == 0
    info = json.loads((out / "summary.json").read_text())["provenance"]
    assert info["rejection"]["estimator"] == "observer" and info["rejection"]["gains"]["omega_p"] == 7.0
    assert info["plant"]["mean_wind_m_s"] == [1.0, 0.0, 0.0] and info["plant"]["load_force_x"] == 0.5
    assert "drag" in info["plant"]  # the moving air acts through the airframe's drag
    scenario = load_scenario(out / "scenario.toml")
    assert scenario["rejection"] == "observer" and scenario["fixed"]["mean_wind_x"] == 1.0
    assert main(["simulate", "--wind", "0.5", "0", "0", "--t-final", "0.1", "--no-figures",
                 "--out", str(tmp_path / "old")]) == 0
    assert "--wind is a force on the load [N] (its new name: --load-force)" in capsys.readouterr().err
    assert main(["simulate", "--rejection", "observer", "--t-final", "0.1", "--no-figures",
                 "--out", str(tmp_path / "nope")]) == 2
    assert "runs sampled-data control; give a control rate" in capsys.readouterr().err
