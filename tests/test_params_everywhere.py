"""Physical parameters (SPEC §1) set the system from a scenario's ``[params]``, the command line's
``--param`` and a sweep's ``param.NAME`` axes, for the controller's model and the true plant alike."""

from __future__ import annotations

import json

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.cli import load_scenario, main
from slungload_codegen.studies.spec import spec_hash, validate_scenario, validate_spec


def _simulate(tmp_path, name, *argv):
    out = tmp_path / name
    assert main(["simulate", "--no-figures", "--out", str(out), *argv]) == 0
    return out


def test_a_scenario_sets_the_system_and_its_provenance_records_it(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "heavy"\nt_final = 1.0\n[params]\nm1 = 1.0\nm2 = 1.0\nl1 = 1.5\nl2 = 1.5\n'
                    'w1 = 0.3\nw2 = 0.7\n[fixed]\ncontrol_rate = 100\n')
    out = _simulate(tmp_path, "run", "--scenario", str(spec))
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    assert prov["params"] == {"m": 0.5, "m1": 1.0, "m2": 1.0, "l1": 1.5, "l2": 1.5, "w1": 0.3, "w2": 0.7, "g": 9.81}
    assert prov["scenario"]["params"]["l1"] == 1.5 and prov["plant"] == {"engine": "model", "cables": "taut"}
    npz = np.load(out / "trajectory.npz")
    z, T = npz["z"], npz["tensions"]
    # the cables have the scenario's lengths, and the tensions the ratio of its weights at every sample
    # (T_i = m T w_i/|N|, SPEC §5: the law the controller computes with the scenario's model)
    assert np.allclose(np.linalg.norm(z[:, 3:6] - z[:, 0:3], axis=1), 1.5, rtol=1e-9)
    assert np.allclose(np.linalg.norm(z[:, 6:9] - z[:, 0:3], axis=1), 1.5, rtol=1e-9)
    assert np.allclose(T[:, 0] / T[:, 1], 0.3 / 0.7, rtol=1e-9)
    again = _simulate(tmp_path, "again", "--scenario", str(out / "scenario.toml"))
    assert np.array_equal(np.load(again / "trajectory.npz")["z"], z)


def test_the_command_line_sets_a_parameter_over_the_scenario(tmp_path):
    out = _simulate(tmp_path, "run", "--t-final", "0.2", "--param", "l2=0.9", "--param", "m=0.7")
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    assert prov["params"]["l2"] == 0.9 and prov["params"]["m"] == 0.7 and prov["params"]["l1"] == 0.5
    direct = slc.simulate(slc.PaperController(slc.Params(l2=0.9, m=0.7)), slc.paper_initial_state(slc.Params(l2=0.9)),
                          t_final=0.2)
    assert np.array_equal(np.load(out / "trajectory.npz")["z"], direct.z)


@pytest.mark.parametrize("argv, words", [
    (["--param", "mass=1"], "NAME one of m, m1, m2"),
    (["--param", "m1"], "must be NAME=VALUE"),
    (["--param", "m1=nan"], "must be finite"),
])
def test_a_bad_parameter_flag_is_named(tmp_path, argv, words, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--out", str(tmp_path / "x"), *argv])
    assert words in capsys.readouterr().err


@pytest.mark.parametrize("table, words", [
    ({"mass": 1.0}, r"unknown \[params\] \['mass'\]"),
    ({"m1": -1.0}, "mass m1 must be positive"),
    ({"w1": 0.5}, "w1 \\+ w2 must be 1"),
    ({"g": "9.81"}, "params g must be a number"),
])
def test_bad_params_tables_are_refused_before_any_run(tmp_path, table, words):
    with pytest.raises(slc.ParameterError, match=words):
        validate_scenario({"params": table})


def test_each_parameter_is_a_sweep_axis_and_the_weights_are_not():
    spec = {"t_final": 1.0, "axes": {"param.m1": {"values": [0.7, 1.4, 2.8]}, "param.l2": {"values": [0.6, 0.8]}}}
    res = slc.sweep(spec)
    assert len(res.rows) == 6 and {r["status"] for r in res.rows} <= {"converged", "not_converged"}
    # the vehicles' masses and the cables' lengths change how the loop converges (the load's tensions
    # do not depend on them: T_i = m T w_i/|N|), so every run's final error is its own
    assert len(set(np.round(res.column("final_error"), 12))) == 6
    with pytest.raises(slc.ParameterError, match="weights cannot be sweep axes"):
        validate_spec({"axes": {"param.w1": {"values": [0.3, 0.4]}}})
    with pytest.raises(slc.ParameterError, match="outside its physical range"):
        validate_spec({"axes": {"param.l1": {"values": [0.5, -1.0]}}})


def test_a_spec_without_params_keeps_its_hash():
    """Result folders of sweeps written before [params] existed still resume."""
    spec = validate_spec({"axes": {"theta0_deg": {"values": [20.0]}}})
    assert spec["params"] == {}
    assert spec_hash(spec) == spec_hash({k: v for k, v in spec.items() if k != "params"})
    assert spec_hash(validate_spec({"axes": {"theta0_deg": {"values": [20.0]}}, "params": {"m": 0.6}})) != spec_hash(spec)


def test_the_scenario_file_of_a_result_reads_back_with_its_params(tmp_path):
    out = _simulate(tmp_path, "run", "--t-final", "0.1", "--param", "g=9.80665")
    assert load_scenario(out / "scenario.toml")["params"] == {"g": 9.80665}


def test_a_spec_on_our_model_keeps_its_hash_with_the_plant_keys():
    spec = validate_spec({"axes": {"theta0_deg": {"values": [20.0]}}})
    assert (spec["plant"], spec["vehicles"]) == ("model", "point")
    legacy = {k: v for k, v in spec.items() if k not in ("params", "plant", "vehicles")}
    assert spec_hash(spec) == spec_hash(legacy)
