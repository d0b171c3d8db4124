"""The air and the sensor (issue: realistic vehicles): Dryden turbulence against its analytic
statistics, linear drag against a hand-computed terminal velocity, the sensor's latency and rate as
the delay they are, on our model and on MuJoCo alike."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import welch

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError
from slungload_codegen.layout import Z
from slungload_codegen.sim.turbulence import Drag, Dryden, dryden_scales

P = slc.Params()


# --- Dryden turbulence -----------------------------------------------------------------------------
# MIL-HDBK-1797 (MIL-F-8785C) low altitude, moderate (W20 = 30 kt), h = 20 m = 65.6 ft, by hand: σ_w = 0.1 W20
# = 1.5433 m/s, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4 = 2.7734 m/s, L_u = 2 L_v = h/(0.177 + 0.000823 h)^1.2
# = 116.06 m, L_w = h/2 = 10 m: the handbook's numbers, written here, not read from the code under test
HANDBOOK_SIGMA = np.array([2.773401, 2.773401, 1.543332])
HANDBOOK_L = np.array([116.0619, 58.0310, 10.0000])


def _handbook_psd(f, V):
    """The handbook's one-sided spectra per Hz, S(f) = 2π Φ(Ω)/V at Ω = 2πf/V, with MIL-HDBK-1797's
    Φ_u = σ_u² (2L_u/π) / (1 + (L_u Ω)²) and Φ_v,w = σ² (2L/π) (1 + 12 (L Ω)²) / (1 + 4 (L Ω)²)², L = L_v, L_w."""
    out = []
    for j in range(3):
        x = 2 * np.pi * f * HANDBOOK_L[j] / V  # L Ω
        shape = 1 / (1 + x**2) if j == 0 else (1 + 12 * x**2) / (1 + 4 * x**2) ** 2
        out.append(4 * HANDBOOK_SIGMA[j] ** 2 * HANDBOOK_L[j] / V * shape)
    return np.stack(out, axis=1)


def test_dryden_has_the_handbooks_scales():
    sigma, L = dryden_scales(20.0, "moderate")
    assert np.allclose(sigma, HANDBOOK_SIGMA, rtol=1e-6) and np.allclose(L, HANDBOOK_L, rtol=1e-6)


def test_dryden_has_its_analytic_variances_and_spectra():
    """4000 s at 20 Hz (airspeed 10 m/s: the longest correlation time 6.7 s, ~600 of them), against the
    handbook's variances and spectra (HANDBOOK_*: numbers and formulas written here)."""
    d = Dryden("moderate", altitude=20.0, airspeed=10.0, seed=7, step=0.05)
    w = d.velocities(np.arange(0, 4000, 0.05))
    sigma = HANDBOOK_SIGMA
    assert np.allclose(d.variances(), sigma**2, rtol=1e-6)  # the filters' stationary variance is σ²
    assert np.allclose(w.var(axis=0), sigma**2, rtol=0.15)
    f, S = welch(w, fs=20, nperseg=4096, axis=0)
    band = (f > 0.01) & (f < 2.0)
    assert np.allclose(d.psd(f[band]), _handbook_psd(f[band], 10.0), rtol=1e-5)
    ratio = np.median(S[band] / _handbook_psd(f[band], 10.0), axis=0)
    assert np.all(np.abs(ratio - 1) < 0.12), ratio
    # the analytic PSD integrates to σ² (one-sided, per Hz)
    ff = np.linspace(0, 200, 400001)
    assert np.allclose(np.trapezoid(d.psd(ff), ff, axis=0), sigma**2, rtol=0.02)


def test_dryden_is_seeded_and_scales_with_its_intensity():
    t = np.arange(0, 5, 0.01)
    a, b = Dryden("light", seed=3).velocities(t), Dryden("light", seed=3).velocities(t)
    assert np.array_equal(a, b) and not np.array_equal(a, Dryden("light", seed=4).velocities(t))
    fine = Dryden("light", seed=3).velocities(np.arange(0, 5, 0.0005))  # the same gusts at any plant step
    assert np.allclose(fine[::20], a, atol=1e-12)
    light, severe = dryden_scales(10.0, "light")[0], dryden_scales(10.0, "severe")[0]
    assert np.allclose(severe, 3 * light)  # W20 = 45 kt against 15 kt
    assert np.allclose(dryden_scales(10.0, "light")[0][2], 0.1 * 15 * 0.514444)  # σ_w = 0.1 W20


