"""The one-call checked fast path of single-state kernel calls (C: slungload_<name>_checked) and the
scalar paths of ctrl(t, z): the same answers and the same errors as the full path."""

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import DomainError, NonFiniteError, ParameterError
from slungload_codegen.params import param_array

K = slc.load_kernels("c")
P = param_array(slc.Params())
CTRL = slc.PaperController(slc.Params())
ATT = slc.AttitudeController(slc.Params())
JETS = {CTRL.jets(0.5).size: CTRL.jets(0.5), ATT.jets(0.5).size: ATT.jets(0.5)}  # by row width: (p*..p*^(4)), ^(5)


def _states(n=20, seed=0):
    rng = np.random.default_rng(seed)
    z0 = slc.paper_initial_state()
    res = slc.simulate(CTRL, z0, t_final=2.0, dt=0.01)
    return res.z[rng.integers(0, len(res.z), n)], res.t


@pytest.mark.parametrize("name", [n for n in K.names if getattr(K, n)._checked is not None])
def test_fast_path_equals_the_batch_path_bit_for_bit(name):
    kernel = getattr(K, name)
    zs, _ = _states()
    rng = np.random.default_rng(1)
    for z in zs:
        args = []
        for a in kernel.inputs:
            if a["name"] in ("z", "zbar"):
                args.append(z if a["name"] == "z" else np.concatenate([z, [0, 0, 1, 0, 0, 1]]))
            elif a["name"] == "P":
                args.append(P)
            elif a["name"] == "gains":
                args.append(CTRL.G)
            elif a["name"] == "jets":
                args.append(JETS[a["size"]])
            elif a["name"] == "x":
                args.append(K.state_transform(z, P))
            else:
                args.append(rng.normal(size=a["size"]))
        try:
            ext = kernel(*args)  # through the extension where it is built (kernels/fastcall.py)
        except slc.SlungloadError as exc:
            ext = exc
        calls = []
        checked, fast_call = kernel._checked, kernel._fast_call
        kernel._checked = lambda arrays: (calls.append(1), checked(arrays))[1]
        kernel._fast_call = None  # the ctypes fast path
        try:
            try:
                fast = kernel(*args)
            except slc.SlungloadError as exc:
                fast = exc
        finally:
            kernel._checked, kernel._fast_call = checked, fast_call
        assert calls, "the fast path was not taken for exact float64 arrays"
        try:
            full = kernel(*(a[None] for a in args))
        except slc.SlungloadError as exc:
            assert type(fast) is type(exc) and type(ext) is type(exc) and str(ext) == str(fast)
            continue
        fast = fast if isinstance(fast, tuple) else (fast,)
        ext = ext if isinstance(ext, tuple) else (ext,)
        full = full if isinstance(full, tuple) else (full,)
        for e, f, g in zip(ext, fast, full):
            assert type(e) is np.ndarray and e.shape == f.shape and np.array_equal(e, f), name
            assert np.array_equal(f, g[0]), name


def test_each_failing_check_falls_back_to_the_full_paths_error():
    z = slc.paper_initial_state()
    bad = z.copy()
    bad[0] = np.nan
    with pytest.raises(NonFiniteError):
        K.R_affine(bad, P)
    far = z.copy()
    far[3:6] = far[0:3] + [0.0, 0.0, -P[3]]  # cable 1 straight down: theta outside the domain
    with pytest.raises(DomainError, match="R_affine"):
        K.R_affine(far, P)
    wrong = P.copy()
    wrong[0] = -1.0  # never validated: the fast path does not trust it
    with pytest.raises(ParameterError, match="mass m must be positive"):
        K.R_affine(z, wrong)
    with pytest.raises(ParameterError, match="mass m must be positive"):
        K.vector_field(z, np.zeros(6), wrong)


def test_params_objects_and_views_take_the_fast_path_with_the_same_answer():
    z = slc.paper_initial_state()
    a = K.R_affine(z, slc.Params())
    b = K.R_affine(np.repeat(z, 2)[::2], P)  # a strided view of the same numbers
    c = K.R_affine(z[None], P)
    for x, y, w in zip(a, b, c):
        assert np.array_equal(x, y) and np.array_equal(x, w[0])


