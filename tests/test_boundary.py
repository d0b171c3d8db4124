"""Near the boundary of Z̃ the kernels return finite values or raise; cond(B_R) shows the degradation."""

import numpy as np
import pytest

import slungload_codegen as slc

P = slc.Params()
DOCUMENTED = (slc.ShapeError, slc.DTypeError, slc.NonFiniteError, slc.ParameterError, slc.DomainError)


def state(theta, psi=0.3, tilt=0.0, v=0.2):
    """A state at cable angle theta, yaw psi, with N tilted by `tilt` from vertical, moving."""
    k = slc.load_kernels("numpy")
    n = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    x = np.concatenate([[0.1, 0.2, 0.3], [v, 0, 0], n, [0, v, 0], [theta, v, psi, -v]])
    return k.state_transform_inverse(x, P)


def call_all(kernels, z):
    rng = np.random.default_rng(0)
    jets = slc.trajectories.paper().jets(0.0).reshape(15)
    G = slc.Gains()
    calls = [
        lambda: kernels.vector_field(z, rng.normal(0, 10, 6), P),
        lambda: kernels.tensions(z, rng.normal(0, 10, 6), P),
        lambda: kernels.n_N_flow(z, P),
        lambda: kernels.theta_flow(z, P),
        lambda: kernels.psi_flow(z, P),
        lambda: kernels.R_affine(z, P),
        lambda: kernels.state_transform(z, P),
        lambda: kernels.input_transform(z, rng.normal(0, 3, 6), P),
        lambda: kernels.closed_loop_input(z, jets, P, G),
    ]
    outcomes = []
    for f in calls:
        try:
            out = f()
        except DOCUMENTED:
            outcomes.append("raised")
            continue
        for o in out if isinstance(out, tuple) else (out,):
            assert np.isfinite(o).all()
        outcomes.append("finite")
    return outcomes


@pytest.mark.parametrize("k", range(1, 10))
def test_towards_the_edges_of_the_domain(kernels, k):
    eps = 10.0**-k
    for z in (state(eps), state(np.pi / 4 - eps), state(0.3, tilt=np.pi / 2 - eps)):
        call_all(kernels, z)


def test_condition_number_grows_towards_the_edge(kernels):
    conds = [float(kernels.input_transform_condition(state(10.0**-k), P)) for k in range(1, 6)]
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