# --- drag --------------------------------------------------------------------------------------------
def _hover_push(dF):
    """Hover forces (each vehicle carries its share w_i of the load) plus dF along x on each vehicle."""
    g = np.array([0.0, 0.0, P.g])

    def law(t, z):
        return np.concatenate([(P.m1 + P.w1 * P.m) * g + [dF, 0, 0], (P.m2 + P.w2 * P.m) * g + [dF, 0, 0]])
    return slc.controller(law, state_width=18)


@pytest.mark.parametrize("plant_cls", [slc.Plant, slc.MujocoPlant], ids=["model", "mujoco"])
def test_drag_gives_the_hand_computed_terminal_velocity(plant_cls):
    """M dv_cm/dt = 2 dF − Σ c_i v_i: the centre of mass settles at v_T = 2 dF / (2 c_xy + c_load)."""
    drag, dF = Drag(c_xy=1.5, c_z=1.5, load=0.5), 0.3
    res = slc.simulate(_hover_push(dF), slc.paper_initial_state(P), t_final=12.0, control_rate=100, P=P,
                       plant=plant_cls(drag=drag))
    assert res.status.ok, res.status
    m = np.array([P.m, P.m1, P.m2])
    v_cm = (m[0] * res.z[:, Z.v] + m[1] * res.z[:, Z.v1] + m[2] * res.z[:, Z.v2]) / m.sum()
    v_T = 2 * dF / (2 * drag.c_xy + drag.load)
    assert abs(v_cm[-1, 0] / v_T - 1) < 2e-3
    assert np.abs(v_cm[-1, 1:]).max() < 1e-3


def test_with_drag_the_engines_agree():
    ctrl = slc.PaperController(P)
    plant = dict(drag=Drag(), turbulence=Dryden("light", seed=2))
    ours = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=3.0, control_rate=100, substeps=10,
                        plant=slc.Plant(**plant))
    theirs = slc.simulate(slc.PaperController(P, off_manifold="project"), slc.paper_initial_state(P), t_final=3.0,
                          control_rate=100, plant=slc.MujocoPlant(**plant))
    # the same wind and drag on both: MuJoCo holds the drag over its 0.1 ms steps, ours is in the RK4 stages
    assert np.abs(ours.z - theirs.z).max() < 1e-4


# --- the sensor -------------------------------------------------------------------------------------
def _recording():
    seen = []
    ctrl = slc.PaperController(P, off_manifold="project")

    def law(t, z):
        seen.append(np.array(z))
        return ctrl(t, z)
    return slc.controller(law, state_width=18, off_manifold="project"), seen


