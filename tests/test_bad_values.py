"""A named error for every bad value (issue 33's list): each case below raised a raw NumPy, SciPy or Python
error, was silently accepted or said something false before; each now names the value and the reason."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen.cli import main
from slungload_codegen.sim.turbulence import Dryden

T = sp.Symbol("t", real=True)


@pytest.mark.parametrize("make, match", [
    (lambda: Dryden(step=1e-9), r"Dryden.step must be a number in \[1e-06, 1\] \[s\]; got 1e-09"),
    (lambda: Dryden(step=1e-300), r"Dryden.step must be a number in"),
    (lambda: Dryden(airspeed=1e-300), r"Dryden.airspeed must be a number in \[0.1, 1000\] \[m/s\]"),
    (lambda: Dryden(seed=-1), r"Dryden.seed must be an integer >= 0; got -1"),
    (lambda: Dryden(mean="abc"), r"Dryden.mean must be a finite \(3,\) wind velocity"),
    (lambda: Dryden(step=1e-6).velocities(np.array([0.0, 1e5])), r"1e\+11 samples of the filters, .* GiB"),
    (lambda: slc.Motors(omega_max=1e200), r"a rotor's most thrust k_f omega_max\^2 .* must be finite"),
    (lambda: slc.Motors(omega_min=True), r"Motors.omega_min must be in \[0, omega_max\), a number of rad/s; got True"),
    (lambda: slc.Plant(seed=-1), r"Plant.seed must be an integer >= 0; got -1"),
    (lambda: slc.Plant(noise_std=[1, 2, 3]), r"Plant.noise_std must be one number or 18 numbers"),
    (lambda: slc.Plant(noise_std="abc"), r"Plant.noise_std must be one number or 18 numbers"),
    (lambda: slc.Plant(thrust_limit="abc"), r"Plant.thrust_limit must be > 0 \[N\], one number or two"),
    (lambda: slc.Plant(restitution=0.9), r"Plant.restitution and stick_speed .* need cables='hybrid'"),
    (lambda: slc.Plant(stick_speed=0.01), r"Plant.restitution and stick_speed .* need cables='hybrid'"),
    (lambda: slc.trajectories.from_sympy([sp.Abs(T - 1), 0, 1], T), r"not smooth enough: its derivative of "
                                                                    r"order 1 holds sign"),
    (lambda: slc.trajectories.from_sympy([sp.floor(T), 0, 1], T), r"not smooth enough: .* holds floor"),
    (lambda: slc.trajectories.from_sympy([sp.Mod(T, 2), 0, 1], T), r"not smooth enough: .* holds Mod"),
    (lambda: slc.trajectories.paper().jets(10**400), r"t must be real numbers of seconds"),
    (lambda: slc.trajectories.paper().jets(1 + 1j), r"t must be real numbers of seconds .*got \(1\+1j\)"),
    (lambda: slc.trajectories.paper().jets("1.0"), r"t must be real numbers of seconds .*got '1.0'"),
    (lambda: slc.linearize(slc.PaperController(), "a", slc.paper_initial_state()),
     r"t must be one finite real number of seconds; got 'a'"),
])
def test_a_bad_value_is_named(make, match):
    with pytest.raises(slc.ParameterError, match=match):
        make()


def test_a_trajectory_undefined_only_later_is_not_called_undefined_everywhere():
    late = sp.Piecewise((T, T < 0.5), (sp.nan, True))
    with pytest.raises(slc.ParameterError, match="undefined or infinite for some t") as info:
        slc.trajectories.from_sympy([late, 0, 1], T)
    assert "every t" not in str(info.value)


def test_a_law_returning_nan_stops_pythoncontrols_closed_loop():
    """N6: the closed loop of a law returning NaN gave NaN derivatives, which an integrator went on with."""
    pytest.importorskip("control")  # pinned in requirements-dev.txt: always there under make test
    from slungload_codegen.interop.control import closed_loop

    law = slc.controller(lambda t, z: np.full(6, np.nan), state_width=18)
    system = closed_loop(law)
    with pytest.raises(slc.NonFiniteError, match="returned a non-finite input at t = 0.25 s"):
        system.updfcn(0.25, slc.paper_initial_state(), None, {})


def test_summary_runs_beyond_their_cap_are_refused_with_an_estimate(monkeypatch):
    """The cap holds at its edge (checked first with it lowered to 1,000 steps, so that a missing cap fails
    this test in a second instead of running 1e12 steps), then at its documented 1e10."""
    import slungload_codegen.sim.simulate as simulate_module

    assert simulate_module.SUMMARY_MAX_STEPS == 10**10
    with monkeypatch.context() as m:
        m.setattr(simulate_module, "SUMMARY_MAX_STEPS", 1000)
        assert slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=10.0, dt=0.01,
                            keep="summary").status.ok  # 1,000 steps: at the cap, run
        with pytest.raises(slc.ParameterError, match="1e\\+03 steps"):
            slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=10.01, dt=0.01, keep="summary")
    with pytest.raises(slc.ParameterError, match=r"1e\+12 steps: at about 1 us a step .* hours; it takes at most "
                                                 r"SUMMARY_MAX_STEPS"):
        slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=1e10, dt=0.01, keep="summary")


def test_an_intensity_without_turbulence_is_refused_not_ignored(tmp_path, capsys):
    """It was dropped and then written into scenario.toml as if it had acted."""
    code = main(["simulate", "--turbulence-intensity", "severe", "--t-final", "0.1", "--no-figures",
                 "--out", str(tmp_path / "run")])
    assert code != 0 and not (tmp_path / "run").exists()
    assert "--turbulence-intensity severe is the Dryden turbulence's: give --turbulence dryden" in capsys.readouterr().err
    from slungload_codegen.studies.spec import validate_scenario

    with pytest.raises(slc.ParameterError, match="turbulence_intensity = 'severe' is the Dryden turbulence's"):
        validate_scenario({"turbulence_intensity": "severe"})


def test_animate_refuses_a_sample_that_is_not_finite_and_clears_a_killed_renders_file(tmp_path):
    from slungload_codegen.outputs.animation import animate

    out = tmp_path / "run"
    assert main(["simulate", "--t-final", "0.5", "--no-figures", "--out", str(out)]) == 0
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = out / f".animation.partial-{dead.pid}.gif"  # what a render killed by SIGKILL leaves
    stale.write_bytes(b"GIF89a")
    assert animate(out, fmt="gif", fps=5.0, progress=False).is_file()
    assert not stale.exists()
    with np.load(out / "trajectory.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["z"] = arrays["z"].copy()
    arrays["z"][7, 0] = np.nan
    np.savez(out / "trajectory.npz", **arrays)
    with pytest.raises(slc.SlungloadError, match=r"holds a sample that is not finite \(sample 7, t = 0.07 s\)"):
        animate(out, fmt="gif", fps=5.0, progress=False)


def test_a_sweep_recomputes_rows_it_did_not_write_and_takes_over_a_reused_pids_lock(tmp_path):
    from slungload_codegen.studies.sweeps import sweep

    spec = {"t_final": 0.2, "axes": {"theta0_deg": {"values": [10.0, 20.0]}}}
    out = tmp_path / "s"
    first = sweep(spec, out_dir=out, progress=False)
    runs = out / "runs.csv"
    text = runs.read_text()
    runs.write_text(text.replace(first.rows[0]["status"], "excellent", 1))  # a hand edit
    # a lock left by a killed sweep whose pid now belongs to a live process (here: our parent)
    (out / ".lock").write_text(f"{os.getppid()} 1")
    again = sweep(spec, out_dir=out, progress=False)
    assert again.computed == 1 and [r["status"] for r in again.rows] == [r["status"] for r in first.rows]
    assert not (out / ".lock").exists()
