"""The MuJoCo plant's engine steps in C (sim/mujoco_steps.c) against the Python loop they replace
(sim/mujoco_engine.py), which stays the reference: the same engine, the same inner loops, motors,
drag, forces and sensor, so the same runs to rounding (the mixer's inverse is a matrix in C and a
solve in NumPy: 3e-13 m)."""

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError, SlungloadError
from slungload_codegen.sim import mujoco_engine

P = slc.Params()
ZBAR0 = slc.paper_initial_state(P, attitude=True)
Z0 = slc.paper_initial_state(P)
AIR = dict(turbulence=slc.Dryden(intensity="moderate", seed=5), sensor_latency=0.005, noise_std=1e-3)


def _both(ctrl, z0, t_final, **plant):
    runs = [slc.simulate(ctrl, z0, t_final=t_final, control_rate=100, engine=e, plant=slc.MujocoPlant(**plant))
            for e in ("python", "c")]
    assert runs[0].status.code == runs[1].status.code and len(runs[0].t) == len(runs[1].t)
    return runs


@pytest.mark.parametrize("quadrotor", [slc.Quadrotor(), slc.Quadrotor(loop="rate"), slc.Quadrotor(motors=None)],
                         ids=["geometric+motors", "rate+motors", "geometric, no motors"])
def test_rigid_vehicles_fly_the_same_in_c_and_python(quadrotor):
    py, c = _both(slc.AttitudeController(P, off_manifold="project"), ZBAR0, 1.0, vehicles="rigid",
                  quadrotor=quadrotor, force=slc.gust((1.0, 0.0, 2.0), 0.3, 0.2), **AIR)
    assert py.status.ok
    assert np.abs(py.zbar - c.zbar).max() < 1e-9
    assert np.abs(py.tensions - c.tensions).max() < 1e-6 and np.array_equal(py.saturated, c.saturated)
    assert np.abs(py.zbar[-1] - py.zbar[0]).max() > 0.1  # it flew


def test_point_masses_go_slack_the_same_in_c_and_python():
    py, c = _both(slc.PaperController(P, off_manifold="project"), Z0, 6.0, force=slc.gust((0, 0, 6), 4.0, 0.3))
    assert py.slack and len(py.slack) == len(c.slack)
    assert np.array_equal(py.z, c.z) and np.array_equal(py.tensions, c.tensions)
    assert [(s.start, s.end, s.max_shortening) for s in py.slack] == [(s.start, s.end, s.max_shortening)
                                                                       for s in c.slack]


def test_engine_c_names_why_it_cannot_run(monkeypatch):
    monkeypatch.setattr(mujoco_engine, "c_engine_steps", lambda: "no compiler here")
    ctrl = slc.PaperController(P)
    with pytest.raises(SlungloadError, match=r"engine='c' on the MuJoCo plant.*no compiler here"):
        slc.simulate(ctrl, Z0, t_final=0.05, control_rate=100, engine="c", plant=slc.MujocoPlant())
    res = slc.simulate(ctrl, Z0, t_final=0.05, control_rate=100, plant=slc.MujocoPlant())  # auto: Python
    assert res.status.ok
    with pytest.raises(ParameterError, match="engine='fast'"):
        slc.simulate(ctrl, Z0, t_final=0.05, control_rate=100, engine="fast", plant=slc.MujocoPlant())