def test_ctrl_scalar_time_path_equals_the_array_path():
    zs, ts = _states(10, seed=3)
    for z, t in zip(zs, ts[:10] + 0.123):
        assert np.array_equal(CTRL.jets(float(t)), CTRL.jets(np.array([t]))[0])
        assert np.array_equal(CTRL(float(t), z), K.closed_loop_input(z[None], CTRL.jets(np.array([t])), P, CTRL.G)[0])


def test_a_trajectory_whose_scalar_path_refuses_takes_the_array_path():
    import sympy as sp

    t = sp.Symbol("t")
    traj = slc.trajectories.from_sympy([sp.sqrt(t - 1), 0, 1], t)  # complex for t < 1
    with pytest.raises(ParameterError, match="not real"):
        traj.jets(0.5)
    assert np.array_equal(traj.jets(2.0), traj.jets(np.array([2.0]))[0])


def test_batches_take_the_checked_c_batch_and_fall_back_with_the_full_paths_error():
    zs, _ = _states(50, seed=4)
    kernel = K.R_affine
    calls = []
    batch = kernel._checked_batch
    kernel._checked_batch = lambda arrays, shape: (calls.append(1), batch(arrays, shape))[1]
    try:
        A, B = kernel(zs, P)
        bad = zs.copy()
        bad[17, 3:6] = bad[17, 0:3] + [0.0, 0.0, -P[3]]  # cable 1 of state 17 straight down: outside Z~
        with pytest.raises(DomainError, match=r"index \(17,\)|\[17\]|17"):
            kernel(bad, P)
    finally:
        kernel._checked_batch = batch
    assert len(calls) == 2
    for i in (0, 17, 49):
        a, b = kernel(zs[i], P)
        assert np.array_equal(a, A[i]) and np.array_equal(b, B[i])