@pytest.mark.parametrize("plant_cls", [slc.Plant, slc.MujocoPlant], ids=["model", "mujoco"])
@pytest.mark.parametrize("rate, latency, reading", [
    (None, 0.02, lambda k: max(k - 2, 0)),        # two control periods late
    (100.0, 0.005, lambda k: max(k - 1, 0)),      # readings at the samples, each 5 ms late: the one before
    (50.0, 0.0, lambda k: k - k % 2),             # a reading every other sample
    (50.0, 0.01, lambda k: max(k - 1, 0) // 2 * 2),
])
def test_the_sensor_delivers_the_state_its_latency_and_rate_say(plant_cls, rate, latency, reading):
    law, seen = _recording()
    res = slc.simulate(law, slc.paper_initial_state(P), t_final=0.3, control_rate=100, P=P,
                       plant=plant_cls(sensor_rate=rate, sensor_latency=latency))
    assert res.status.ok and len(seen) == len(res.t) == 31
    for k, z in enumerate(seen):  # (MuJoCo's states are projected onto the manifold first: 1e-8 m)
        assert np.allclose(z, res.z[reading(k)], rtol=0, atol=1e-12 if plant_cls is slc.Plant else 1e-7), k


def test_a_sensor_at_the_plant_steps_is_exactly_late():
    """Readings at every plant step (the default): 5 ms late is the state 5 ms before the sample,
    between samples.  Replaying the run's held inputs at 1 kHz on the same 1 ms plant steps gives the
    same trajectory with every plant step a sample: the controller saw its sample 5 steps before."""
    law, seen = _recording()
    res = slc.simulate(law, slc.paper_initial_state(P), t_final=0.2, control_rate=100, substeps=10, P=P,
                       plant=slc.Plant(sensor_latency=0.005))
    u = res.u.copy()
    replay = slc.controller(lambda t, z: u[min(int(round(t * 1000)) // 10, len(u) - 1)], state_width=18)
    fine = slc.simulate(replay, slc.paper_initial_state(P), t_final=0.2, control_rate=1000, substeps=1, P=P)
    assert np.allclose(fine.z[::10], res.z, rtol=0, atol=1e-13)  # the same trajectory
    for k in range(1, len(seen)):
        assert np.allclose(seen[k], fine.z[10 * k - 5], rtol=0, atol=1e-13), k
    assert np.array_equal(seen[0], res.z[0])  # before the first reading arrives: the first reading


def test_a_latency_is_a_delay_the_loop_feels():
    ctrl = slc.PaperController(P)
    errors = []
    for latency in (0.0, 0.005, 0.01):
        res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=10.0, control_rate=100,
                           plant=slc.Plant(sensor_latency=latency))  # readings at every 1 ms plant step
        errors.append(np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1])))
    assert errors[0] < errors[1] < errors[2]


@pytest.mark.parametrize("kwargs, match", [
    (dict(sensor_latency=0.0015), "whole number of plant steps"),
    (dict(sensor_rate=300.0), "whole number of plant steps"),
])
def test_a_sensor_off_the_plant_steps_is_named(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        slc.simulate(slc.PaperController(P), slc.paper_initial_state(P), t_final=0.1, control_rate=100,
                     plant=slc.Plant(**kwargs))


def test_what_the_c_stepper_cannot_run_is_named():
    with pytest.raises(ParameterError, match="needs sampled-data control"):
        slc.simulate(slc.PaperController(P), slc.paper_initial_state(P), t_final=0.1,
                     plant=slc.Plant(sensor_latency=0.01))
    with pytest.raises(ParameterError, match="run in the Python loop"):
        slc.simulate(slc.PaperController(P), slc.paper_initial_state(P), t_final=0.1, control_rate=100,
                     engine="c", plant=slc.Plant(drag=Drag()))
    with pytest.raises(ParameterError, match="intensity must be one of"):
        Dryden("extreme")
    with pytest.raises(ParameterError, match="Plant.turbulence must be"):
        slc.Plant(turbulence="dryden")


def test_the_command_line_flies_in_turbulence_with_a_late_sensor_and_records_it(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "slungload_codegen.cli", "simulate", "--scenario", "paper",
                           "--plant", "mujoco", "--vehicles", "rigid", "--control-rate", "100", "--turbulence",
                           "dryden", "--turbulence-intensity", "light", "--sensor-latency", "0.005", "--noise-std",
                           "0.001", "--t-final", "0.5", "--out", str(out), "--no-figures"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    plant = json.loads((out / "summary.json").read_text())["provenance"]["plant"]
    assert plant["turbulence"]["model"].startswith("dryden") and plant["turbulence"]["intensity"] == "light"
    assert plant["sensor"] == {"rate_hz": None, "latency_s": 0.005} and plant["drag"]["c_xy"] == [0.3234, 0.3878]
    assert plant["motors"]["tau"] == 0.03 and plant["motors"]["k_f"] == slc.Motors().k_f  # rotors and motors
    assert plant["inner_loop"]["loop"] == "geometric" and plant["inner_loop"]["k_R"] == slc.Quadrotor().k_R
    assert "turbulence = \"dryden\"" in (out / "scenario.toml").read_text()
