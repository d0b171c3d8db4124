"""The compiled stepper and batch simulation reproduce the Python reference loop."""

import numpy as np
import pytest
import sympy as sp

import slungload_codegen as slc

P = slc.Params()


@pytest.fixture(scope="module")
def ctrl():
    return slc.PaperController(P, backend="c")


def assert_same(a, b, tol=1e-12):
    assert a.status.code == b.status.code and a.status.time == pytest.approx(b.status.time)
    assert a.status.message == b.status.message
    assert a.t.shape == b.t.shape and np.array_equal(a.t, b.t)
    for x, y in ((a.z, b.z), (a.u, b.u), (a.tensions, b.tensions), (a.x, b.x)):
        assert x.shape == y.shape
        if x.size:
            assert np.abs(x - y).max() <= tol * max(1.0, np.abs(y).max())


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_compiled_stepper_matches_the_python_loop(ctrl, method):
    z0 = slc.paper_initial_state(P)
    assert_same(slc.simulate(ctrl, z0, method=method, engine="c"), slc.simulate(ctrl, z0, method=method, engine="python"))


def test_compiled_stepper_stops_where_the_python_loop_stops():
    t = sp.Symbol("t")
    falling = slc.PaperController(P, trajectory=slc.trajectories.from_sympy([0, 0, -20 * t**2], t))
    z0 = slc.paper_initial_state(P)
    a = slc.simulate(falling, z0, t_final=2.0, engine="c")
    b = slc.simulate(falling, z0, t_final=2.0, engine="python")
    assert not a.status.ok
    assert_same(a, b)


def test_default_engine_is_compiled_for_the_c_backend(ctrl):
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=1.0)
    assert res.status.ok and res.status.time == pytest.approx(1.0)
    with pytest.raises(slc.ParameterError, match="engine must be one of"):
        slc.simulate(ctrl, slc.paper_initial_state(P), engine="gpu")
    with pytest.raises(slc.ParameterError, match="engine='c' needs a controller on the C backend"):
        slc.simulate(slc.PaperController(P, backend="numpy"), slc.paper_initial_state(P), engine="c")


def perturbed_states(ctrl, n, seed):
    rng = np.random.default_rng(seed)
    x = np.tile(ctrl.kernels.state_transform(slc.paper_initial_state(P), P), (n, 1))
    x[:, 0:3] += rng.normal(0, 0.2, (n, 3))
    x[:, 12] += rng.uniform(-0.15, 0.15, n)
    x[:, 14] += rng.uniform(-0.5, 0.5, n)
    return ctrl.kernels.state_transform_inverse(x, P)


def test_batch_matches_single_runs_and_does_not_depend_on_threads(ctrl):
    z0s = perturbed_states(ctrl, 6, 1)
    z0s[5] = slc.paper_initial_state(P)
    t = sp.Symbol("t")
    res = slc.simulate_batch(ctrl, z0s, t_final=3.0)
    one = slc.simulate_batch(ctrl, z0s, t_final=3.0, workers=1)
    assert np.array_equal(res.z, one.z, equal_nan=True) and np.array_equal(res.u, one.u, equal_nan=True)
    for r in range(6):
        single = slc.simulate(ctrl, z0s[r], t_final=3.0)
        run = res.run(r, ctrl.kernels)
        assert_same(run, single, tol=0)
    assert list(res.codes) == ["completed"] * 6
    del t


def test_batch_with_parameter_sets_and_per_run_statuses(ctrl):
    z0 = slc.paper_initial_state(P)
    Ps = np.tile(P.array(), (3, 1))
    Ps[1, 0] = 0.8  # heavier load
    Ps[2, 7] = 3.7  # Mars: the same initial state is still on the manifold
    res = slc.simulate_batch(ctrl, np.tile(z0, (3, 1)), t_final=2.0, P=Ps)
    for r in range(3):
        c = slc.PaperController(Ps[r])
        assert_same(res.run(r, ctrl.kernels), slc.simulate(c, z0, t_final=2.0), tol=0)
    # a run that stops does not stop the others
    t = sp.Symbol("t")
    falling = slc.PaperController(P, trajectory=slc.trajectories.from_sympy([0, 0, -20 * t**2 * (t - 0.5)], t))
    mixed = slc.simulate_batch(falling, np.tile(z0, (2, 1)), t_final=2.0)
    assert all(not s.ok for s in mixed.status) and np.all(mixed.n_valid < 201)
    assert np.isnan(mixed.z[0, mixed.n_valid[0]:]).all()


def test_batch_bad_input(ctrl):
    z0 = slc.paper_initial_state(P)
    with pytest.raises(slc.ShapeError, match=r"z0s is expected to have shape \(runs, 18\)"):
        slc.simulate_batch(ctrl, z0)
    bad = np.tile(z0, (2, 1))
    bad[1, 3:6] *= 1.1
    with pytest.raises(slc.DomainError, match="initial state of run 1: z is off the constraint manifold"):
        slc.simulate_batch(ctrl, bad)
    with pytest.raises(slc.ParameterError, match="needs a controller on the C backend"):
        slc.simulate_batch(slc.PaperController(P, backend="numpy"), np.tile(z0, (2, 1)))
