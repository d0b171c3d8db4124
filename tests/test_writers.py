"""Every writer takes every result, embeds text safely, and writes files that read back as what ran.

* A run that stops at t = 0 (no sample) still gets its folder: figures, viewer, summary, scenario.
* Text in ``viewer.html`` (a stop message, a scenario name) is escaped for its context and cannot
  close the script or fill another slot of the template.
* ``scenario.toml`` reads back as the whole scenario that ran (every key, any Unicode) and reruns
  it bit for bit; the command line's numbers and files are checked with clear errors.
"""

from __future__ import annotations

import html
import json
import re
import zipfile

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.outputs.animation import animate
from slungload_codegen.cli import load_scenario, main
from slungload_codegen.studies.spec import SCENARIO_KEYS, load_spec
from slungload_codegen.outputs.viewer import script_json, viewer_html

P = slc.Params()
Z0 = slc.paper_initial_state(P)


def _simulate(tmp_path, name, *argv, code=0):
    out = tmp_path / name
    rc = main(["simulate", "--out", str(out), *argv])
    assert rc == code if code is not None else rc in (0, 3)
    return out


# --- zero samples ---------------------------------------------------------------------------------
def test_a_run_that_stops_at_its_start_still_writes_its_folder(tmp_path, capsys):
    out = _simulate(tmp_path, "stopped", "--wind", "1e300", "0", "0", "--t-final", "1", "--animate", code=3)
    info = json.loads((out / "summary.json").read_text())
    assert info["status"] == "slack_cable" and info["samples"] == 0 and info["t_end"] == 0.0
    assert "stopped before its first sample" in capsys.readouterr().out
    page = (out / "viewer.html").read_text()
    assert "no samples to play" in page and '"t":[]' in page
    assert {p.name for p in out.glob("fig3*.png")} >= {"fig3c_position_error.png", "fig3f_tensions.png"}
    with pytest.raises(slc.SlungloadError, match="holds no sample"):
        animate(out, fmt="gif", fps=15.0)
    assert load_scenario(out / "scenario.toml")["fixed"]["load_force_x"] == 1e300  # --wind: the force's old name


def test_the_python_writers_take_an_empty_result(tmp_path):
    res = slc.simulate(slc.PaperController(P), Z0, t_final=1.0, plant=slc.Plant(force=[0, 0, 1e300] + [0] * 6))
    assert len(res.t) == 0 and not res.status.ok
    assert "no samples to play" in viewer_html(res, slc.trajectories.paper())
    fig = res.plot(slc.trajectories.paper())
    assert fig.axes and str(res.status) in fig.axes[0].get_title()


# --- embedding ------------------------------------------------------------------------------------
HOSTILE = '</script><script>alert("x")</script><!-- __DATA__ & __CONFIG__ \u2028'


def _script(page: str) -> str:
    scripts = re.findall(r"<script>(.*?)</script>", page, flags=re.S)
    assert len(scripts) == 1, "the page has exactly one script element"
    return scripts[0]


def test_a_hostile_stop_message_stays_data():
    def refuse(t, z):
        raise slc.DomainError(HOSTILE)

    res = slc.simulate(slc.controller(refuse), Z0, t_final=0.1)
    assert HOSTILE in res.status.message
    page = viewer_html(res, title=HOSTILE)
    script = _script(page)
    assert page.count("</script>") == 1 and "<!--" not in script and "\u2028" not in script
    data = json.loads(re.search(r"const D = (.*?);\n", script).group(1))
    assert data["status"] == str(res.status)  # the message survives, as data
    title = re.search(r"<title>(.*?)</title>", page, flags=re.S).group(1)
    assert html.unescape(title) == HOSTILE and "<" not in title


def test_the_template_is_filled_in_one_pass():
    res = slc.simulate(slc.PaperController(P), Z0, t_final=0.05)
    page = viewer_html(res, title="__DATA__ run __CONFIG__")
    assert re.search(r"<title>(.*?)</title>", page).group(1) == "__DATA__ run __CONFIG__"
    assert page.count('"t":[0.0,0.01') == 1


