"""A true plant that differs from the controller's model: mismatch, external forces, noise, limits."""

import numpy as np
import pytest
from conftest import INPUTS, rel_err, states
from hypothesis import given
from hypothesis import strategies as st

import slungload_codegen as slc

P = slc.Params()
Z0 = slc.paper_initial_state(P)
FORCES = st.lists(st.floats(-5, 5), min_size=9, max_size=9).map(np.array)


def forced_reference(z, u, f, Pa):
    """Newton with external forces, tensions from the manifold's second-order constraint (by hand)."""
    m, m1, m2, l1, l2 = Pa[:5]
    g = Pa[7]
    p, p1, p2, v, v1, v2 = (z[3 * i : 3 * i + 3] for i in range(6))
    F, F1, F2 = f[0:3], f[3:6], f[6:9]
    n1, n2 = (p1 - p) / l1, (p2 - p) / l2
    # unknowns T1, T2 from n_i.(a_i - a) = -|v_i - v|^2 / l_i
    M = np.array([[1 / m1 + 1 / m, (n1 @ n2) / m], [(n1 @ n2) / m, 1 / m2 + 1 / m]])
    rhs = np.array([n1 @ (u[:3] + F1) / m1 - n1 @ F / m + (v1 - v) @ (v1 - v) / l1,
                    n2 @ (u[3:] + F2) / m2 - n2 @ F / m + (v2 - v) @ (v2 - v) / l2])
    T1, T2 = np.linalg.solve(M, rhs)
    e3 = np.array([0, 0, 1.0])
    a = (T1 * n1 + T2 * n2 + F) / m - g * e3
    a1 = (u[:3] + F1 - T1 * n1) / m1 - g * e3
    a2 = (u[3:] + F2 - T2 * n2) / m2 - g * e3
    return np.array([T1, T2]), np.concatenate([v, v1, v2, a, a1, a2])


@given(states(), INPUTS, FORCES)
def test_forced_model_matches_a_hand_written_one_and_stays_tangent(kernels, zP, u, f):
    z, Pa = zP
    T_ref, zdot_ref = forced_reference(z, u, f, Pa)
    assert rel_err(kernels.forced_tensions(z, u, f, Pa), T_ref) < 1e-9
    zdot = kernels.forced_vector_field(z, u, f, Pa)
    assert rel_err(zdot, zdot_ref) < 1e-9
    for i in (1, 2):  # second derivative of |p_i - p|^2 / 2 vanishes
        r, dv = z[3 * i : 3 * i + 3] - z[0:3], z[9 + 3 * i : 12 + 3 * i] - z[9:12]
        da = zdot[9 + 3 * i : 12 + 3 * i] - zdot[9:12]
        assert abs(dv @ dv + r @ da) < 1e-10 * (1 + dv @ dv + np.abs(da).max())
    assert rel_err(kernels.forced_vector_field(z, u, np.zeros(9), Pa), kernels.vector_field(z, u, Pa)) < 1e-13


@pytest.mark.parametrize("engine", ["c", "python"])
def test_no_perturbation_reproduces_the_nominal_run_bit_for_bit(engine):
    ctrl = slc.PaperController(P)
    nominal = slc.simulate(ctrl, Z0, engine=engine)
    for plant in (slc.Plant(), slc.Plant(params=P, force=np.zeros(9), noise_std=0.0)):
        res = slc.simulate(ctrl, Z0, engine=engine, plant=plant)
        assert np.array_equal(res.z, nominal.z) and np.array_equal(res.u, nominal.u)
        assert np.array_equal(res.tensions, nominal.tensions) and res.status == nominal.status


PLANTS = {
    "heavier load": slc.Plant(params=slc.Params(m=0.6)),
    "wind": slc.Plant(force=[1.0, 0, 0, 0.3, 0, 0, 0, -0.3, 0]),
    "gusts": slc.Plant(force=lambda t: np.outer(np.sin(t), [0.5, 0.2, 0, 0, 0, 0, 0, 0, 0])),
    "noise": slc.Plant(noise_std=1e-3, seed=4),
    "thrust limit": slc.Plant(thrust_limit=[17.0, 24.0]),
}


@pytest.mark.parametrize("name", sorted(PLANTS))
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_compiled_and_python_loops_agree_on_perturbed_plants(name, method):
    ctrl = slc.PaperController(P, off_manifold="project")
    a = slc.simulate(ctrl, Z0, plant=PLANTS[name], method=method, engine="c")
    b = slc.simulate(ctrl, Z0, plant=PLANTS[name], method=method, engine="python")
    assert a.status == b.status and a.z.shape == b.z.shape
    assert np.abs(a.z - b.z).max() <= 1e-12 * max(1.0, np.abs(b.z).max())
    assert np.array_equal(a.saturated, b.saturated)


def test_thrust_limits_are_enforced_and_reported():
    res = slc.simulate(slc.PaperController(P), Z0, plant=PLANTS["thrust limit"])
    norms = np.linalg.norm(res.u.reshape(-1, 2, 3), axis=2)
    assert np.all(norms <= np.array([17.0, 24.0]) * (1 + 1e-12))
    assert res.saturated.any() and not res.saturated.all()
    assert np.all(norms[res.saturated].max(axis=1) >= 16.99)


def test_noisy_measurements_need_a_controller_that_projects_them():
    """A noisy measurement is off the manifold: a controller that refuses such states is refused up
    front, not run on a theta that is not the state's."""
    with pytest.raises(slc.ParameterError, match="off_manifold='project'"):
        slc.simulate(slc.PaperController(P), Z0, t_final=0.1, plant=slc.Plant(noise_std=1e-3))


