"""Results that describe themselves: scenario files, provenance in summary.json and trajectory.npz."""

from __future__ import annotations

import json

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.cli import main


def _run(tmp_path, name, *argv):
    out = tmp_path / name
    assert main(["simulate", "--no-figures", "--out", str(out), *argv]) == 0
    return out


def test_the_paper_scenario_is_a_shipped_file_and_the_default(tmp_path):
    from importlib.resources import files

    text = files("slungload_codegen").joinpath("scenarios/paper.toml").read_text()
    assert 'name = "paper"' in text and "[fixed]" in text
    default = np.load(_run(tmp_path, "a", "--t-final", "1") / "trajectory.npz")
    named = np.load(_run(tmp_path, "b", "--t-final", "1", "--scenario", "paper") / "trajectory.npz")
    direct = slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=1.0)
    assert np.array_equal(default["z"], named["z"]) and np.array_equal(default["z"], direct.z)


def test_a_result_writes_the_scenario_that_reproduces_it(tmp_path):
    first = _run(tmp_path, "first", "--t-final", "2", "--wind", "0.5", "0", "0.2", "--control-rate", "80",
                 "--noise-std", "1e-4", "--seed", "7", "--method", "euler")
    again = _run(tmp_path, "again", "--scenario", str(first / "scenario.toml"))
    a, b = np.load(first / "trajectory.npz"), np.load(again / "trajectory.npz")
    assert np.array_equal(a["z"], b["z"]) and np.array_equal(a["u"], b["u"])
    info = json.loads((again / "summary.json").read_text())
    assert info["control_rate_hz"] == 80 and info["provenance"]["method"] == "euler"


def test_summary_and_npz_record_what_produced_them(tmp_path):
    out = _run(tmp_path, "run", "--t-final", "0.5", "--load-mass-factor", "1.2", "--thrust-limit", "30")
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    assert prov["params"]["m"] == 0.5 and prov["gains"]["k_r"] == 2.5 and prov["trajectory"]["name"] == "paper"
    assert prov["plant"] == {"load_mass_factor": 1.2, "thrust_limit": 30.0, "engine": "model", "cables": "taut"}
    assert prov["method"] == "rk4" and prov["dt"] == 0.01 and prov["backend"] == "c"
    assert prov["version"] == slc.__version__ and len(prov["generated"]["files_sha256"]) == 64
    assert prov["generated"]["source_hash"] == slc.load_kernels("numpy").manifest["source_hash"]
    assert prov["command"][:2] == ["slungload", "simulate"] and "--load-mass-factor" in prov["command"]
    npz = np.load(out / "trajectory.npz")
    assert list(npz["state_labels"][:4]) == ["p_x", "p_y", "p_z", "p1_x"] and len(npz["input_labels"]) == 6
    assert np.allclose(npz["p_star"], slc.trajectories.paper().position(npz["t"]))
    assert json.loads(str(npz["provenance"])) == prov


def test_a_scenario_sets_what_a_sweep_axis_sets(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "tilted"\nt_final = 1.0\n[fixed]\ntheta0_deg = 25.0\n"gain.k_p" = 2.0\n')
    out = _run(tmp_path, "run", "--scenario", str(spec))
    x0 = np.load(out / "trajectory.npz")["x"][0]
    assert abs(np.degrees(x0[12]) - 25.0) < 1e-9
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    assert prov["gains"]["k_p"] == 2.0 and prov["scenario"]["name"] == "tilted"


@pytest.mark.parametrize("content, message", [
    ("t_final = 1.0\n[axes]\ntheta0_deg = {values = [1.0]}\n", "unknown scenario keys: \\['axes'\\]"),
    ("[fixed]\nwindx = 1.0\n", "unknown scenario value 'windx'"),
    ("t_final = -1.0\n", "t_final must be positive"),
    ("t_final = \n", "not a readable TOML file"),
    ("attitude = 1\n", "attitude must be true or false"),
])
def test_a_bad_scenario_file_is_named(tmp_path, capsys, content, message):
    spec = tmp_path / "bad.toml"
    spec.write_text(content)
    assert main(["simulate", "--no-figures", "--scenario", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slungload: error: ") and __import__("re").search(message, err), err
    assert not (tmp_path / "o").exists()


def test_an_attitude_scenario_runs_the_attitude_loop(tmp_path):
    spec = tmp_path / "att.toml"
    spec.write_text('name = "att"\nt_final = 0.5\nattitude = true\n')
    out = _run(tmp_path, "att", "--scenario", str(spec))
    npz = np.load(out / "trajectory.npz")
    assert npz["zbar"].shape == (51, 24) and "attitude = true" in (out / "scenario.toml").read_text()


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<?xml")])
def test_figures_can_be_written_as_pdf_or_svg(tmp_path, fmt, magic):
    out = tmp_path / fmt
    assert main(["simulate", "--t-final", "0.5", "--figure-format", fmt, "--out", str(out)]) == 0
    panels = sorted(p.name for p in out.glob(f"fig3*.{fmt}"))
    assert len(panels) == 6 and (out / f"fig3f_tensions.{fmt}").read_bytes().startswith(magic)
