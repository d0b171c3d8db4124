"""Caller-supplied outputs (``kernel(*args, out=...)``): the same numbers written into the caller's
arrays on both backends, through the checked batch, the full path and one state; bad ``out``
arrays named; a kernel's own errors unchanged."""

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import DomainError, DTypeError, ParameterError, ShapeError

P = slc.Params()
Z0 = slc.paper_initial_state(P)
N = 37


@pytest.fixture(scope="module", params=["c", "numpy"])
def k(request):
    return slc.load_kernels(request.param)


def _batch():
    rng = np.random.default_rng(4)
    x = np.tile(slc.load_kernels("numpy").state_transform(Z0, P), (N, 1))
    x[:, 0:3] += rng.normal(0, 0.1, (N, 3))
    z = slc.load_kernels("numpy").state_transform_inverse(x, P)
    u = np.zeros((N, 6))
    u[:, 2], u[:, 5] = 9.0, 13.0
    return z, u


def test_out_gets_the_same_numbers_and_is_returned(k):
    z, u = _batch()
    out = np.full((N, 18), np.nan)
    got = k.vector_field(z, u, P, out=out)
    assert got is out and np.array_equal(out, k.vector_field(z, u, P))
    A, B = np.empty((N, 8)), np.empty((N, 8, 6))
    a, b = k.R_affine(z, P, out=(A, B))
    want = k.R_affine(z, P)
    assert a is A and b is B and np.array_equal(A, want[0]) and np.array_equal(B, want[1])
    # broadcast inputs (one P for the batch, lists converted on the full path)
    u_list = [list(row) for row in u]
    assert np.array_equal(k.vector_field(z, u_list, P, out=np.empty((N, 18))), out)


def test_out_for_one_state_and_a_composite(k):
    o = np.empty(18)
    assert k.vector_field(Z0, np.array([0, 0, 9.0, 0, 0, 13.0]), P, out=o) is o
    z, _ = _batch()
    nu = np.zeros((N, 6))
    ub = np.empty((N, 6))
    assert np.array_equal(k.input_transform(z, nu, P, out=ub), k.input_transform(z, nu, P))


@pytest.mark.parametrize("bad, error, match", [
    (np.empty((N, 17)), ShapeError, r"out zdot must have shape \(37, 18\); got \(37, 17\)"),
    (np.empty((N, 18), dtype=np.float32), DTypeError, "must have dtype float64; got float32"),
    (np.empty((N, 36))[:, ::2], ParameterError, "writeable C-contiguous"),
    ([1.0] * 18, DTypeError, "out zdot must be a NumPy array"),
    ((np.empty((N, 18)), np.empty((N, 18))), DTypeError, r"out must be an array \(zdot\)"),
])
def test_bad_out_arrays_are_named(k, bad, error, match):
    z, u = _batch()
    if isinstance(bad, list):
        bad = (bad,)
    with pytest.raises(error, match=match):
        k.vector_field(z, u, P, out=bad)


def test_an_out_array_may_not_be_read_only_or_overlap_an_input(k):
    z, u = _batch()
    frozen = np.empty((N, 18))
    frozen.flags.writeable = False
    with pytest.raises(ParameterError, match="writeable"):
        k.vector_field(z, u, P, out=frozen)
    zz = z.copy()
    with pytest.raises(ParameterError, match="out zdot overlaps the input z"):  # a named error (issue 33)
        k.vector_field(zz, u, P, out=zz)
    shared = np.empty(N * 8 * 6)
    with pytest.raises(ParameterError, match="overlap each other|C-contiguous"):
        k.R_affine(z, P, out=(shared[: N * 8].reshape(N, 8), shared.reshape(N, 8, 6)))


def test_a_kernels_own_error_is_the_same_with_out(k):
    z, _ = _batch()
    bad = z.copy()
    bad[5, 3:6] = bad[5, 0:3] + np.array([0.0, 0.0, -P.l1])  # cable 1 hanging below the load: outside Z~
    with pytest.raises(DomainError) as plain:
        k.input_transform(bad, np.zeros((N, 6)), P)
    with pytest.raises(DomainError) as into:
        k.input_transform(bad, np.zeros((N, 6)), P, out=np.empty((N, 6)))
    assert str(plain.value) == str(into.value)