def test_a_function_controller_declares_its_policy_too():
    """Noise reaches slc.controller(fn) only if it declares off_manifold='project', and then projected."""
    law = slc.PaperController(P, off_manifold="project")
    with pytest.raises(slc.ParameterError, match=r"slc.controller\(fn, off_manifold='project'\)"):
        slc.simulate(slc.controller(law), Z0, t_final=0.1, plant=slc.Plant(noise_std=1e-3))
    seen = []

    def fn(t, z):
        seen.append(slc.validate.state_violation(z, P.array()))
        return law(t, z)

    res = slc.simulate(slc.controller(fn, off_manifold="project"), Z0, t_final=0.5,
                       plant=slc.Plant(noise_std=1e-3, seed=3))
    assert res.status.ok and seen and all(v is None for v in seen)
    with pytest.raises(slc.ParameterError, match=r"off_manifold must be one of \('refuse', 'project'\)"):
        slc.controller(fn, off_manifold="ignore")


def test_noise_is_seeded():
    ctrl = slc.PaperController(P, off_manifold="project")
    a = slc.simulate(ctrl, Z0, t_final=2.0, plant=slc.Plant(noise_std=1e-3, seed=1))
    b = slc.simulate(ctrl, Z0, t_final=2.0, plant=slc.Plant(noise_std=1e-3, seed=1))
    c = slc.simulate(ctrl, Z0, t_final=2.0, plant=slc.Plant(noise_std=1e-3, seed=2))
    assert np.array_equal(a.z, b.z) and not np.array_equal(a.z, c.z)


def test_constant_load_force_gives_the_steady_error_of_the_bounded_double_integrator():
    """Hovering under a constant force F on the load: e_p points along F, of the size
    σ_sp⁻¹(Δa/k_p), Δa = (I − N M⁻¹ Nᵀ) F/m the acceleration F adds once the tensions adjust."""
    ctrl = slc.PaperController(P, trajectory=slc.trajectories.hover([0, 0, 0]))
    G = slc.Gains()
    for F in ([0.2, 0, 0], [0, 0, 0.3]):
        F = np.array(F)
        res = slc.simulate(ctrl, Z0, t_final=40.0, plant=slc.Plant(force=np.concatenate([F, np.zeros(6)])))
        assert res.status.ok
        z = res.z[-1]
        n1, n2 = (z[3:6] - z[0:3]) / P.l1, (z[6:9] - z[0:3]) / P.l2
        N = np.column_stack([n1, n2])
        M = np.array([[P.m / P.m1 + 1, n1 @ n2], [n1 @ n2, P.m / P.m2 + 1]])
        da = (F - N @ np.linalg.solve(M, N.T @ F)) / P.m
        y = da / G.k_p
        predicted = G.s_p * y / np.sqrt(1 - y**2)
        j = int(np.argmax(np.abs(F)))
        assert np.sign(z[j]) == np.sign(F[j])
        assert 0.5 < z[j] / predicted[j] < 2.0
        assert np.abs(res.z[-1, 9:12]).max() < 1e-6  # it is a steady state


def test_a_mismatched_load_still_tracks_but_worse():
    ctrl = slc.PaperController(P)
    nominal = slc.simulate(ctrl, Z0)
    heavy = slc.simulate(ctrl, Z0, plant=PLANTS["heavier load"])
    err = lambda r: np.linalg.norm(r.z[-1, :3] - ctrl.trajectory.position(r.t[-1]))  # noqa: E731
    assert heavy.status.ok and err(heavy) > 10 * err(nominal)


def test_bad_plants_are_refused_before_any_run():
    with pytest.raises(slc.ParameterError, match="noise_std must be one number or 18 numbers, finite and >= 0"):
        slc.Plant(noise_std=-1.0)
    with pytest.raises(slc.ParameterError, match=r"thrust_limit must be > 0"):
        slc.Plant(thrust_limit=0.0)
    with pytest.raises(slc.ParameterError, match="mass m must be positive"):
        slc.Plant(params=[-0.5, 1.4, 2.0, 0.5, 0.7, 0.4, 0.6, 9.81])
    with pytest.raises(slc.ShapeError, match=r"Plant.force is expected to have shape \(\.\.\., 9\)"):
        slc.Plant(force=[1.0, 0.0])
    with pytest.raises(slc.ParameterError, match="plant must be a slc.Plant"):
        slc.simulate(slc.PaperController(P), Z0, plant={"wind": 1})
    with pytest.raises(slc.DomainError, match="initial state: z is off the constraint manifold"):
        slc.simulate(slc.PaperController(P), Z0, plant=slc.Plant(params=slc.Params(l1=0.6)))


def test_a_gust_acts_on_its_half_open_window():
    """[start, start + duration): on at its start, off at its end, as the samples of a run see it."""
    g = slc.gust((0, 0, 6.0), start=4.0, duration=0.3)
    assert g(np.array([3.9999, 4.0, 4.2999, 4.3, 4.3001]))[:, 2].tolist() == [0.0, 6.0, 6.0, 0.0, 0.0]
    rows = slc.Plant(force=g).forces(n_steps=1000, dt=0.01)  # at t = j dt/2: 4.3 s is row 860
    assert rows[800, 2] == 6.0 and rows[859, 2] == 6.0 and rows[860, 2] == 0.0 and rows[799, 2] == 0.0
