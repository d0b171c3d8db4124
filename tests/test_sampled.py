"""Sampled-data control: the controller at k/rate only, its output held while the plant integrates."""

from __future__ import annotations

import ctypes
import json

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.kernels.clib import CPlant, CStop
from slungload_codegen.cli import main
from slungload_codegen.kernels.validate import project

P = slc.Params()
Z0 = slc.paper_initial_state(P)
ZB0 = slc.paper_initial_state(P, attitude=True)
# an upward gust on the load, larger than its weight, from t = 0.5 s
GUST = slc.Plant(force=lambda tt: np.outer(tt >= 0.5, [0, 0, 8.0, 0, 0, 0, 0, 0, 0]))


@pytest.mark.parametrize("engine", ["c", "python"])
def test_euler_with_one_substep_is_the_continuous_euler_run_bit_for_bit(engine):
    ctrl = slc.PaperController(P)
    continuous = slc.simulate(ctrl, Z0, t_final=3.0, dt=0.01, method="euler", engine=engine)
    sampled = slc.simulate(ctrl, Z0, t_final=3.0, control_rate=100, substeps=1, method="euler", engine=engine)
    assert np.array_equal(continuous.z, sampled.z) and np.array_equal(continuous.u, sampled.u)
    assert sampled.control_rate == 100 and sampled.substeps == 1 and continuous.substeps == 0


def test_between_samples_the_output_is_held_and_the_plant_integrated_with_rk4_substeps():
    """One control period rebuilt by hand: u_k = u_cl(t_k, z_k), then 20 RK4 steps of 1 ms of
    ż = Z(z, u_k), each projected; the stepper's next sample is that state."""
    ctrl = slc.PaperController(P)
    res = slc.simulate(ctrl, Z0, t_final=1.0, control_rate=50)
    assert res.substeps == 20 and np.allclose(np.diff(res.t), 0.02)
    k = slc.load_kernels("c")
    for i in (0, 17, 42):
        z, u = res.z[i].copy(), ctrl(res.t[i], res.z[i])
        assert np.array_equal(u, res.u[i])
        h = 0.02 / 20
        for _ in range(20):
            k1 = k.vector_field(z, u, P)
            k2 = k.vector_field(z + 0.5 * h * k1, u, P)
            k3 = k.vector_field(z + 0.5 * h * k2, u, P)
            k4 = k.vector_field(z + h * k3, u, P)
            z = project(z + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4), P.array())
        assert np.abs(z - res.z[i + 1]).max() < 1e-12


@pytest.mark.parametrize("case", ["force", "attitude", "plant"])
def test_the_c_stepper_and_the_python_loop_agree(case):
    if case == "attitude":
        ctrl, z0, plant = slc.AttitudeController(P), ZB0, None
    elif case == "plant":
        ctrl, z0 = slc.PaperController(P, off_manifold="project"), Z0
        plant = slc.Plant(noise_std=1e-3, seed=2, thrust_limit=22.0,
                          force=lambda t: np.outer(t >= 1.0, [1.0, 0, 0, 0, 0, 0, 0, 0, 0]))
    else:
        ctrl, z0, plant = slc.PaperController(P), Z0, None
    runs = [slc.simulate(ctrl, z0, t_final=3.0, control_rate=50, plant=plant, engine=e) for e in ("c", "python")]
    assert runs[0].status == runs[1].status and runs[0].status.ok
    assert np.abs(runs[0].z - runs[1].z).max() < 1e-12 and np.abs(runs[0].u - runs[1].u).max() < 1e-12
    if case == "plant":
        assert np.array_equal(runs[0].saturated, runs[1].saturated) and runs[0].saturated.any()


def test_a_slower_controller_tracks_worse_and_50_hz_breaks_the_yaw_claim():
    """The README's study in three points: the paper's |psi| < 0.1 deg fails at 50 Hz, holds at 100 Hz."""
    ctrl = slc.PaperController(P)
    err, psi = {}, {}
    for rate in (25, 50, 100, None):
        res = slc.simulate(ctrl, Z0, t_final=10.0, control_rate=rate) if rate else slc.simulate(ctrl, Z0)
        err[rate] = np.linalg.norm(res.z[-1, :3] - ctrl.trajectory.position(10.0))
        psi[rate] = abs(np.degrees(res.x[-1, 14]))
    assert err[25] > err[50] > err[100] > err[None]
    assert psi[50] > 0.1 > psi[100]