@pytest.mark.parametrize("value", ["</script>", "a<!--b", "x & y", "\u2028\u2029", "😀 ünïcödé", {"k": "<b>"}])
def test_script_json_reads_back_as_the_same_value(value):
    text = script_json(value)
    assert json.loads(text) == value and "<" not in text and ">" not in text and "&" not in text


# --- round trips ----------------------------------------------------------------------------------
def test_a_scenario_file_reads_back_as_the_whole_scenario_and_reruns_bit_for_bit(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "drop 😀 \\"quoted\\" \\\\ tab\\t"\nt_final = 0.5\nbackend = "numpy"\nseed = 5\n'
                    '[fixed]\nnoise_std = 1e-4\ncontrol_rate = 50.0\nwind_x = -1e3\n'
                    'gust_z = 2.0\ngust_start = 0.1\ngust_duration = 0.05\n', encoding="utf-8")
    ran = load_scenario(spec)
    first = _simulate(tmp_path, "first", "--scenario", str(spec), "--no-figures", "--load-force", "0.5", "0", "0",
                      code=None)
    written = load_scenario(first / "scenario.toml")
    kept = {k: v for k, v in ran["fixed"].items() if not k.startswith("wind_")}  # the flag replaces the file's force
    expected = dict(ran, fixed=dict(kept, load_force_x=0.5, load_force_y=0.0, load_force_z=0.0))
    assert {k: written[k] for k in SCENARIO_KEYS} == {k: expected[k] for k in SCENARIO_KEYS}
    assert written["name"].startswith("drop 😀") and written["backend"] == "numpy"
    prov = json.loads((first / "summary.json").read_text())["provenance"]
    assert prov["scenario"] == {k: written[k] for k in SCENARIO_KEYS} and prov["backend"] == "numpy"
    again = _simulate(tmp_path, "again", "--scenario", str(first / "scenario.toml"), "--no-figures", code=None)
    a, b = np.load(first / "trajectory.npz"), np.load(again / "trajectory.npz")
    assert len(a["t"]) and all(np.array_equal(a[k], b[k]) for k in ("t", "z", "u", "tensions", "x"))


def test_the_backend_recorded_is_the_backend_rerun(tmp_path):
    first = _simulate(tmp_path, "numpy", "--backend", "numpy", "--t-final", "0.3", "--no-figures")
    assert 'backend = "numpy"' in (first / "scenario.toml").read_text()
    again = _simulate(tmp_path, "again", "--scenario", str(first / "scenario.toml"), "--no-figures")
    assert json.loads((again / "summary.json").read_text())["backend"] == "numpy"
    on_c = _simulate(tmp_path, "c", "--scenario", str(first / "scenario.toml"), "--backend", "c", "--no-figures")
    assert json.loads((on_c / "summary.json").read_text())["backend"] == "c"


# --- what the command line reads --------------------------------------------------------------------
def test_negative_numbers_in_exponent_notation_are_values(tmp_path):
    out = _simulate(tmp_path, "neg", "--t-final", "0.2", "--no-figures", "--wind", "-1e-1", "-0", "0",
                    "--gust", "-2.5E-1", "0", "1e0", "0.05", "5e-2")
    fixed = json.loads((out / "summary.json").read_text())["provenance"]["scenario"]["fixed"]
    assert fixed["load_force_x"] == -0.1 and fixed["gust_x"] == -0.25 and fixed["gust_duration"] == 0.05


