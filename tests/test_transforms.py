"""SPEC §5–6: the input transformation, the decoupling identities (26a–c), and h = g⁻¹."""

import numpy as np
import slungload_codegen as slc
import reference as ref
from conftest import INPUTS, PAPER_P, params, rel_err, states, transformed_states
from hypothesis import given
from hypothesis import strategies as st
from numdiff import assert_agrees, derivative

E3 = np.array([0.0, 0.0, 1.0])


@given(states(), INPUTS)
def test_input_transform_achieves_nu_bar_and_fixes_the_tension_ratio(kernels, zP, nu):
    """R(z, ū(z, ν)) = ν̄(z, ν) exactly, and T1/T2 = w1/w2."""
    z, P = zP
    u = kernels.input_transform(z, nu, P)
    A_R, B_R = kernels.R_affine(z, P)
    nb = kernels.nu_bar(z, nu, P)
    assert rel_err(A_R + B_R @ u, nb) < 1e-9
    T1, T2 = kernels.tensions(z, u, P)
    assert abs(T1 * P[6] - T2 * P[5]) < 1e-9 * (abs(T1) + abs(T2) + 1)


@given(states(), INPUTS)
def test_the_closed_form_blocks_are_B_Rs(kernels, zP, nu):
    """The closed form's two 2x2 blocks, rebuilt from B_R (R_affine): their rank margins (sin^2 of the
    angle between the rows) match, and B_R has no coupling where the closed form assumes none.

    gamma_i moves u_i along e_i = n_i x a (a = n1 x n2) by m_i l_i per unit n-double-dot, beta_i along a;
    neither changes n_i.u_i, so the tensions stay.  Rows: a.tau_N, theta^(2) | b.tau_N, psi^(2), b = N x a."""
    z, P = zP
    _, B = kernels.R_affine(z, P)
    n1, n2 = (z[3:6] - z[0:3]) / P[3], (z[6:9] - z[0:3]) / P[4]
    a = np.cross(n1, n2)
    b = np.cross(P[5] * n1 + P[6] * n2, a)
    rows = np.stack([a @ B[3:6], B[6], b @ B[3:6], B[7]])
    cols = np.zeros((6, 4))
    for i, (n, mass, length) in enumerate(((n1, P[1], P[3]), (n2, P[2], P[4]))):
        cols[3 * i:3 * i + 3, i] = mass * length * np.cross(n, a)  # gamma_i
        cols[3 * i:3 * i + 3, 2 + i] = mass * length * a  # beta_i
    C = rows @ cols
    E, G = C[0:2, 0:2], C[2:4, 2:4]
    scale = np.abs(C).max()
    assert np.abs(C[0:2, 2:4]).max() < 1e-10 * scale and np.abs(C[2, 0:2]).max() < 1e-10 * scale

    def sin2(M):
        return np.linalg.det(M) ** 2 / ((M[0] @ M[0]) * (M[1] @ M[1]))

    _, margin = kernels.input_transform_closed_form(z, nu, P)
    assert np.allclose(margin, [sin2(E), sin2(G)], rtol=1e-8, atol=1e-12)
    assert np.all(margin > slc.layout.TOLERANCES["RANK_TOL"] ** 2) and np.all(margin <= 1 + 1e-12)


@given(states(), INPUTS)
def test_R_affine_matches_reference(kernels, zP, nu):
    z, P = zP
    A, B = kernels.R_affine(z, P)
    rA, rB = ref.R_affine(z, P)
    assert rel_err(A, rA) < 1e-9 and rel_err(B, rB) < 1e-9
    assert rel_err(kernels.input_transform(z, nu, P), ref.input_transform(z, nu, P)) < 1e-9
    assert np.linalg.matrix_rank(B) == 6


@given(states(), INPUTS)
def test_decoupling_identities(kernels, zP, nu):
    """Dg(z) Z(z, ū(z, ν)) = (v, T n_N − g e3, ω_N × n_N, Π(n_N) τ, θ⁽¹⁾, τ_θ, ψ⁽¹⁾, τ_ψ) (26a–c, test 5).

    Dg·Z by central differences along the flow's tangent z + s Z, with one Richardson step, within
    the difference's own error bound (tests/numdiff.py: O(h⁴) truncation estimated from two step
    sizes, plus rounding; with h = 1e-3/|Z| that is ~1e-10 of the largest term).
    """
    z, P = zP
    u = kernels.input_transform(z, nu, P)
    zdot = kernels.vector_field(z, u, P)
    dg = derivative(lambda s: kernels.state_transform(z + s * zdot, P), 1e-3 / (1 + np.abs(zdot).max()))
    x = kernels.state_transform(z, P)
    n, w = x[6:9], x[9:12]
    tau = nu[1:4]
    rhs = np.concatenate([x[3:6], nu[0] * n - P[7] * E3, np.cross(w, n), tau - n * (n @ tau),
                          [x[13], nu[4], x[15], nu[5]]])
    assert_agrees(rhs, dg, what="Dg Z(z, ubar)")


@given(states())
def test_state_transform_matches_reference(kernels, zP):
    z, P = zP
    assert rel_err(kernels.state_transform(z, P), ref.state_transform(z, P)) < 1e-9


@given(transformed_states(), params())
def test_g_of_h_is_identity_on_X(kernels, x, P):
    """g(h(x)) = x on X̃."""
    z = kernels.state_transform_inverse(x, P)
    assert ref.in_domain(z, P)
    assert rel_err(kernels.state_transform(z, P), x) < 1e-9


@given(states(), st.booleans())
def test_h_of_g_is_identity_on_the_branch(kernels, zP, swap):
    """h(g(z)) = z where δ points along +ĥ (α > 0); the other branch maps to the swapped configuration."""
    z, P = zP
    x = kernels.state_transform(z, P)
    assert rel_err(kernels.state_transform_inverse(x, P), z) < 1e-9
    # g is two-to-one: a state on the other branch has the same ψ (heading mod π) but α < 0
    n1, n2 = (z[3:6] - z[0:3]) / P[3], (z[6:9] - z[0:3]) / P[4]
    hhat = np.array([np.cos(x[14]), np.sin(x[14]), 0.0])
    assert (n1 - n2) @ hhat > 0


def test_paper_initial_angles(kernels):
    """SPEC §9: θ(0) ≈ 20.63°, ψ(0) ≈ 56.55°."""
    import slungload_codegen as slc

    x = kernels.state_transform(slc.paper_initial_state(), PAPER_P)
    assert abs(np.degrees(x[12]) - 20.63) < 0.01 and abs(np.degrees(x[14]) - 56.55) < 0.01
