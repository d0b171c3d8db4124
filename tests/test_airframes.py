"""Airframe presets (slc.airframe, slungload_codegen/airframes/*.toml): the generic one is the
defaults, the Hummingbird carries the numbers of its cited source, scenarios and the command line
fly them and record them, and a bad file is named."""

import json
import subprocess
import sys

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError
from slungload_codegen.studies.spec import validate_scenario

P = slc.Params()


def test_the_generic_airframe_is_the_paper_vehicles_and_the_defaults():
    g = slc.airframe("generic")
    assert g.quadrotor() == slc.Quadrotor() and g.motors == slc.Motors() and g.drag == slc.Drag()
    assert (g.params["m1"], g.params["m2"]) == (P.m1, P.m2)
    assert "Pereira & Dimarogonas" in g.source and set(slc.AIRFRAMES) >= {"generic", "hummingbird"}


def test_the_hummingbird_carries_the_rotors_numbers_of_its_source():
    """RotorS hummingbird.xacro: mass 0.68 kg, inertia (0.007, 0.007, 0.012), arm 0.17 m,
    motor_constant 8.54858e-06, moment_constant 0.016, max_rot_velocity 838 rad/s."""
    h = slc.airframe("hummingbird")
    q = h.quadrotor()
    assert h.params == {"m1": 0.68, "m2": 0.68}
    assert np.array_equal(q.inertias(None), [[0.007, 0.007, 0.012]] * 2)
    m = q.motors
    assert (m.k_f, m.arm, m.omega_max) == (8.54858e-06, 0.17, 838.0)
    assert abs(m.k_m / m.k_f - 0.016) < 1e-12
    assert abs(m.wrench(np.full(4, m.omega_max))[0] - 24.01) < 0.01  # the most thrust, 4 k_f w_max^2 [N]
    assert "rotors_simulator" in h.source and q.airframe == "hummingbird"


def test_a_scenario_flies_the_hummingbird_on_mujoco_and_records_it(tmp_path):
    scenario = tmp_path / "hb.toml"
    scenario.write_text('plant = "mujoco"\nvehicles = "rigid"\nairframe = "hummingbird"\nt_final = 1.0\n'
                        '[fixed]\ncontrol_rate = 100\n')
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "slungload_codegen.cli", "simulate", "--scenario", str(scenario),
                           "--out", str(out), "--no-figures"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    info = json.loads((out / "summary.json").read_text())
    prov = info["provenance"]
    assert prov["plant"]["airframe"]["name"] == "hummingbird" and "hummingbird.xacro" in prov["plant"]["airframe"]["source"]
    assert prov["params"]["m1"] == 0.68 and prov["plant"]["motors"]["omega_max"] == 838.0
    assert 'mass="0.68"' in (out / "model.xml").read_text()  # the engine's bodies are the airframe's
    assert max(info["max_tension_N"]) < 10 and info["status"] == "completed"