def test_a_cable_that_goes_slack_between_samples_stops_both_engines_there():
    ctrl = slc.PaperController(P)
    runs = [slc.simulate(ctrl, Z0, t_final=3.0, control_rate=5, plant=GUST, engine=e) for e in ("c", "python")]
    assert runs[0].status == runs[1].status
    s = runs[0].status
    assert s.code is slc.StatusCode.SLACK_CABLE and "between samples, after plant substep 100 of 200" in s.message
    assert s.time == pytest.approx(0.5) and len(runs[0].t) == 3  # samples at 0, 0.2, 0.4 s
    assert np.array_equal(runs[0].z, runs[1].z)


@pytest.mark.parametrize("kwargs, message", [
    (dict(dt=0.01, control_rate=50), "give dt .* or control_rate .*not both"),
    (dict(substeps=4), "give control_rate too"),
    (dict(control_rate=0.0), "control_rate must be a positive number"),
    (dict(control_rate=float("nan")), "control_rate must be a positive number"),
    (dict(control_rate=True), "control_rate must be a positive number"),
    (dict(control_rate=50, substeps=0), "substeps must be an integer in 1..1e6"),
    (dict(control_rate=50, substeps=2.5), "substeps must be an integer"),
])
def test_bad_sampling_arguments_are_named(kwargs, message):
    with pytest.raises(slc.ParameterError, match=message):
        slc.simulate(slc.PaperController(P), Z0, t_final=0.1, **kwargs)


def test_the_c_steppers_refuse_a_bad_sampling():
    k = slc.load_kernels("c")
    n = 2
    jets = np.ascontiguousarray(slc.PaperController(P).jets(np.arange(2 * n + 1) * 0.005))
    Pa, G = np.ascontiguousarray(P.array()), np.ascontiguousarray(slc.Gains().array())
    z, u, T = np.empty((n + 1, 18)), np.empty((n + 1, 6)), np.empty((n + 1, 2))
    nv, stop = ctypes.c_long(0), CStop()
    bad = CPlant(None, None, None, (ctypes.c_double * 2)(np.inf, np.inf), -1)
    code = k.lib.slungload_simulate_plant(n, 0.01, 1, Z0.ctypes.data, jets.ctypes.data, 15, Pa.ctypes.data,
                                          G.ctypes.data, ctypes.byref(bad), z.ctypes.data, u.ctypes.data,
                                          T.ctypes.data, None, ctypes.byref(nv), ctypes.byref(stop))
    assert code == slc.layout.SIM_OUTCOMES["BAD_ARGUMENT"] and nv.value == 0
    ajets = np.ascontiguousarray(slc.AttitudeController(P).jets(np.arange(2 * n + 1) * 0.005))
    zbar, v, ucl, rs = (np.empty((n + 1, w)) for w in (24, 8, 6, 6))
    forces = np.zeros((2 * n + 1, 9))
    with_forces = CPlant(None, forces.ctypes.data, None, (ctypes.c_double * 2)(np.inf, np.inf), 1)
    code = k.lib.slungload_simulate_attitude(n, 0.01, 1, ZB0.ctypes.data, ajets.ctypes.data, 18, Pa.ctypes.data,
                                             G.ctypes.data, ctypes.byref(with_forces), zbar.ctypes.data, v.ctypes.data,
                                             ucl.ctypes.data, rs.ctypes.data, T.ctypes.data, ctypes.byref(nv),
                                             ctypes.byref(stop))
    assert code == slc.layout.SIM_OUTCOMES["BAD_ARGUMENT"]


def test_the_command_line_runs_a_sampled_controller(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--control-rate", "50", "--t-final", "1", "--no-figures", "--out", str(out)]) == 0
    info = json.loads((out / "summary.json").read_text())
    assert info["control_rate_hz"] == 50 and info["substeps"] == 20 and info["samples"] == 51
    assert main(["simulate", "--control-rate", "50", "--dt", "0.01", "--no-figures", "--out", str(tmp_path / "x")]) == 2
    assert "not both" in capsys.readouterr().err