def test_the_c_finiteness_check_finds_every_kind_of_non_finite_entry():
    import ctypes

    f = K.lib.slungload_all_finite
    f.restype, f.argtypes = ctypes.c_int, [ctypes.c_void_p, ctypes.c_int]
    for n in (1, 3, 4, 5, 48, 56):
        a = np.resize(np.array([1.7e308, -1.7e308, 5e-324, -0.0, 1.0]), n)  # finite extremes
        assert f(a.ctypes.data, n) == 1
        for bad in (np.nan, np.inf, -np.inf):
            for j in {0, n // 2, n - 1}:
                b = a.copy()
                b[j] = bad
                assert f(b.ctypes.data, n) == 0, (n, j, bad)


def test_the_numpy_solve_one_state_at_a_time_equals_its_batch_and_the_c_solve():
    """The NumPy runtime solves one state on Python floats and batches with array operations, both
    in the C's order of operations: on these states all three give the same bits."""
    kn = slc.load_kernels("numpy")
    zs, _ = _states(40, seed=5)
    nus = np.random.default_rng(6).normal(0, 3, (40, 6))
    batch = kn.input_transform(zs, nus, P)
    c = K.input_transform(zs, nus, P)
    for i in range(40):
        assert np.array_equal(kn.input_transform(zs[i], nus[i], P), batch[i])
    assert np.abs(batch - c).max() <= 1e-12 * np.abs(c).max()
    jets = ATT.jets(0.7)
    rate_one = kn.closed_loop_input_rate(zs[3], zs[3] * 0.1, jets, P, CTRL.G)
    rate_batch = kn.closed_loop_input_rate(zs[3:5], zs[3:5] * 0.1, jets, P, CTRL.G)
    for one, many in zip(rate_one, rate_batch):
        assert np.array_equal(one, many[0])


# --- the CPython extension (kernels/fastcall.py): the same calls without ctypes ---------------------
def test_the_extension_is_in_use_where_python_headers_exist():
    """Where Python.h exists (this machine) the extension builds and every kernel with a checked C
    call of at most 8 arrays takes it; elsewhere the kernels call through ctypes (the tests above)."""
    import os
    import sysconfig

    from slungload_codegen.kernels import fastcall

    if not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")):
        pytest.skip("no Python headers: the ctypes path serves")
    assert fastcall.module() is not None
    taken = [n for n in K.names if getattr(K, n)._fast_call is not None]
    assert {"vector_field", "R_affine", "input_transform", "closed_loop_input", "state_transform"} <= set(taken)
    # its documented cap, MAX_ARGS = 8 arrays in and out: thrust_propelled_terms has 9 and calls through ctypes
    nine = K.thrust_propelled_terms
    assert len(nine.inputs) + len(nine.outputs) == 9 and "thrust_propelled_terms" not in taken
    assert K._state_ok is not None


def _ext(kernel, *args):
    return kernel._fast_call(kernel._fast_kernel, args)


def test_the_extension_declines_what_it_does_not_know_and_the_full_path_decides():
    """None (the full path then checks and words the error) for: P never validated, then taken once
    the full path has validated it; an invalid P; a non-finite or out-of-domain state; a strided view,
    a float32 array, a list, a 2-D state, a subclass of ndarray and a wrong arity."""
    if K.R_affine._fast_call is None:
        pytest.skip("the extension is not built here")
    z = slc.paper_initial_state()
    fresh = P.copy()
    fresh[0] = 0.512345  # a valid P the validator has not seen
    assert _ext(K.R_affine, z, fresh) is None
    K.R_affine(z, fresh)  # the full path validates it ...
    assert _ext(K.R_affine, z, fresh) is not None  # ... and the extension now knows it
    wrong = P.copy()
    wrong[1] = -1.0
    assert _ext(K.R_affine, z, wrong) is None
    with pytest.raises(ParameterError, match="mass m1 must be positive"):
        K.R_affine(z, wrong)
    bad = z.copy()
    bad[4] = np.inf
    assert _ext(K.R_affine, bad, P) is None
    far = z.copy()
    far[3:6] = far[0:3] + [0.0, 0.0, -P[3]]
    assert _ext(K.R_affine, far, P) is None
    with pytest.raises(DomainError, match="R_affine"):
        K.R_affine(far, P)

    class Sub(np.ndarray):
        pass

    for odd in (np.repeat(z, 2)[::2], z.astype(np.float32), list(z), z[None], z.view(Sub)):
        assert _ext(K.R_affine, odd, P) is None
        a, b = K.R_affine(odd if not isinstance(odd, np.ndarray) or odd.ndim == 1 else odd, P), K.R_affine(z, P)
        assert np.allclose(np.asarray(a[0]).reshape(-1), b[0].reshape(-1), rtol=1e-6)
    assert K.R_affine._fast_call(K.R_affine._fast_kernel, (z,)) is None  # arity: the full path raises
    with pytest.raises(TypeError, match="takes 2 arguments"):
        K.R_affine(z)


def test_the_extension_keeps_no_reference_and_fresh_outputs():
    """Many calls leave the inputs' reference counts as they were, and each output is a new array
    owned by the caller only (no aliasing between calls)."""
    import sys

    if K.closed_loop_input._fast_call is None:
        pytest.skip("the extension is not built here")
    z, jets, G = slc.paper_initial_state(), CTRL.jets(0.5), slc.Gains()
    held = (z, jets, P, G, G._array)  # a Gains object's array is read through its attribute
    before = [sys.getrefcount(a) for a in held]
    outs = [K.closed_loop_input(z, jets, P, G) for _ in range(1000)]
    assert [sys.getrefcount(a) for a in held] == before
    plain = [np.empty(6)]
    assert sys.getrefcount(outs[-1]) == sys.getrefcount(plain[-1])  # held by the list alone, as a new array is
    outs[0][0] = 123.0
    assert outs[1][0] != 123.0 and np.array_equal(outs[1], outs[2])
    theta = K.theta_flow(z, P)  # 0-d outputs, as the ctypes path gives them
    assert [np.shape(v) for v in theta] == [(), (), (), (6,)]


def test_without_the_extension_ctypes_serves_the_same_answers():
    """SLUNGLOAD_FASTCALL=0 (as on a machine without Python's headers): no extension, the same bits."""
    import subprocess
    import sys

    code = ("import numpy as np, slungload_codegen as slc\n"
            "k = slc.load_kernels('c')\n"
            "assert k.vector_field._fast_call is None and k._state_ok is None\n"
            "c = slc.PaperController(slc.Params())\n"
            "z = slc.paper_initial_state()\n"
            "for i in range(300): u = c(0.3, z)\n"
            "assert c.trajectory._c is None\n"
            "print(repr(u.tolist()))\n")
    import os

    env = dict(os.environ, SLUNGLOAD_FASTCALL="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    z = slc.paper_initial_state()
    for _ in range(300):
        u = CTRL(0.3, z)
    assert eval(out.stdout) == u.tolist()


def test_the_transformed_domain_in_c_never_accepts_what_python_refuses():
    """X~ in C (slungload_check_transformed, the checked calls of nu_cl, state_transform_inverse, …)
    is stricter than the Python check by a relative 1e-9 of the tolerance: at the tolerance's edge C
    declines and the Python path decides (here: accepts, with the batch path's bits); past it both
    refuse, with the Python path's words; theta outside (0, pi/4) alike."""
    from slungload_codegen.kernels.validate import MANIFOLD_TOL
    from slungload_codegen.layout import X

    z = slc.paper_initial_state()
    x0 = K.state_transform(z, P)
    jets, G = CTRL.jets(0.5), CTRL.G
    for scale, accepted in ((0.5, True), (1 - 1e-11, True), (1 + 1e-6, False)):
        x = x0.copy()
        x[X.n] *= 1 + scale * MANIFOLD_TOL
        c_ok = K.nu_cl._checked([x, jets, P, G])[1] == 0
        assert c_ok == (scale == 0.5)  # C takes only the clear case
        if accepted:
            assert np.array_equal(K.nu_cl(x, jets, P, G), K.nu_cl(x[None], jets, P, G)[0])
        else:
            with pytest.raises(DomainError, match=r"nu_cl: x is outside X~: \|n\| = "):
                K.nu_cl(x, jets, P, G)
    x = x0.copy()
    x[X.theta] = np.pi / 4 + 1e-9
    with pytest.raises(DomainError, match=r"theta = .* is outside \(0, pi/4\)"):
        K.nu_cl(x, jets, P, G)
    assert K.state_transform_inverse._checked([x, P])[1] == 0  # X~ of h is theta in (0, pi)


@pytest.mark.parametrize("name", [n for n in K.names if getattr(K, n)._fast_call is not None])
def test_the_extension_declines_every_wrong_shape_of_every_input(name):
    """For each input of each kernel the extension takes: one entry too few, one too many, a 0-d
    array and an empty one are declined (None), and the call then raises the full path's ShapeError
    (the contract of kernels/loader.py: 'expected to have shape (..., n)'), never reads past an array."""
    kernel = getattr(K, name)
    z = slc.paper_initial_state()
    good = []
    for a in kernel.inputs:
        good.append({"z": z, "zbar": np.concatenate([z, [0, 0, 1, 0, 0, 1]]), "P": P, "gains": CTRL.G.copy(),
                     "x": K.state_transform(z, P)}.get(a["name"], JETS.get(a["size"], np.full(a["size"], 0.1))))
    for i, a in enumerate(kernel.inputs):
        for wrong in (np.zeros(a["size"] - 1), np.zeros(a["size"] + 1), np.array(1.0), np.zeros(0)):
            args = list(good)
            args[i] = wrong
            assert _ext(kernel, *args) is None, (name, a["name"], wrong.shape)
            with pytest.raises(slc.ShapeError, match=rf"{a['name']} is expected to have shape \(\.\.\., {a['size']}\)"):
                kernel(*args)