def test_an_airframe_file_of_ones_own(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('name = "mine"\nsource = "measured on the bench, 2026"\n[params]\nm1 = 1.1\nm2 = 1.2\n'
                 '[body]\nradii_of_gyration = [0.1, 0.1, 0.14]\n[motors]\ntau = 0.02\n')
    a = slc.airframe(str(f))
    q = a.quadrotor()
    assert q.motors.tau == 0.02 and q.motors.k_f == slc.Motors().k_f and q.airframe == "mine"
    assert np.allclose(q.inertias(slc.params.param_array(slc.Params(m1=1.1, m2=1.2))),
                       [[1.1 * 0.01, 1.1 * 0.01, 1.1 * 0.0196], [1.2 * 0.01, 1.2 * 0.01, 1.2 * 0.0196]])


@pytest.mark.parametrize("text, match", [
    ('source = "x"\n[body]\nmass = 1.0\n', r"unknown keys \['body.mass'\]"),
    ('[params]\nm1 = 1.0\n', "give its source"),
    ('source = "x"\n[params]\nm1 = -1.0\n', "params.m1 must be a positive number"),
    ('source = "x"\n[motors]\ntau = 0\n', "Motors.tau must be a positive number"),
    ('source = "x"\n[body]\ninertia = [1, 2]\n', "body.inertia must be 3 positive numbers"),
    ('source = "x"\n[body]\ninertia = ["a", "b", "c"]\n', "body.inertia must be 3 positive numbers"),
    ('source = "x"\n[body\n', "airframe .*bad.toml"),
])
def test_a_bad_airframe_file_is_named(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=match):
        slc.airframe(str(f))


def test_airframes_need_rigid_vehicles_on_mujoco_and_a_known_name():
    with pytest.raises(ParameterError, match="unknown airframe 'dji'.*generic"):
        slc.airframe("dji")
    with pytest.raises(ParameterError, match="needs plant = 'mujoco' and vehicles = 'rigid'"):
        validate_scenario({"airframe": "hummingbird"})
    with pytest.raises(ParameterError, match="unknown airframe"):
        validate_scenario({"airframe": "dji", "plant": "mujoco", "vehicles": "rigid", "fixed": {"control_rate": 100}})


def test_an_edited_airframe_file_is_read_again(tmp_path, monkeypatch):
    """Issue 33: the cache was keyed by the string, so an edit (or the same relative path from another
    directory) silently flew the old masses."""
    f = tmp_path / "mine.toml"
    f.write_text('source = "bench"\n[params]\nm1 = 1.1\nm2 = 1.2\n')
    assert slc.airframe(str(f)).params == {"m1": 1.1, "m2": 1.2}
    f.write_text('source = "bench"\n[params]\nm1 = 1.3\nm2 = 1.2\n')  # the same size, the same second
    assert slc.airframe(str(f)).params == {"m1": 1.3, "m2": 1.2}
    for folder, m1 in (("a", 0.9), ("b", 2.5)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "rel.toml").write_text(f'source = "bench"\n[params]\nm1 = {m1}\nm2 = 1.0\n')
    for folder, m1 in (("a", 0.9), ("b", 2.5)):
        monkeypatch.chdir(tmp_path / folder)
        assert slc.airframe("rel.toml").params["m1"] == m1


def test_an_own_file_with_a_shipped_name_is_credited_with_its_own_source(tmp_path):
    f = tmp_path / "copy.toml"
    f.write_text('name = "hummingbird"\nsource = "my own measurements"\n[params]\nm1 = 0.7\nm2 = 0.7\n')
    q = slc.airframe(str(f)).quadrotor()
    from slungload_codegen.outputs.report import _plant_record

    record = _plant_record(slc.MujocoPlant(vehicles="rigid", quadrotor=q))
    assert record["airframe"] == {"name": "hummingbird", "source": "my own measurements"}
    shipped = _plant_record(slc.MujocoPlant(vehicles="rigid", quadrotor=slc.airframe("hummingbird").quadrotor()))
    assert "hummingbird.xacro" in shipped["airframe"]["source"]


@pytest.mark.parametrize("bad", [["generic"], 3, None, b"generic"])
def test_an_airframe_that_is_not_a_name_is_named(bad):
    with pytest.raises(ParameterError, match="airframe must be a name .* or the path of a .toml file"):
        slc.airframe(bad)


@pytest.mark.parametrize("kw, match", [
    (dict(gyration="abc"), "gyration must be 3 positive radii"),
    (dict(gyration=[0.1, "a", 0.2]), "gyration must be 3 positive radii"),
    (dict(inertia="abc"), r"inertia must be \(2, 3\)"),
    (dict(torque_limit="abc"), "torque_limit must be one or 3 numbers"),
    (dict(torque_limit=[1, 1]), "torque_limit must be one or 3 numbers"),
    (dict(airframe=3), "airframe and airframe_source must be strings"),
])
def test_a_quadrotor_of_wrong_types_is_named(kw, match):
    with pytest.raises(ParameterError, match=match):
        slc.Quadrotor(**kw)
