"""Jacobians (derived symbolically, forward mode for u_cl) and linearization in minimal coordinates."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import states
from hypothesis import given
from numdiff import assert_agrees, derivative

import slungload_codegen as slc
from slungload_codegen.sim.linearize import constraint_jacobian, input_jacobian, tangent_basis

P = slc.Params()
G = slc.Gains()


def _richardson(f, x, d, h):
    return derivative(lambda s: f(x + s * d), h).value


@given(states())
def test_vector_field_jacobians_agree_with_finite_differences(kernels, zP):
    z, Pa = zP
    u = np.array([0.3, -0.2, 20.0, -0.1, 0.4, 30.0])
    A, B = kernels.vector_field_jacobian(z, u, Pa)
    h = 1e-4
    for j, e in enumerate(np.eye(18)):
        assert_agrees(A[:, j], derivative(lambda s: kernels.vector_field(z + s * e, u, Pa), h), what=f"dZ/dz_{j}")
    for j, e in enumerate(np.eye(6)):
        assert_agrees(B[:, j], derivative(lambda s: kernels.vector_field(z, u + s * e, Pa), h), what=f"dZ/du_{j}")


def test_the_tangent_basis_is_an_orthonormal_chart_of_the_manifold():
    z = slc.paper_initial_state(P)
    T = tangent_basis(z, P)
    assert T.shape == (18, 14)
    assert np.abs(T.T @ T - np.eye(14)).max() < 1e-12
    assert np.abs(constraint_jacobian(z, P) @ T).max() < 1e-12


def test_the_input_jacobian_is_exact_along_every_direction():
    """∂u_cl/∂z from two forward-mode rate calls per column, against Richardson differences."""
    ctrl = slc.PaperController(P)
    z = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=1.3).z[-1]
    K = input_jacobian(ctrl, 1.3, z)
    fd = np.column_stack([_richardson(lambda zz: ctrl.unchecked(1.3, zz), z, e, 1e-4) for e in np.eye(18)])
    assert np.abs(K - fd).max() < 1e-6 * (1 + np.abs(fd).max())


def _hover():
    point = np.array([0.3, -0.2, 1.0])
    ctrl = slc.PaperController(P, trajectory=slc.trajectories.hover(point))
    x = np.concatenate([point, np.zeros(3), [0, 0, 1], np.zeros(3), [G.theta_star, 0, 0, 0]])
    return ctrl, ctrl.kernels.state_transform_inverse(x, P)


def test_the_closed_loop_at_hover_has_the_eigenvalues_the_gains_put_on_the_decoupled_subsystems():
    """Exact: the cable angle s² + k_ωθ s + k_θ/(θ*(π/4 − θ*)) (the barrier's slope at θ*), the yaw
    s² + k_ωψ s + 2 k_ψ (sin 2ψ), the vertical load position s² + k_v s + k_p (σ'(0) = 1; the thrust
    T = Uᵀn moves the load along n = e3).  The other eight are the horizontal channels, x and y alike
    (four each: the load's position and velocity, n's tilt and its rate, coupled through g δn and the
    backstepping): not set by one gain, but stable."""
    ctrl, z = _hover()
    assert np.abs(ctrl.kernels.vector_field(z, ctrl(0.0, z), P)).max() < 1e-12  # an equilibrium
    ev = slc.linearize(ctrl, 0.0, z, minimal=True).eigenvalues()
    th = G.theta_star
    predicted = np.concatenate([np.roots([1, G.k_omega_theta, G.k_theta / (th * (np.pi / 4 - th))]),
                                np.roots([1, G.k_omega_psi, 2 * G.k_psi]), np.roots([1, G.k_v, G.k_p])])
    rest = list(ev)
    for p in predicted:
        j = int(np.argmin(np.abs(np.array(rest) - p)))
        assert abs(rest[j] - p) < 1e-8, (p, rest[j])
        rest.pop(j)
    rest = np.array(rest)
    assert len(rest) == 8 and (rest.real < -0.1).all()
    assert all(np.sum(np.abs(rest - r) < 1e-6) >= 2 for r in rest)  # x and y alike: each one twice


def test_the_minimal_linearization_agrees_with_differences_along_the_manifold():
    ctrl = slc.PaperController(P)
    z = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=2.0).z[-1]
    lin = slc.linearize(ctrl, 2.0, z, minimal=True)
    T = lin.basis
    field = lambda zz: ctrl.kernels.vector_field(zz, ctrl.unchecked(2.0, zz), P)  # noqa: E731
    fd = np.column_stack([T.T @ _richardson(field, z, d, 1e-4) for d in T.T])
    assert np.abs(lin.A - fd).max() < 1e-6 * (1 + np.abs(fd).max())


def test_the_open_loop_pair_is_stabilizable_only_in_minimal_coordinates():
    ctrl, z = _hover()
    u = ctrl(0.0, z)
    full = slc.linearize_plant(P, z, u)
    small = slc.linearize_plant(P, z, u, minimal=True)

    def rank(lin, n):
        return np.linalg.matrix_rank(np.hstack([np.linalg.matrix_power(lin.A, i) @ lin.B for i in range(n)]))

    assert full.A.shape == (18, 18) and rank(full, 18) == 14  # the four constraint directions
    assert small.A.shape == (14, 14) and rank(small, 14) == 14


def test_linearize_refuses_what_it_cannot_differentiate():
    with pytest.raises(slc.ParameterError, match="differentiates the paper's fully actuated law"):
        slc.linearize(slc.AttitudeController(P), 0.0, slc.paper_initial_state(P))
    foreign = slc.controller(lambda t, z: np.zeros(6), name="zero")
    for fn in (slc.linearize, input_jacobian):  # not an AttributeError on the law's missing P
        with pytest.raises(slc.ParameterError, match=r"controller\(zero.*is not one .*linearize_plant"):
            fn(foreign, 0.0, slc.paper_initial_state(P))
    with pytest.raises(slc.ShapeError, match="one state"):
        slc.linearize(slc.PaperController(P), 0.0, np.zeros((2, 18)))


def test_the_paper_trajectory_linearizes_to_stabilizable_pairs_in_minimal_coordinates():
    ctrl = slc.PaperController(P)
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=2.0)
    pairs = slc.linearize_along(ctrl, res, every=50)
    assert len(pairs) == 5 and all(p.A.shape == (14, 14) and p.B.shape == (14, 6) for p in pairs)
    for lin in pairs:
        ctrb = np.hstack([np.linalg.matrix_power(lin.A, i) @ lin.B for i in range(14)])
        assert np.linalg.matrix_rank(ctrb) == 14
