"""Near the boundary of Z̃ the kernels return finite values or raise; cond(B_R) shows the degradation."""

import numpy as np
import pytest

import reference as ref
import slungload_codegen as slc
from conftest import rel_err

P = slc.Params()
DOCUMENTED = (slc.ShapeError, slc.DTypeError, slc.NonFiniteError, slc.ParameterError, slc.DomainError)


def state(theta, psi=0.3, tilt=0.0, v=0.2):
    """A state at cable angle theta, yaw psi, with N tilted by `tilt` from vertical, moving."""
    k = slc.load_kernels("numpy")
    n = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    x = np.concatenate([[0.1, 0.2, 0.3], [v, 0, 0], n, [0, v, 0], [theta, v, psi, -v]])
    return k.state_transform_inverse(x, P)


def call_all(kernels, z):
    """Every kernel at z: a documented error, or the value of the independent reference.

    The tolerance grows with cond(B_R) (the rounding of a least-squares solve scales with it; the
    reference's B_R is a difference R(e_j) - R(0), whose rounding scales with |A_R|), with
    1/sin(theta)^2 (theta's derivatives divide by sin theta) and, for u_cl, with the barrier
    theta/(pi/4 - theta): near the edge a wrong finite number is caught, not only a NaN.
    """
    rng = np.random.default_rng(0)
    jets = slc.trajectories.paper().jets(0.0).reshape(15)
    G = slc.Gains()
    Pa = P.array()
    u, nu = rng.normal(0, 10, 6), rng.normal(0, 3, 6)
    zero = np.zeros(6)
    try:
        with np.errstate(all="ignore"):
            A, B = ref.R_affine(z, Pa)  # at the edge sin(theta) = 0: inf, silently
            th = ref.theta_jets(z, zero, Pa)[0]
        scale = max(1.0, np.linalg.cond(B) * (1 + np.abs(A).max() / np.abs(B).max()), 1.0 / np.sin(th) ** 2)
        barrier = th / (np.pi / 4 - th)  # the theta law's barrier amplifies theta's rounding this much
    except (FloatingPointError, ZeroDivisionError, np.linalg.LinAlgError):
        scale = barrier = np.inf
    calls = [
        (lambda: kernels.vector_field(z, u, P), lambda: ref.vector_field(z, u, Pa), 1e-9),
        (lambda: kernels.tensions(z, u, P), lambda: ref.tensions(z, u, Pa), 1e-9),
        (lambda: kernels.R_affine(z, P), lambda: ref.R_affine(z, Pa), 1e-11 * scale),
        (lambda: kernels.state_transform(z, P), lambda: ref.state_transform(z, Pa), 1e-11 * scale),
        (lambda: kernels.input_transform(z, nu, P), lambda: ref.input_transform(z, nu, Pa), 1e-11 * scale),
        (lambda: kernels.closed_loop_input(z, jets, P, G), lambda: ref.closed_loop_input(0.0, z, Pa),
         1e-11 * scale + 1e-14 * barrier),
    ]
    outcomes = []
    for ours, theirs, tol in calls:
        try:
            out = ours()
        except DOCUMENTED:
            outcomes.append("raised")
            continue
        out = np.concatenate([np.ravel(o) for o in (out if isinstance(out, tuple) else (out,))])
        expected = theirs()
        expected = np.concatenate([np.ravel(o) for o in (expected if isinstance(expected, tuple) else (expected,))])
        assert np.isfinite(out).all()
        assert rel_err(out, expected) <= tol, (rel_err(out, expected), tol)
        outcomes.append("finite")
    return outcomes


@pytest.mark.parametrize("k", range(1, 10))
def test_towards_the_edges_of_the_domain(kernels, k):
    eps = 10.0**-k
    for z in (state(eps), state(np.pi / 4 - eps), state(0.3, tilt=np.pi / 2 - eps)):
        call_all(kernels, z)


def test_the_edge_check_fails_on_a_wrong_finite_number(kernels, monkeypatch):
    """The comparison above is not vacuous: a kernel off by 1e-6 near the edge is caught."""
    real = kernels.input_transform
    monkeypatch.setattr(kernels, "input_transform", lambda z, nu, P: real(z, nu, P) * (1 + 1e-6))
    with pytest.raises(AssertionError):
        call_all(kernels, state(1e-2))


def test_condition_number_grows_towards_the_edge(kernels):
    conds = [float(kernels.input_transform_condition(state(10.0**-k), P)) for k in range(1, 4)]
    assert np.all(np.isfinite(conds)) and np.all(np.diff(conds) > 0) and conds[-1] > 1e3 * conds[0]
    batch = np.stack([state(0.5), state(0.05)])
    c = kernels.input_transform_condition(batch, P)
    assert c.shape == (2,) and c[1] > c[0]
    # and where the cables (numerically) coincide the transformation refuses rather than degrade silently
    z = np.zeros(18)
    n = np.array([0.1, 0.1, 1.0]) / np.linalg.norm([0.1, 0.1, 1.0])
    m = n + [1e-13, 0, 0]
    z[3:6], z[6:9] = P.l1 * n, P.l2 * m / np.linalg.norm(m)
    with pytest.raises(slc.DomainError, match=r"\|delta\| = 9\.9e-14: .*psi is undefined"):
        kernels.input_transform(z, np.ones(6), P)
