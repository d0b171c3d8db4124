"""Every bad input gets a named error and loses nothing: several members of each class of bad input."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.kernels import build as _cbuild
from slungload_codegen.cli import MARKER, main
from slungload_codegen.studies.sweeps import sweep, validate_spec

AXIS = {"theta0_deg": {"values": [10.0, 20.0]}}


# --- sweep specs that look valid but are not --------------------------------------------------------
@pytest.mark.parametrize("bad, message", [
    ({"axes": {"theta0_deg": {"values": "12"}}}, "values must be a list of numbers"),
    ({"axes": {"theta0_deg": {"start": 10, "stop": 20, "num": True}}}, "num must be an integer; got True"),
    ({"axes": {"theta0_deg": {"start": 10, "stop": 20, "num": 2.0}}}, "num must be an integer; got 2.0"),
    ({"axes": {"theta0_deg": {"values": [10, "x"]}}}, r"values\[1\] must be a number"),
    ({"axes": {"theta0_deg": {"values": [True]}}}, r"values\[0\] must be a number; got True"),
    ({"axes": AXIS, "t_final": True}, "t_final must be a number; got True"),
    ({"axes": AXIS, "dt": 1e-300}, "would need .* GiB of memory"),
    ({"axes": AXIS, "t_final": 1e12}, "would need .* GiB of memory"),
    ({"axes": AXIS, "dt": 2.0, "t_final": 1.0}, "dt = 2.0 s is longer than t_final"),
    ({"axes": AXIS, "n": True}, "n must be an integer"),
    ({"axes": AXIS, "n": 10**12}, r"n must lie in 1..1000000"),
    ({"axes": AXIS, "seed": -1}, "seed must lie in"),
    ({"axes": {"theta0_deg": {"start": 1, "stop": 40, "num": 10**5},
               "psi0_deg": {"start": -80, "stop": 80, "num": 10**5}}}, "the grid has 1e\\+10 runs"),
    ({"axes": AXIS, "fixed": {"wind_x": "3"}}, "fixed wind_x must be a number"),
    ({"axes": {"theta0_deg": {"values": [10], "step": 1}}}, r"unknown keys \['step'\]"),
    ({"axes": AXIS, "name": 3}, "name must be a non-empty string"),
])
def test_bad_specs_are_refused_with_their_reason(bad, message):
    with pytest.raises(slc.ParameterError, match=message):
        validate_spec(bad)


def test_only_documented_outcomes_reach_the_table_each_with_its_reason(tmp_path):
    res = sweep({"t_final": 0.5, "axes": {"theta0_deg": {"values": [1e-7, 20.0]}}}, out_dir=tmp_path / "s")
    rows = {r["status"]: r for r in res.rows}
    assert set(rows) <= set(slc.sweeps.OUTCOMES)
    bad = [r for r in res.rows if r["status"] not in ("converged", "not_converged", "thrust_saturated")]
    assert all(r["message"] for r in bad)


# --- sweep folders hold one sweep -----------------------------------------------------------------
def test_a_folder_without_spec_json_does_not_adopt_another_specs_rows(tmp_path):
    out = tmp_path / "s"
    sweep({"t_final": 0.2, "axes": AXIS}, out_dir=out)
    (out / "spec.json").unlink()
    with pytest.raises(slc.ParameterError, match="holds rows of another sweep"):
        sweep({"t_final": 0.3, "axes": AXIS}, out_dir=out)


def _resuming_refused_when_spec_json_says_otherwise(out, spec, key, other, message):
    """Rewrite the folder's spec.json with ``key`` set to the hash ``other``, then without ``key``: each time
    the sweep refuses to resume, naming the recorded hash (its first 12 digits) or "not recorded"."""
    stamp = json.loads((out / "spec.json").read_text())
    for value in (other, None):
        changed = dict(stamp, **{key: value}) if value else {k: v for k, v in stamp.items() if k != key}
        (out / "spec.json").write_text(json.dumps(changed))
        with pytest.raises(slc.ParameterError, match=message + (value[:12] if value else "not recorded")):
            sweep(spec, out_dir=out)


def test_a_folder_of_other_kernels_is_not_resumed(tmp_path):
    """Resuming reuses rows only if the same derivation computed them: rows of two versions of the
    kernels would otherwise mix in one table without a word."""
    out = tmp_path / "s"
    spec = {"t_final": 0.2, "axes": AXIS}
    sweep(spec, out_dir=out)
    assert sweep(spec, out_dir=out).computed == 0  # the same kernels: resumed
    _resuming_refused_when_spec_json_says_otherwise(out, spec, "kernels", "0123456789abcdef" * 4,
                                                    r"computed by other kernels \(generated/ source hash ")
    (out / "spec.json").unlink()
    with pytest.raises(slc.ParameterError, match="no spec.json records the kernels"):
        sweep(spec, out_dir=out)


def test_a_folder_of_another_runtime_is_not_resumed(tmp_path):
    """Nor rows of another version of the runtime package (a changed default gain computes other runs from
    the same spec and the same kernels): its source hash is in spec.json, and a package's edited file changes
    that hash."""
    import shutil

    from slungload_codegen.artifacts import runtime_hash, source_hash

    out = tmp_path / "s"
    spec = {"t_final": 0.2, "axes": AXIS}
    sweep(spec, out_dir=out)
    assert json.loads((out / "spec.json").read_text())["runtime"] == runtime_hash()
    _resuming_refused_when_spec_json_says_otherwise(out, spec, "runtime", "fedcba9876543210" * 4,
                                                    r"another version of the runtime package \(source hash ")
    package = Path(slc.__file__).parent
    copy = tmp_path / "pkg"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__", "generated"))
    assert source_hash(copy) == runtime_hash()
    params = copy / "params.py"
    params.write_text(params.read_text().replace("omega_p: float = 7.0", "omega_p: float = 8.0"))
    assert source_hash(copy) != runtime_hash()


@pytest.mark.parametrize("content", ["", "[1, 2]", "{not json"])
def test_a_broken_spec_json_is_named(tmp_path, content):
    out = tmp_path / "s"
    out.mkdir()
    (out / "spec.json").write_text(content)
    with pytest.raises(slc.ParameterError, match="is not a sweep's spec.json"):
        sweep({"t_final": 0.2, "axes": AXIS}, out_dir=out)


def test_two_sweeps_cannot_run_into_one_folder(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (out / ".lock").write_text(str(holder.pid))
        with pytest.raises(slc.ParameterError, match=f"in use by another sweep \\(pid {holder.pid}\\)"):
            sweep({"t_final": 0.2, "axes": AXIS}, out_dir=out)
    finally:
        holder.kill()
        holder.wait()
    res = sweep({"t_final": 0.2, "axes": AXIS}, out_dir=out)  # the holder is gone: its lock is stale
    assert res.computed == 2 and not (out / ".lock").exists()
    assert json.loads((out / "spec.json").read_text())["hash"]


# --- the command line: a message, exit 2, never a traceback; --force replaces only our folders ---------
def _cli(capsys, *argv):
    code = main(list(argv))
    return code, capsys.readouterr().err


def test_force_never_deletes_a_folder_this_tool_did_not_write(tmp_path, capsys):
    docs = tmp_path / "Documents"
    docs.mkdir()
    (docs / "thesis.tex").write_text("precious")
    code, err = _cli(capsys, "simulate", "--t-final", "0.05", "--no-figures", "--out", str(docs), "--force")
    assert code == 2 and "was not written by slungload" in err and (docs / "thesis.tex").read_text() == "precious"
    out = tmp_path / "run"
    assert _cli(capsys, "simulate", "--t-final", "0.05", "--no-figures", "--out", str(out))[0] == 0
    assert (out / MARKER).exists()
    assert _cli(capsys, "simulate", "--t-final", "0.05", "--no-figures", "--out", str(out), "--force")[0] == 0
    mode = stat.S_IMODE(out.stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o777 & ~umask  # not mkdtemp's 0700


@pytest.mark.parametrize("case", ["file", "dangling", "dot", "readonly", "workers", "dt", "nan"])
def test_cli_errors_are_messages(tmp_path, capsys, monkeypatch, case):
    monkeypatch.chdir(tmp_path)
    args = ["simulate", "--t-final", "0.05", "--no-figures", "--out"]
    if case == "file":
        (tmp_path / "f").write_text("x")
        argv, expect = args + ["f"], "is a file, not a folder"
    elif case == "dangling":
        (tmp_path / "link").symlink_to(tmp_path / "nowhere")
        argv, expect = args + ["link"], "dangling symbolic link"
    elif case == "dot":
        argv, expect = args + [".", "--force"], "current, home or root folder"
    elif case == "readonly":
        if os.geteuid() == 0:  # root writes anywhere: make the parent a file instead
            (tmp_path / "ro").write_text("x")
            argv, expect = args + ["ro/out"], "cannot write"
        else:
            (tmp_path / "ro").mkdir(mode=0o500)
            argv, expect = args + ["ro/out"], "cannot write"
    elif case == "workers":
        with pytest.raises(SystemExit):
            main(["sweep", "--spec", "x.toml", "--out", "o", "--workers", "-1"])
        assert "must be a positive integer" in capsys.readouterr().err
        return
    elif case == "dt":
        argv, expect = ["simulate", "--dt", "5e-324", "--no-figures", "--out", "o"], "would need an unbounded amount"
    else:
        with pytest.raises(SystemExit):
            main(["simulate", "--dt", "nan", "--out", "o"])
        assert "must be finite" in capsys.readouterr().err
        return
    code, err = _cli(capsys, *argv)
    assert code == 2 and err.startswith("slungload: error: ") and expect in err, err


def test_stale_temporary_folders_of_a_killed_run_are_removed(tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".run.tmp-{dead.pid}-abc"
    stale.mkdir()
    assert _cli(capsys, "simulate", "--t-final", "0.05", "--no-figures", "--out", str(tmp_path / "run"))[0] == 0
    assert not stale.exists()


def test_sweep_runs_on_the_numpy_backend(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 0.1\n[axes]\ntheta0_deg = { values = [20.0] }\n')
    code = main(["sweep", "--spec", str(spec), "--out", str(tmp_path / "o"), "--backend", "numpy", "--no-progress"])
    assert code == 0


# --- the C build cache ------------------------------------------------------------------------------
def _fresh_build(monkeypatch, cache):
    monkeypatch.setenv("SLUNGLOAD_CACHE_DIR", str(cache))
    from slungload_codegen.artifacts import generated_dir

    return _cbuild.build(generated_dir())


def test_a_truncated_cached_library_is_rebuilt(tmp_path, monkeypatch):
    built = _cbuild.build(slc.artifacts.generated_dir())  # the library of the default cache
    (tmp_path / "cache").mkdir()
    lib = tmp_path / "cache" / built.name
    # What an interrupted earlier process leaves behind. Written as a new file and renamed over
    # the old one: truncating in place a library this process has mapped is a SIGBUS at exit.
    stub = lib.with_name("truncated.so")
    stub.write_bytes(built.read_bytes()[:500])
    os.replace(stub, lib)
    again = _fresh_build(monkeypatch, tmp_path / "cache")
    assert again == lib and again.stat().st_size > 10_000


def test_a_cache_dir_that_is_a_file_falls_back_to_a_temporary_folder(tmp_path, monkeypatch):
    (tmp_path / "afile").write_text("x")
    lib = _fresh_build(monkeypatch, tmp_path / "afile")
    assert lib.exists() and not str(lib).startswith(str(tmp_path / "afile"))


def test_a_compiler_that_writes_nothing_is_a_compiler_error(tmp_path, monkeypatch):
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\necho fake 1.0\nexit 0\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    _cbuild.find_compiler.cache_clear()
    try:
        with pytest.raises(slc.CompilerError, match="exited 0 but did not write a loadable library"):
            _fresh_build(monkeypatch, tmp_path / "cache")
    finally:
        _cbuild.find_compiler.cache_clear()


def test_derive_removes_the_folders_a_killed_run_left(tmp_path):
    from derive.files import _remove_stale

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".generated.new-{dead.pid}-abc").mkdir()
    (tmp_path / ".generated.new-xyz").mkdir()  # an older run's, without a pid
    (tmp_path / f".generated.new-{os.getpid()}-live").mkdir()  # a run in progress: kept
    _remove_stale(tmp_path / "generated")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f".generated.new-{os.getpid()}-live"]


# --- the command line off the happy path: a full disk, Ctrl-C, an unreachable cluster ------------
def test_a_full_disk_is_a_message_and_leaves_nothing_behind(tmp_path, capsys, monkeypatch):
    import errno

    def full(path, **arrays):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(np, "savez", full)
    code, err = _cli(capsys, "simulate", "--t-final", "0.05", "--no-figures", "--out", str(tmp_path / "run"))
    assert code == 2 and err.startswith("slungload: error: cannot write the result") and "No space left" in err
    assert list(tmp_path.iterdir()) == []  # no half-written result, no temporary folder


def test_ctrl_c_in_a_sweep_keeps_the_finished_runs_and_the_rerun_resumes(tmp_path, capsys, monkeypatch):
    from slungload_codegen import sweeps

    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 0.1\nchunk_size = 1\n[axes]\ntheta0_deg = { values = [15.0, 20.0, 25.0] }\n')
    out = tmp_path / "o"
    real = sweeps._append_rows

    def interrupted(*args):
        real(*args)
        raise KeyboardInterrupt  # the user presses Ctrl-C after the first run is on disk

    monkeypatch.setattr(sweeps, "_append_rows", interrupted)
    argv = ["sweep", "--spec", str(spec), "--out", str(out), "--no-progress", "--workers", "1"]
    assert main(argv) == 130
    assert "interrupted" in capsys.readouterr().err and not (out / ".lock").exists()
    monkeypatch.setattr(sweeps, "_append_rows", real)
    assert main(argv) == 0
    assert "3 runs (2 computed now)" in capsys.readouterr().out


def test_an_unreachable_dask_scheduler_is_a_message(tmp_path, capsys, monkeypatch):
    from slungload_codegen import cli  # Dask is an optional extra that requirements-dev.txt installs

    monkeypatch.setattr(cli, "DASK_CONNECT_TIMEOUT", "1s")
    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 0.1\n[axes]\ntheta0_deg = { values = [20.0] }\n')
    code, err = _cli(capsys, "sweep", "--spec", str(spec), "--out", str(tmp_path / "o"), "--dask", "tcp://127.0.0.1:9")
    assert code == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err, err