def test_deeply_nested_toml_is_a_clear_error(tmp_path, capsys):
    deep = tmp_path / "deep.toml"
    deep.write_text("name = " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert main(["simulate", "--scenario", str(deep), "--out", str(tmp_path / "x")]) == 2
    assert "nested too deeply" in capsys.readouterr().err
    with pytest.raises(slc.ParameterError, match="nested too deeply"):
        load_spec(deep)


@pytest.mark.parametrize("damage", ["empty", "truncated", "foreign", "pickled", "no samples"])
def test_animate_names_a_trajectory_file_it_cannot_use(tmp_path, damage, capsys):
    out = _simulate(tmp_path, "run", "--t-final", "0.2", "--no-figures")
    npz = out / "trajectory.npz"
    if damage == "empty":
        npz.write_bytes(b"")
    elif damage == "truncated":
        npz.write_bytes(npz.read_bytes()[:300])
    elif damage == "foreign":
        np.savez(npz, a=np.arange(3))
    elif damage == "pickled":
        np.savez(npz, t=np.array([{"x": 1}], dtype=object), z=np.zeros((1, 18)), tensions=np.zeros((1, 2)))
    else:
        np.savez(npz, t=np.zeros(0), z=np.zeros((0, 18)), tensions=np.zeros((0, 2)))
    assert main(["animate", str(out), "--format", "gif"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slungload: error: ") and "Traceback" not in err
    assert {"empty": "not a readable NumPy archive", "truncated": "not a readable NumPy archive",
            "foreign": "has no t, z, tensions", "pickled": "not a readable NumPy archive",
            "no samples": "holds no sample"}[damage] in err


@pytest.mark.parametrize("fps", ["1e-300", "0.01", "0", "241"])
def test_animate_refuses_a_frame_rate_outside_its_range(tmp_path, fps, capsys):
    out = _simulate(tmp_path, "run", "--t-final", "0.2", "--no-figures")
    assert main(["animate", str(out), "--format", "gif", "--fps", fps]) == 2
    assert "fps must be a number of frames per second in [0.1, 240]" in capsys.readouterr().err


def test_a_one_sample_run_animates(tmp_path):
    out = _simulate(tmp_path, "run", "--t-final", "0.01", "--control-rate", "50", "--no-figures")
    gif = animate(out, fmt="gif", fps=15.0)
    assert gif.stat().st_size > 100 and not zipfile.is_zipfile(gif)


def test_a_run_reports_one_run_time(tmp_path, capsys):
    """The terminal and summary.json give the same time: the loop's own (res.wall_time)."""
    out = _simulate(tmp_path, "run", "--t-final", "0.5", "--no-figures")
    info = json.loads((out / "summary.json").read_text())
    assert f"simulated in {info['wall_time_s']:.3f} s" in capsys.readouterr().out


# --- strict JSON ----------------------------------------------------------------------------------
def _strict(text: str):
    """json.loads as JSON.parse and jq read: a bare NaN or Infinity is an error."""
    def refuse(word):
        raise ValueError(f"not JSON: {word}")

    return json.loads(text, parse_constant=refuse)


def test_every_json_the_project_writes_is_strict(tmp_path, capsys):
    """Issue 33: a rigid MuJoCo run under a -1e300 gust has NaN tensions, and summary.json held bare NaN."""
    out = _simulate(tmp_path, "nan", "--plant", "mujoco", "--vehicles", "rigid", "--control-rate", "100",
                    "--gust", "0", "0", "-1e300", "0", "0.3", "--t-final", "0.1", "--no-figures", code=None)
    info = _strict((out / "summary.json").read_text())
    assert info["min_tension_N"] == [None, None]  # null, and the flag says why
    assert info["non_finite"]["min_tension_N[0]"] == "nan"
    _strict(str(np.load(out / "trajectory.npz")["provenance"]))
    page = (out / "viewer.html").read_text()
    blobs = re.findall(r"const [DC] = (.*?);\n", page)
    assert len(blobs) == 2 and all(isinstance(_strict(b), dict) for b in blobs)
    # a sweep whose every run stops at its start: its summary's least tension is NaN
    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 0.1\n[axes]\nwind_z = { values = [1e300, 2e300] }\n')
    assert main(["sweep", "--spec", str(spec), "--out", str(tmp_path / "sw"), "--no-progress"]) == 0
    sw = _strict((tmp_path / "sw" / "summary.json").read_text())
    assert sw["min_tension_overall"] is None and sw["non_finite"]["min_tension_overall"] == "nan"
    for stamp in (tmp_path / "sw").glob("*.json"):
        _strict(stamp.read_text())


def test_strict_json_keeps_finite_numbers_and_marks_the_rest():
    from slungload_codegen.strict_json import dumps

    text = dumps({"a": [1.0, float("inf"), np.float64("-inf")], "b": {"c": np.array([np.nan, 2.0])}, "d": 1e300})
    assert _strict(text) == {"a": [1.0, None, None], "b": {"c": [None, 2.0]}, "d": 1e300,
                             "non_finite": {"a[1]": "inf", "a[2]": "-inf", "b.c[0]": "nan"}}
