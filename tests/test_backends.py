"""C and NumPy agree to 1e-12; both agree with a direct sympy.lambdify of the derived expressions."""

import zlib

import numpy as np
import pytest
import sympy as sp
from conftest import PAPER_P, rel_err

import slungload_codegen as slc


def _random_args(kernel, rng, n):
    """Valid inputs for every argument of a kernel, batch n."""
    knp = slc.load_kernels("numpy")
    x = np.zeros((n, 16))
    for i in range(n):
        a, b = rng.uniform(0, 0.6), rng.uniform(-np.pi, np.pi)
        nv = np.array([np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)])
        w = rng.normal(size=3)
        w -= nv * (nv @ w)
        x[i] = np.concatenate([rng.uniform(-2, 2, 3), rng.normal(size=3), nv, w,
                               [rng.uniform(0.1, 0.7), rng.normal(), rng.uniform(-1.4, 1.4), rng.normal()]])
    P = np.tile(PAPER_P, (n, 1))
    P[:, 0] = rng.uniform(0.2, 1.5, n)
    P[:, 3] = rng.uniform(0.3, 1.2, n)
    P[:, 5] = rng.uniform(0.25, 0.75, n)
    P[:, 6] = 1 - P[:, 5]
    z = knp.state_transform_inverse(x, P)
    # thrust directions within ~35 degrees of the cables, so the attitude law is defined
    r = []
    for i in (1, 2):
        n_i = (z[:, 3 * i : 3 * i + 3] - z[:, 0:3]) / P[:, 2 + i, None]
        e = rng.normal(0, 0.35, (n, 3))
        e *= np.minimum(1.0, 0.8 / np.linalg.norm(e, axis=1, keepdims=True))  # |e| < 1 keeps r_i.n_i > 0
        ri = n_i + e
        r.append(ri / np.linalg.norm(ri, axis=1, keepdims=True))
    out = {"z": z, "x": x, "P": P, "u": rng.normal(0, 10, (n, 6)), "nu": rng.normal(0, 3, (n, 6)),
           "gains": np.tile(slc.Gains().array(), (n, 1)), "zbar": np.concatenate([z] + r, axis=1),
           "v": np.concatenate([rng.uniform(10, 30, (n, 2)), rng.normal(0, 1, (n, 6))], axis=1),
           "zdot": rng.normal(0, 1, (n, 18)), "xdot": rng.normal(0, 1, (n, 16)), "nudot": rng.normal(0, 1, (n, 6)),
           "jets_dot": rng.normal(size=(n, 15)), "f": rng.normal(0, 2, (n, 9)),
           "taut": rng.integers(0, 2, (n, 2)).astype(float), "target": rng.normal(0, 1, (n, 2)),
           # disturbance rejection (docs/math.md §12): estimates, their rates, the observer's state and settings
           "dhat": rng.normal(0, 0.5, (n, 8)), "dhat_rate": rng.normal(0, 0.5, (n, 8)),
           "dhat_acc": rng.normal(0, 0.5, (n, 8)), "b": rng.normal(0, 3, (n, 8)), "obs": rng.normal(0, 1, (n, 32)),
           "observer": np.column_stack([rng.uniform(2, 30, n), rng.uniform(2, 30, n), rng.uniform(1e-3, 0.05, n)])}
    return [out[a["name"]] if a["name"] != "jets" else rng.normal(size=(n, a["size"])) for a in kernel["inputs"]]


NAMES = [k["name"] for k in slc.load_kernels("numpy").manifest["kernels"]]


@pytest.mark.parametrize("name", NAMES)
def test_c_and_numpy_agree(kc, knp, name):
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # stable across processes, unlike hash()
    meta = next(k for k in knp.manifest["kernels"] if k["name"] == name)
    args = _random_args(meta, rng, 64)
    a = getattr(kc, name)(*args)
    b = getattr(knp, name)(*args)
    for ca, nb in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
        assert ca.shape == nb.shape
        # relative to each sample's output scale
        scale = np.maximum(1.0, np.abs(nb).reshape(64, -1).max(axis=1))
        err = np.abs(ca - nb).reshape(64, -1).max(axis=1) / scale
        assert err.max() < 1e-12, f"{name}: C and NumPy differ by {err.max():.2e}"


@pytest.fixture(scope="module")
def derived():
    from derive.kernels import all_kernels

    return {k.name: k for k in all_kernels()}


# the fused u_cl is left out: its expanded form (g and nu_cl substituted into ubar) is too large to
# lambdify; tests/test_controllers.py checks it against the chain of the three kernels tested here
EXPRESSION_KERNELS = [k["name"] for k in slc.load_kernels("numpy").manifest["kernels"]
                      if not k["composite"] and not k["name"].endswith("_rate")
                      and k["name"] not in ("closed_loop_input_closed_form", "closed_loop_input_rejecting_closed_form")]


