"""Sweeps: spec checks before any run, identical tables whatever the executor, resumable."""

import csv
import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import progress
import pytest

import slungload_codegen as slc
from slungload_codegen.studies.sweeps import COLUMNS, load_spec, sweep

SMALL = {"name": "small", "t_final": 2.0, "axes": {"theta0_deg": {"start": 10, "stop": 40, "num": 4},
                                                     "wind_x": {"values": [0.0, 0.5]}}, "chunk_size": 3}


def table(path: Path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


@pytest.mark.parametrize("bad, message", [
    ({"axes": {"theta0": {"values": [10]}}}, "unknown sweep axis 'theta0'"),
    ({"axes": {"theta0_deg": {"values": []}}}, "axis theta0_deg: empty range"),
    ({"axes": {"theta0_deg": {"start": 10, "stop": 40, "num": 0}}}, "num must lie in 1..1000000; got 0"),
    ({"axes": {"theta0_deg": {"values": [50]}}}, r"theta0_deg: 50.0 is outside its physical range \(0.0, 45.0\)"),
    ({"axes": {"load_mass_factor": {"values": [1.0, -0.2]}}}, "load_mass_factor: -0.2 is outside its physical"),
    ({"axes": {"thrust_limit": {"values": [0.0]}}}, "thrust_limit: 0.0 is outside"),
    ({"axes": {"theta0_deg": {"low": 30, "high": 10}}, "sample": "random"}, "empty range low = 30.0, high = 10.0"),
    ({"axes": {}}, "at least one axis"),
    ({"axes": {"theta0_deg": {"values": [10]}}, "speed": 3}, "unknown sweep spec keys: \\['speed'\\]"),
    ({"axes": {"theta0_deg": {"values": [10]}}, "plot": {"x": "psi0_deg"}}, "plot.x = 'psi0_deg' is not one of"),
])
def test_bad_specs_fail_before_any_run(tmp_path, bad, message):
    with pytest.raises(slc.ParameterError, match=message):
        sweep(bad, out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_toml_spec_and_outputs(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "t"\nt_final = 1.0\n[axes]\ntheta0_deg = {start = 10, stop = 30, num = 3}\n'
                    'psi0_deg = {values = [-30, 30]}\n[plot]\nx = "theta0_deg"\ny = "psi0_deg"\n')
    assert load_spec(spec)["axes"]["psi0_deg"] == {"values": [-30, 30]}
    res = sweep(spec, out_dir=tmp_path / "out")
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"runs.csv", "results.csv", "summary.json", "spec.json", "map_min_tension_theta0_deg_psi0_deg.png",
            "map_outcome_theta0_deg_psi0_deg.png"} <= names
    rows = table(tmp_path / "out" / "results.csv")
    assert rows[0][:3] == ["run", "status", "t_stop"] and len(rows) == 7
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["runs"] == 6
    assert all(r["status"] in ("converged", "not_converged") for r in res.rows)


@pytest.mark.slow  # starts a Dask cluster; make test-all (and CI) run it
def test_default_and_dask_executors_give_the_same_table(tmp_path):
    import distributed  # in requirements-dev (the `cluster` extra for users)
    a = sweep(SMALL, out_dir=tmp_path / "threads")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        b = sweep(SMALL, out_dir=tmp_path / "dask", executor=client.get_executor())
    assert table(tmp_path / "threads" / "results.csv") == table(tmp_path / "dask" / "results.csv")
    assert a.rows == b.rows


RESUMABLE = {"name": "resume", "t_final": 5.0, "chunk_size": 1,
             "axes": {"theta0_deg": {"start": 10, "stop": 40, "num": 15}, "wind_x": {"values": [0.0, 0.2, 0.4, 0.6]}}}


def test_a_sweep_resumes_without_recomputing_or_losing_runs(tmp_path):
    total = 60
    full = sweep(RESUMABLE, out_dir=tmp_path / "reference")
    out = tmp_path / "interrupted"
    code = ("import slungload_codegen.studies.sweeps as s, concurrent.futures as cf\n"
            f"s.sweep({RESUMABLE!r}, out_dir={str(out)!r}, executor=cf.ThreadPoolExecutor(1))\n")
    proc = subprocess.Popen([sys.executable, "-c", code])
    runs = out / "runs.csv"
    progress.wait_until(lambda: runs.exists() and len(runs.read_text().splitlines()) >= 2, proc)
    proc.send_signal(signal.SIGKILL)  # mid-sweep: one thread, 60 runs of ~5 ms, killed after the first
    proc.wait()
    done_before = len({r[0] for r in table(runs)[1:] if len(r) == len(COLUMNS) + 1})  # whole rows (+ spec)
    assert 1 <= done_before < total
    resumed = sweep(RESUMABLE, out_dir=out)
    assert resumed.computed == total - done_before
    assert resumed.rows == full.rows
    assert table(out / "results.csv") == table(tmp_path / "reference" / "results.csv")
    with pytest.raises(slc.ParameterError, match="holds a different sweep"):
        sweep(RESUMABLE | {"t_final": 3.0}, out_dir=out)


def test_cli_sweep(tmp_path):
    from slungload_codegen.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 1.0\n[axes]\nwind_x = {values = [0.0, 1.0]}\n')
    assert main(["sweep", "--spec", str(spec), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    assert len(table(tmp_path / "o" / "results.csv")) == 3
    bad = tmp_path / "bad.toml"
    bad.write_text("[axes]\nwindx = {values = [1.0]}\n")
    assert main(["sweep", "--spec", str(bad), "--out", str(tmp_path / "b")]) == 2


def test_trajectory_shape_is_a_sweep_axis():
    res = sweep({"t_final": 2.0, "axes": {"traj_radius": {"values": [0.5, 2.0]}}}, progress=False)
    assert res.rows[0]["final_error"] != res.rows[1]["final_error"]
    direct = slc.simulate(slc.PaperController(trajectory=slc.trajectories.paper(radius=0.5)),
                          slc.paper_initial_state(), t_final=2.0)
    err = float(((direct.z[-1, :3] - slc.trajectories.paper(radius=0.5).position(2.0)) ** 2).sum() ** 0.5)
    assert abs(res.rows[0]["final_error"] - err) < 1e-9  # the sweep rebuilds z0 through h(g(z0))
    with pytest.raises(slc.ParameterError, match="traj_period: 0.0 is outside"):
        sweep({"axes": {"traj_period": {"values": [0.0]}}})


def test_a_line_cut_by_an_interruption_is_computed_again(tmp_path):
    spec = {"t_final": 1.0, "chunk_size": 1, "axes": {"theta0_deg": {"values": [10, 20, 30]}}}
    full = sweep(spec, out_dir=tmp_path / "a")
    runs = tmp_path / "a" / "runs.csv"
    lines = runs.read_text().splitlines(keepends=True)
    runs.write_text("".join(lines[:2]) + lines[2][: len(lines[2]) // 2])  # header, one row, half a row
    again = sweep(spec, out_dir=tmp_path / "a")
    assert again.computed == 2 and again.rows == full.rows
    assert all(line.count(",") == len(COLUMNS) for line in runs.read_text().splitlines())  # the columns and spec


def test_a_random_sweep_gets_distribution_figures_and_grid_maps_centre_their_cells(tmp_path):
    from slungload_codegen.outputs.plots import _axis_label, _edges

    spec = {"name": "r", "t_final": 0.2, "sample": "random", "n": 6, "axes": {"theta0_deg": {"low": 15, "high": 25}}}
    sweep(spec, out_dir=tmp_path / "r", progress=False)
    assert (tmp_path / "r" / "distributions.png").exists()
    assert np.allclose(_edges([10.0, 20.0, 40.0]), [5.0, 15.0, 30.0, 50.0])  # cells centred on the values
    assert _axis_label("theta0_deg") == "theta0_deg [deg]" and _axis_label("wind_x") == "wind_x [N]"
