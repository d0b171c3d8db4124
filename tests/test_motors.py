"""Rotors and motors of the rigid vehicles (slc.Motors): the mixer inverts the rotors' wrench, each
motor is the first-order lag it says, and a vehicle with instant motors flies as with direct
thrust and torques."""

import math

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError
from slungload_codegen.sim.mujoco import Quadrotor


def test_the_mixer_inverts_the_rotors_wrench():
    m = slc.Motors()
    for U, tau in ((16.0, (0.0, 0.0, 0.0)), (20.0, (0.3, -0.2, 0.05)), (12.0, (-0.5, 0.4, -0.1))):
        assert np.allclose(m.wrench(m.mix(U, tau)), [U, *tau], rtol=1e-12, atol=1e-12)
    # by hand: rotor 2 (+y) alone makes τx = arm f2, rotor 3 (−x) τy = arm f3, rotors 1, 3 spin with +k_m
    f = np.array([0.0, 2.0, 0.0, 0.0])
    assert np.allclose(m.wrench(np.sqrt(f / m.k_f)), [2.0, m.arm * 2.0, 0.0, -m.k_m / m.k_f * 2.0])
    top = m.mix(1e4, (0, 0, 0))  # beyond the rotors' range: every speed at its limit
    assert np.allclose(top, m.omega_max)


def test_a_motor_is_a_first_order_lag():
    """ω(t) = ω_c + (ω_0 − ω_c) e^{−t/τ}: after τ, 63.2 % of a step; after 5 τ, 99.3 %."""
    m = slc.Motors(tau=0.03)
    omega, command, h = np.full(4, 600.0), np.full(4, 900.0), 1e-4
    trace = [omega]
    for _ in range(1500):
        omega = m.step(omega, command, h)
        trace.append(omega)
    t = np.arange(len(trace)) * h
    want = 900.0 - 300.0 * np.exp(-t / 0.03)
    assert np.allclose(np.array(trace)[:, 0], want, rtol=1e-12)
    assert abs((trace[300][0] - 600) / 300 - (1 - math.exp(-1))) < 1e-12


def test_instant_motors_fly_as_direct_thrust_and_torques():
    att = slc.AttitudeController(slc.Params())
    zbar0 = slc.paper_initial_state(attitude=True)
    runs = [slc.simulate(att, zbar0, t_final=1.0, control_rate=100,
                         plant=slc.MujocoPlant(vehicles="rigid", quadrotor=Quadrotor(motors=motors)))
            for motors in (None, slc.Motors(tau=1e-7), slc.Motors())]
    assert all(r.status.ok for r in runs)
    assert np.abs(runs[0].z - runs[1].z).max() < 1e-4  # the mixer and the wrench add nothing
    assert np.abs(runs[0].z - runs[2].z).max() > 10 * np.abs(runs[0].z - runs[1].z).max()  # a 30 ms lag shows


def test_bad_motors_are_named():
    with pytest.raises(ParameterError, match="Motors.tau must be a positive number"):
        slc.Motors(tau=0)
    with pytest.raises(ParameterError, match="omega_min must be in"):
        slc.Motors(omega_min=2000.0)
    with pytest.raises(ParameterError, match="Quadrotor.motors must be"):
        Quadrotor(motors="yes")


def test_the_rotors_range_holds_on_its_lower_side_too():
    """A wrench the rotors cannot make from below is clipped at the slowest speed the motor turns
    (its datasheet's idle, omega_min), never below: no rotor pulls down."""
    m = slc.Motors(omega_min=300.0)
    assert np.array_equal(m.mix(0.0, (0.0, 0.0, 0.0)), np.full(4, 300.0))  # no thrust asked: idle speed
    assert np.array_equal(m.mix(-50.0, (0.0, 0.0, 0.0)), np.full(4, 300.0))  # a pull down: still idle
    w = m.mix(8.0, (0.0, 0.0, -2.0))  # a yaw torque beyond what two rotors at idle leave to the others
    assert w.min() == 300.0 and w.max() > 300.0
    assert np.isclose(m.wrench(np.full(4, 300.0))[0], 4 * m.k_f * 300.0**2)  # idle thrust: 4 k_f w_min^2


def _python_and_c_engines_fly(q, t_final, gust_start):
    """The same 100 Hz attitude-law run on rigid vehicles ``q`` under a 2 N gust from ``gust_start`` to 0.2 s,
    with the MuJoCo engine steps in Python and in C; they agree to 1e-9 m (and nothing is non-finite)."""
    ctrl = slc.AttitudeController(slc.Params(), off_manifold="project")
    zb0 = slc.paper_initial_state(attitude=True)
    gust = slc.gust((0.0, 2.0, 0.0), gust_start, 0.2)
    runs = [slc.simulate(ctrl, zb0, t_final=t_final, control_rate=100, engine=e,
                         plant=slc.MujocoPlant(vehicles="rigid", quadrotor=q, force=gust))
            for e in ("python", "c")]
    assert runs[0].status.code == runs[1].status.code and len(runs[0].t) == len(runs[1].t) > 10
    assert np.isfinite(runs[1].zbar).all() and np.abs(runs[0].zbar - runs[1].zbar).max() < 1e-9
    return runs[0]


def test_torques_and_thrusts_saturate_alike_on_both_sides_in_c_and_python():
    """A tiny torque limit (2 mN m) and a gust make the inner loop saturate both ways on every axis; the
    C engine steps and their Python reference then clip at -limit and +limit alike (a lower clip dropped
    in either would show here: the bodies turn differently)."""
    run = _python_and_c_engines_fly(Quadrotor(torque_limit=(0.002, 0.002, 0.002)), 0.5, 0.1)
    assert run.saturated.any()


def test_rotor_thrusts_clip_at_the_idle_floor_alike_in_c_and_python():
    """An idle speed just under hover (640 rad/s, 3.5 N a rotor) and the start's attitude errors make the
    mixer ask some rotors for less than the floor; the C engine steps and their Python reference then hold
    those rotors at k_f omega_min^2 alike (a floor dropped in C would command the square root of a thrust
    below it, or of a negative one, and the bodies would turn differently)."""
    run = _python_and_c_engines_fly(Quadrotor(motors=slc.Motors(omega_min=640.0)), 0.3, 0.05)
    assert run.saturated.any()  # the floor was active (at the default idle, 50 rad/s, nothing saturates here)
