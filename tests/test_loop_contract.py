"""What the simulation loop keeps, what it hands out, what it accepts from a controller, and how far it runs.

* It keeps copies: a controller that rewrites one output buffer, or writes into the state it was
  handed, changes neither the samples kept nor the simulated trajectory.
* A controller's output of the wrong kind (a string, a dict, complex numbers) is the documented
  DTypeError or ShapeError, never a raw error or a silently dropped imaginary part.
* No run passes t_final: a control period longer than the horizon takes no step.
"""

from __future__ import annotations

import numpy as np
import pytest

import slungload_codegen as slc

P = slc.Params()
Z0 = slc.paper_initial_state(P)
_PAPER = slc.PaperController(P, backend="numpy")


def LAW(t, z):
    """The paper's law, smooth off the manifold (RK4's stage states are a little off it)."""
    return _PAPER.unchecked(t, np.array(z, dtype=float))


SAMPLING = [dict(dt=0.01), dict(control_rate=100.0, substeps=4)]


@pytest.mark.parametrize("sampling", SAMPLING)
def test_a_controller_that_rewrites_one_buffer_does_not_rewrite_the_kept_samples(sampling):
    buffer = np.empty(6)

    def reuse(t, z):
        buffer[...] = LAW(t, z)
        return buffer

    res = slc.simulate(slc.controller(reuse), Z0, t_final=0.1, **sampling)
    honest = slc.simulate(slc.controller(lambda t, z: LAW(t, z)), Z0, t_final=0.1, **sampling)
    assert res.status.ok and len(res.t) == 11
    assert np.array_equal(res.u, honest.u) and np.array_equal(res.z, honest.z)
    assert not np.array_equal(res.u[0], res.u[-1])  # the rows are the samples', not the buffer's last value


@pytest.mark.parametrize("sampling", SAMPLING)
def test_a_controller_that_writes_into_its_argument_does_not_change_the_trajectory(sampling):
    def vandal(t, z):
        u = LAW(t, z)
        z[:] = 0.0  # would teleport the load and the vehicles if z were the loop's own state
        return u

    res = slc.simulate(slc.controller(vandal), Z0, t_final=0.1, **sampling)
    honest = slc.simulate(slc.controller(lambda t, z: LAW(t, z)), Z0, t_final=0.1, **sampling)
    assert res.status == honest.status and np.array_equal(res.z, honest.z)


def test_the_attitude_loop_keeps_copies_too():
    attitude = slc.AttitudeController(P, backend="numpy")

    def law(t, zbar):
        return attitude.unchecked(t, np.array(zbar, dtype=float))[0]

    zb0 = slc.paper_initial_state(P, attitude=True)
    buffer = np.empty(8)

    def reuse(t, zbar):
        buffer[...] = law(t, zbar)
        zbar[:] = 0.0
        return buffer

    res = slc.simulate(slc.controller(reuse, state_width=24), zb0, t_final=0.05)
    honest = slc.simulate(slc.controller(lambda t, zb: law(t, zb), state_width=24), zb0, t_final=0.05)
    assert res.status.ok and np.array_equal(res.zbar, honest.zbar) and np.array_equal(res.thrust, honest.thrust)


@pytest.mark.parametrize("value, error, words", [
    ("hello", slc.DTypeError, "str of dtype <U5"),
    ({"u": 1.0}, slc.DTypeError, "dict of dtype object"),
    (np.ones(6) * (1 + 1j), slc.DTypeError, "dtype complex128"),
    ([1.0, 2.0, "3"], slc.DTypeError, "dtype <U32"),
    (np.ones(6, dtype=bool), slc.DTypeError, "dtype bool"),
    (np.ones(5), slc.ShapeError, r"shape \(5,\)"),
    ([[1.0, 2.0], [3.0]], slc.ShapeError, "not rectangular"),
    (None, slc.DTypeError, "NoneType of dtype object"),
])
@pytest.mark.parametrize("sampling", SAMPLING)
def test_an_output_of_the_wrong_kind_is_named(value, error, words, sampling):
    with pytest.raises(error, match=words):
        slc.simulate(slc.controller(lambda t, z: value), Z0, t_final=0.05, **sampling)


def test_integer_and_object_arrays_of_reals_are_outputs():
    hover = LAW(0.0, Z0)
    as_objects = np.array(list(hover), dtype=object)
    res = slc.simulate(slc.controller(lambda t, z: as_objects), Z0, t_final=0.02)
    assert res.status.ok and res.u.dtype == np.float64 and np.array_equal(res.u[0], hover)


@pytest.mark.parametrize("engine", ["c", "python"])
@pytest.mark.parametrize("rate, t_final, samples", [(0.09, 10.0, 1), (7.0, 1.0, 8), (100.0, 0.005, 1),
                                                     (30.0, 0.1, 4)])
def test_a_sampled_run_never_passes_t_final(engine, rate, t_final, samples):
    res = slc.simulate(slc.PaperController(P), Z0, t_final=t_final, control_rate=rate, engine=engine)
    assert res.status.ok and len(res.t) == samples
    assert res.t[-1] <= t_final and res.status.time <= t_final


@pytest.mark.parametrize("dt, samples", [(0.07, 143), (0.01, 1001), (0.03, 334), (20.0, 1)])
def test_a_continuous_run_never_passes_t_final(dt, samples):
    res = slc.simulate(slc.PaperController(P), Z0, t_final=10.0, dt=dt)
    assert len(res.t) == samples and res.t[-1] <= 10.0 + 1e-12 and res.status.time <= 10.0 + 1e-12
