"""SPEC §2: tensions, vector field, tangency to the manifold, input-affine split."""

import numpy as np
import reference as ref
from conftest import INPUTS, rel_err, states
from hypothesis import given


@given(states(), INPUTS)
def test_vector_field_is_tangent_to_the_manifold(kernels, zP, u):
    """Both constraints' first and second time derivatives vanish along Z."""
    z, P = zP
    zdot = kernels.vector_field(z, u, P)
    p, v, a = z[0:3], z[9:12], zdot[9:12]
    for i in (1, 2):
        r, dv, da = z[3 * i : 3 * i + 3] - p, z[9 + 3 * i : 12 + 3 * i] - v, zdot[9 + 3 * i : 12 + 3 * i] - a
        assert abs(r @ dv) < 1e-12 * (1 + np.abs(dv).max())  # d/dt |r|² / 2 (constraint 2 itself)
        assert abs(dv @ dv + r @ da) < 1e-10 * (1 + dv @ dv + np.abs(da).max())  # d²/dt² |r|² / 2
        # and the velocity constraint's derivative, by finite differences along the flow's 2-jet
        h = 1e-5
        def c2(s):
            rs = r + s * dv + 0.5 * s * s * da
            return rs @ (dv + s * da)
        assert abs((c2(h) - c2(-h)) / (2 * h)) < 1e-6 * (1 + dv @ dv + np.abs(da).max())


@given(states(), INPUTS)
def test_affine_split_reproduces_the_vector_field(kernels, zP, u):
    """A(z) + B(z_k) u = Z(z, u); B has zero kinematic rows and no z_d dependence."""
    z, P = zP
    A, B = kernels.vector_field_affine(z, P)
    assert rel_err(A + B @ u, kernels.vector_field(z, u, P)) < 1e-12
    assert np.all(B[:9] == 0)
    z2 = z.copy()
    z2[9:] += 1.0
    assert rel_err(kernels.vector_field_affine(z2, P)[1], B) < 1e-14


@given(states(), INPUTS)
def test_tensions_and_vector_field_match_the_reference(kernels, zP, u):
    z, P = zP
    assert rel_err(kernels.tensions(z, u, P), ref.tensions(z, u, P)) < 1e-9
    assert rel_err(kernels.vector_field(z, u, P), ref.vector_field(z, u, P)) < 1e-9


def test_paper_tensions_at_t0(kernels):
    """SPEC §9: with the paper's gains the tensions at t = 0 are (2.215, 3.322) N."""
    import slungload_codegen as slc

    P = slc.Params()
    z0 = slc.paper_initial_state(P)
    u0 = slc.PaperController(P, backend=kernels.backend)(0.0, z0)
    np.testing.assert_allclose(kernels.tensions(z0, u0, P), [2.215, 3.322], atol=5e-4)