@pytest.mark.parametrize("name", EXPRESSION_KERNELS)
def test_generated_matches_direct_lambdify(knp, derived, name):
    spec = derived[name]
    syms = [s for a in spec.inputs for s in a.symbols]
    exprs = spec.expanded_outputs()
    f = sp.lambdify(syms, exprs, modules="numpy", cse=True)  # sympy's own CSE, not ours
    meta = next(k for k in knp.manifest["kernels"] if k["name"] == name)
    rng = np.random.default_rng(7)
    args = _random_args(meta, rng, 8)
    gen = getattr(knp, name)(*args)
    gen = gen if isinstance(gen, tuple) else (gen,)
    for i in range(8):
        flat_in = np.concatenate([a[i] for a in args])
        direct = np.array(f(*flat_in), dtype=float)
        ours = np.concatenate([g[i].ravel() for g in gen])
        assert rel_err(ours, direct) < 1e-12, name


def test_broadcasting_of_params_against_batch(kernels):
    rng = np.random.default_rng(1)
    meta = next(k for k in kernels.manifest["kernels"] if k["name"] == "state_transform")
    z, P = _random_args(meta, rng, 5)
    single = np.stack([kernels.state_transform(z[i], P[i]) for i in range(5)])
    assert rel_err(kernels.state_transform(z, P), single) < 1e-14
    # one parameter set for the whole batch; and a (2, 5) batch of states
    x = kernels.state_transform(z, P)
    zp = kernels.state_transform_inverse(x, PAPER_P)
    assert zp.shape == (5, 18)
    xp = kernels.state_transform(np.stack([zp, zp]), PAPER_P)
    assert xp.shape == (2, 5, 16)
    assert rel_err(xp[1], x) < 1e-12
    assert kernels.state_transform(np.zeros((0, 18)), PAPER_P).shape == (0, 16)


LANE_COMPOSITES = ("input_transform", "closed_loop_input")  # composites with a hand-written lanes body
LANE_KERNELS = [k["name"] for k in slc.load_kernels("c").manifest["kernels"] if k["lanes"]]


def test_the_kernels_with_lanes_are_the_batch_workhorses():
    """Every expression kernel has lanes but the forward-mode rates (point by point in the attitude
    loop) and the Jacobian (point by point in linearization), and the two composites with a
    hand-written lanes body."""
    kernels = slc.load_kernels("c").manifest["kernels"]
    expected = {k["name"] for k in kernels if not k["composite"] and not k["name"].endswith("_rate")
                and k["name"] != "vector_field_jacobian"}
    assert set(LANE_KERNELS) == expected | set(LANE_COMPOSITES)


@pytest.mark.parametrize("name", LANE_KERNELS)
def test_the_batch_lanes_give_the_one_point_bits(kc, name):
    """Batches run SLUNGLOAD_LANES points at a time on AVX2 (the lanes of each kernel): every output
    equals the one-point kernel's bit for bit, in full blocks, in the remainder, with broadcast
    (stride 0) parameters, and through the checked batch."""
    meta = next(k for k in kc.manifest["kernels"] if k["name"] == name)
    n = 11  # two blocks of 4 and a remainder of 3
    args = _random_args(meta, np.random.default_rng(7), n)
    f = getattr(kc, name)
    batch = f(*args)
    batch = batch if isinstance(batch, tuple) else (batch,)
    for i in range(n):
        one = f(*[np.ascontiguousarray(a[i]) for a in args])
        one = one if isinstance(one, tuple) else (one,)
        for b, o in zip(batch, one):
            assert np.array_equal(b[i], o), (name, i)
    if "P" in [a["name"] for a in meta["inputs"]]:  # one parameter set for the whole batch (stride 0)
        k = [a["name"] for a in meta["inputs"]].index("P")
        shared = list(args)
        shared[k] = args[k][0]
        # the states were drawn for their own P: with P[0] for all, only kernels without a domain take them
        if not meta["requires"]:
            out = f(*shared)
            out = out if isinstance(out, tuple) else (out,)
            for i in range(n):
                one = f(*[np.ascontiguousarray(a[i]) if j != k else args[k][0] for j, a in enumerate(shared)])
                one = one if isinstance(one, tuple) else (one,)
                for b, o in zip(out, one):
                    assert np.array_equal(b[i], o), (name, i)


def test_the_lanes_run_where_the_cpu_has_avx2(kc):
    """The test above exercises the lanes only where they are used: on this kind of machine, they are."""
    with open("/proc/cpuinfo") as fh:
        avx2 = " avx2" in fh.read()
    assert kc.lib.slungload_lanes_available() == int(avx2)


@pytest.mark.parametrize("name", LANE_COMPOSITES)
def test_a_failing_point_inside_a_block_of_lanes_is_found_and_named(kc, name):
    """A point outside Z~ in the middle of a block: the lanes hand the block back, point by point finds it."""
    meta = next(k for k in kc.manifest["kernels"] if k["name"] == name)
    args = _random_args(meta, np.random.default_rng(3), 9)
    z, P = args[0].copy(), args[2]  # (z, nu, P) and (z, jets, P, gains)
    z[5, 6:9] = z[5, 0:3] + (z[5, 3:6] - z[5, 0:3]) * P[5, 4] / P[5, 3]  # n2 = n1: theta = 0
    with pytest.raises(slc.DomainError, match=r"index \(5,\)"):
        getattr(kc, name)(z, *args[1:])
