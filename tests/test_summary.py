"""simulate(..., keep="summary"): long single runs in flat memory, the same run as keep="samples"."""

import tracemalloc

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen.sim import summary

P = slc.Params()
Z0 = slc.paper_initial_state(P)
t = sp.Symbol("t")
FALLING = slc.trajectories.from_sympy([0, 0, -20 * t**2 * (t - 0.5)], t)  # leaves Z~ at an RK4 stage at 0.24 s


def _expected(ctrl, res):
    forces = np.linalg.norm(res.u.reshape(-1, 2, 3), axis=-1)
    err = np.linalg.norm(res.z[:, :3] - ctrl.trajectory.position(res.t), axis=-1)
    return forces.max(axis=0), err.max()


@pytest.mark.parametrize("kwargs", [dict(dt=0.01), dict(dt=0.01, method="euler"), dict(control_rate=100.0)])
def test_the_summary_is_the_full_run_chunk_by_chunk(monkeypatch, kwargs):
    """Chunks of 7 steps (143 boundaries over 10 s) give the full run's last sample bit for bit, and
    its smallest tensions, largest forces, largest tracking error and status."""
    monkeypatch.setattr(summary, "CHUNK", 7)
    ctrl = slc.PaperController(P)
    full = slc.simulate(ctrl, Z0, t_final=10.0, **kwargs)
    s = slc.simulate(ctrl, Z0, t_final=10.0, keep="summary", **kwargs)
    assert isinstance(s, slc.RunSummary) and s.ok and s.status == full.status
    assert s.n_valid == len(full.t) and s.final_t == pytest.approx(full.t[-1], abs=1e-12)
    assert np.array_equal(s.final_z, full.z[-1])
    assert np.array_equal(s.min_tension, full.tensions.min(axis=0))
    peak, err = _expected(ctrl, full)
    assert np.array_equal(s.peak_force, peak) and s.max_position_error == pytest.approx(err, rel=1e-12)
    with pytest.raises(ValueError, match="read-only"):
        s.final_z[0] = 1.0


@pytest.mark.parametrize("chunk", [5, 24, 4096])
def test_a_stop_in_a_later_chunk_is_reported_at_its_own_time(monkeypatch, chunk):
    """The status of a run that leaves Z~ at t = 0.24 s (an RK4 stage of sample 24) is the full run's,
    time and message, whichever chunk it falls in (24 is on a boundary, 5 is not)."""
    monkeypatch.setattr(summary, "CHUNK", chunk)
    ctrl = slc.PaperController(P, trajectory=FALLING)
    full = slc.simulate(ctrl, Z0, t_final=2.0)
    s = slc.simulate(ctrl, Z0, t_final=2.0, keep="summary")
    assert not s.ok and s.status == full.status and s.status.time == pytest.approx(0.24)
    assert s.n_valid == len(full.t) and np.array_equal(s.final_z, full.z[-1])
    assert np.array_equal(s.min_tension, full.tensions.min(axis=0))


def _peak_bytes(t_final):
    ctrl = slc.PaperController(P)
    tracemalloc.start()
    try:
        s = slc.simulate(ctrl, Z0, t_final=t_final, dt=0.001, keep="summary")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert s.ok and s.n_valid == round(t_final / 0.001) + 1
    return peak


def test_memory_does_not_grow_with_the_number_of_steps():
    """2·10⁵ and 8·10⁵ steps peak at the same memory (traced by tracemalloc, which sees NumPy's
    buffers), a few MB, where keep='samples' would hold ~700 bytes a step (560 MB for the longer)."""
    short, long = _peak_bytes(200.0), _peak_bytes(800.0)
    assert long < 1.2 * short + 2**20, (short, long)
    assert long < 32 * 2**20, long


def test_what_the_summary_does_not_run_is_refused_by_name():
    ctrl = slc.PaperController(P)
    with pytest.raises(slc.ParameterError, match="keep must be 'samples' or 'summary'"):
        slc.simulate(ctrl, Z0, t_final=0.1, keep="everything")
    with pytest.raises(slc.ParameterError, match="keep='summary' runs the model itself"):
        slc.simulate(ctrl, Z0, t_final=0.1, keep="summary", plant=slc.Plant(thrust_limit=100.0))
    with pytest.raises(slc.ParameterError, match="fully actuated C stepper"):
        slc.simulate(slc.PaperController(P, backend="numpy"), Z0, t_final=0.1, keep="summary")
    with pytest.raises(slc.ParameterError, match="fully actuated C stepper"):
        slc.simulate(slc.AttitudeController(P), slc.paper_initial_state(P, attitude=True), t_final=0.1,
                     keep="summary")
    with pytest.raises(slc.ParameterError, match="fully actuated C stepper"):
        slc.simulate(ctrl, Z0, t_final=0.1, keep="summary", engine="python")
