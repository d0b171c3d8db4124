"""Claims checked against truths that share no code with what they check.

* Momentum: with constant inputs the total momentum of load and vehicles changes by the impulse of
  gravity, the inputs and the external forces alone (the cables are internal), so its samples give
  the times at which the loop applies an external force.
* Statics by hand: at rest under hover inputs, the tensions solve the load's equilibrium, which
  says which column is T1 and which T2.
* Finite differences of the manifold's constraints give its tangent space, hence the minimal
  closed-loop spectrum, without the constraint Jacobian the chart is built from.
* Hand-built states with a cable pointing down are outside Z̃ for every backend and both cables.
* A measured state is projected with the controller's model, never with the true plant's cables.
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.layout import X, Z
from slungload_codegen.sim.linearize import constraint_jacobian

P = slc.Params()
PA = P.array()
Z0 = slc.paper_initial_state(P)
E3 = np.array([0.0, 0.0, 1.0])
M_TOTAL = P.m + P.m1 + P.m2


def _momentum(z):
    return P.m * z[..., Z.v] + P.m1 * z[..., Z.v1] + P.m2 * z[..., Z.v2]


def _hover_forces(T1, T2, n1, n2):
    """u_i = m_i g e3 + T_i n_i: each vehicle at rest holds its weight and its cable's pull."""
    return np.concatenate([P.m1 * P.g * E3 + T1 * n1, P.m2 * P.g * E3 + T2 * n2])


def _rk4_impulse(force, t_samples, h):
    """∫F dt over each step as RK4 integrates a rate that depends on time only: Simpson's rule."""
    out, total = [np.zeros(3)], np.zeros(3)
    for t in t_samples[:-1]:
        total = total + h / 6 * (force(t) + 4 * force(t + h / 2) + force(t + h))
        out.append(total)
    return np.array(out)


@pytest.mark.parametrize("sampling, h", [(dict(dt=0.01), 0.01), (dict(control_rate=50.0, substeps=4), 0.005)])
def test_external_forces_act_at_their_own_times(sampling, h):
    """A horizontal gust on the load from t = 0.053 s for 0.101 s (off the step grid), constant inputs
    that hold the weight: the momentum's samples are the gust's impulse (the cables pull internally)."""
    gust = slc.gust((1.5, 0.0, 0.0), 0.053, 0.101)
    n1, n2 = (Z0[Z.p1] - Z0[Z.p]) / P.l1, (Z0[Z.p2] - Z0[Z.p]) / P.l2
    T = np.linalg.lstsq(np.column_stack([n1, n2]), P.m * P.g * E3, rcond=None)[0]
    u = _hover_forces(T[0], T[1], n1, n2)
    res = slc.simulate(slc.controller(lambda t, z: u), Z0, t_final=0.3, plant=slc.Plant(force=gust), **sampling)
    assert res.status.ok
    fine_t = np.arange(round(0.3 / h) + 1) * h  # the plant's steps
    impulse = _rk4_impulse(lambda t: gust(np.array([t]))[0, :3], fine_t, h)
    stride = round(res.dt / h)
    expected = impulse[::stride] + np.outer(res.t, u[:3] + u[3:] - M_TOTAL * P.g * E3)
    # the projection after each step moves the vehicles' velocities by the step's tiny radial error
    # (~5e-6 kg m/s here); a force applied half a plant step early or late is off by ~F h/2 ≈ 4e-3
    assert np.abs(_momentum(res.z) - expected).max() < 1e-4
    assert np.abs(impulse[-1, 0] - 1.5 * 0.101) < 0.01 * 1.5 * 0.101  # Simpson's rule across the jumps
    assert np.abs(_momentum(res.z[res.t <= 0.04])).max() < 1e-9


@pytest.mark.parametrize("sampling", [dict(dt=0.01), dict(control_rate=50.0, substeps=4)])
def test_both_engines_apply_a_gust_alike(sampling):
    ctrl = slc.PaperController(P)
    plant = slc.Plant(force=slc.gust((1.5, 0.0, 2.0), 0.053, 0.101))
    a = slc.simulate(ctrl, Z0, t_final=0.5, plant=plant, engine="c", **sampling)
    b = slc.simulate(ctrl, Z0, t_final=0.5, plant=plant, engine="python", **sampling)
    assert a.status.ok and b.status.ok and np.abs(a.z - b.z).max() < 1e-12


def _asymmetric_rest_state(a=0.35, b=0.15):
    """Load at the origin at rest, cables in the x-z plane at a and b from the vertical (a ≠ b)."""
    n1 = np.array([np.sin(a), 0.0, np.cos(a)])
    n2 = np.array([-np.sin(b), 0.0, np.cos(b)])
    z = np.zeros(Z.size)
    z[Z.p1], z[Z.p2] = P.l1 * n1, P.l2 * n2
    # T1 sin a = T2 sin b (horizontal), T1 cos a + T2 cos b = m g (vertical)
    T1 = P.m * P.g * np.sin(b) / np.sin(a + b)
    T2 = P.m * P.g * np.sin(a) / np.sin(a + b)
    return z, n1, n2, T1, T2


def test_the_tension_columns_are_the_cables_of_their_labels(monkeypatch):
    z, n1, n2, T1, T2 = _asymmetric_rest_state()
    u = _hover_forces(T1, T2, n1, n2)
    res = slc.simulate(slc.controller(lambda t, zz: u), z, t_final=0.02)
    assert abs(T1 - T2) > 0.5 and res.status.ok
    assert np.allclose(res.tensions[0], [T1, T2], rtol=1e-12)
    assert np.abs(res.z[-1, Z.v]).max() < 1e-12  # in equilibrium: nothing moves
    frames = {}

    class DataFrame:  # what to_pandas hands pandas, without pandas installed
        def __init__(self, cols):
            frames["cols"] = cols

        def set_index(self, key):
            frames["index"] = key
            return self

    monkeypatch.setitem(sys.modules, "pandas", types.SimpleNamespace(DataFrame=DataFrame))
    res.to_pandas()
    cols = frames["cols"]
    assert frames["index"] == "t" and np.array_equal(cols["t"], res.t)
    assert np.allclose(cols["T1"], T1, rtol=1e-12) and np.allclose(cols["T2"], T2, rtol=1e-12)
    assert np.array_equal(cols["p1_x"], res.z[:, Z.p1.start]) and np.array_equal(cols["u2_z"], res.u[:, 5])
    assert np.array_equal(cols["x.theta"], res.x[:, X.theta])


def _constraints(z):
    r1, r2 = z[Z.p1] - z[Z.p], z[Z.p2] - z[Z.p]
    return np.array([r1 @ r1 - P.l1**2, r2 @ r2 - P.l2**2, (z[Z.v1] - z[Z.v]) @ r1, (z[Z.v2] - z[Z.v]) @ r2])


def _central(f, z, eps):
    return np.column_stack([(f(z + eps * e) - f(z - eps * e)) / (2 * eps) for e in np.eye(len(z))])


def test_the_chart_is_the_tangent_space_of_the_constraints_by_finite_differences():
    ctrl = slc.PaperController(P)
    z = slc.simulate(ctrl, Z0, t_final=2.0).z[-1]
    assert np.abs(z[Z.v1] - z[Z.v]).max() > 1e-2  # moving: the velocity terms of the constraints matter
    C_fd = _central(_constraints, z, 1e-6)
    assert np.abs(constraint_jacobian(z, PA) - C_fd).max() < 1e-8
    # the minimal closed-loop spectrum, in a chart made from the differences alone
    T_fd = np.linalg.svd(C_fd)[2][4:].T
    field = lambda zz: ctrl.kernels.vector_field(zz, ctrl.unchecked(2.0, zz), PA)  # noqa: E731
    A_fd = _central(field, z, 1e-6)
    want = np.sort_complex(np.linalg.eigvals(T_fd.T @ A_fd @ T_fd))
    got = np.sort_complex(slc.linearize(ctrl, 2.0, z, minimal=True).eigenvalues())
    assert np.abs(got - want).max() < 1e-4 * np.abs(want).max()


def _state_with_cable_down(i):
    """On the manifold, theta ≈ 40° < 45°, |δ| > 0: only cable i points below the load."""
    up, down = np.array([1.0, 0.3, 0.2]), np.array([1.0, -0.3, -0.2])
    n = [up / np.linalg.norm(up), down / np.linalg.norm(down)]
    if i == 1:
        n = [n[1] * [1, 1, 1], n[0]]
    z = np.zeros(Z.size)
    z[Z.p1], z[Z.p2] = P.l1 * n[0], P.l2 * n[1]
    assert (n[i - 1][2] < 0) and (n[2 - i][2] > 0) and np.degrees(np.arccos(n[0] @ n[1])) < 45
    return z


@pytest.mark.parametrize("cable", [1, 2])
def test_a_cable_pointing_down_is_outside_the_domain_for_every_backend(kernels, cable):
    z = _state_with_cable_down(cable)
    assert not kernels.state_ok(z, PA)
    with pytest.raises(slc.DomainError, match=f"n{cable}.e3"):
        slc.check_state(z, PA)
    with pytest.raises(slc.DomainError):
        kernels.closed_loop_input(z, slc.PaperController(P).jets(0.0), PA, slc.Gains().array())
    flipped = z.copy()
    flipped[Z.p1.start + 3 * (cable - 1) + 2] *= -1  # the same cable pointing up: inside
    assert kernels.state_ok(flipped, PA)


def _seen_by_the_law(plant, **kw):
    """Run the paper's law through a recording controller on ``plant`` (whose parameters differ from the
    model's ``P``) and check that every state it was given has the model's cable lengths; returns
    (law, z0, result, the states seen)."""
    law = slc.PaperController(P, off_manifold="project")
    seen = []

    def recorder(t, z):
        seen.append(np.array(z))
        return law(t, z)

    z0 = slc.paper_initial_state(plant.params)
    res = slc.simulate(slc.controller(recorder, off_manifold="project"), z0, plant=plant, P=P, **kw)
    seen = np.array(seen)
    for block, l in ((Z.p1, P.l1), (Z.p2, P.l2)):
        assert np.abs(np.linalg.norm(seen[:, block] - seen[:, Z.p], axis=1) - l).max() < 1e-12
    return law, z0, res, seen


@pytest.mark.parametrize("engine", ["c", "python"])
def test_measurements_are_projected_with_the_controllers_model(engine):
    """The plant's cables are 10 % longer than the model's: the law must see states with the model's
    cable lengths (its n_i = (p_i - p)/l_i), and both engines agree."""
    plant = slc.Plant(params=slc.Params(l1=0.55, l2=0.77), noise_std=1e-3, seed=2)
    law, z0, res, seen = _seen_by_the_law(plant, t_final=0.3)
    assert res.status.ok and len(seen) >= 30
    ours = slc.simulate(law, z0, t_final=0.3, plant=plant, engine=engine)
    assert np.abs(ours.z - res.z).max() < 1e-12


@pytest.mark.parametrize("engine", ["c", "python"])
def test_hybrid_measurements_are_projected_with_the_controllers_model(engine):
    """The same on hybrid cables, under the README gust (slack cables, then taut again): the law sees
    the model's cable lengths however long the true ones are, and the plant is the true one."""
    plant = slc.Plant(params=slc.Params(l1=0.55, l2=0.77), cables="hybrid", noise_std=1e-4, seed=3,
                      force=slc.gust((0, 0, 6.0), 4.0, 0.3))
    law, z0, res, seen = _seen_by_the_law(plant, t_final=5.0, control_rate=100)
    assert res.status.ok and res.slack and len(seen) == len(res.t)
    taut = np.array([s.end is not None for s in res.slack])
    for block, l in ((Z.p1, 0.55), (Z.p2, 0.77)):  # the true cables keep their own length where taut
        assert np.abs(np.linalg.norm(res.z[0, block] - res.z[0, Z.p]) - l) < 1e-12
    assert taut.all()
    ours = slc.simulate(law, z0, t_final=5.0, control_rate=100, plant=plant, engine=engine)
    assert np.abs(ours.z - res.z).max() < 1e-9


@pytest.mark.parametrize("theta_deg, inside", [(44.9, True), (45.1, False), (50.0, False), (59.0, False)])
def test_the_cable_angle_bound_is_pi_over_4_for_every_backend(kernels, theta_deg, inside):
    """Z̃ holds theta < pi/4 (SPEC §4): cables in the x-z plane at ±theta/2 from the vertical, built by hand."""
    half = np.radians(theta_deg) / 2
    z = np.zeros(Z.size)
    z[Z.p1] = P.l1 * np.array([np.sin(half), 0.0, np.cos(half)])
    z[Z.p2] = P.l2 * np.array([-np.sin(half), 0.0, np.cos(half)])
    assert kernels.state_ok(z, PA) is inside
    if not inside:
        with pytest.raises(slc.DomainError, match="theta"):
            slc.check_state(z, PA)


@pytest.mark.parametrize("stretch, on", [(5e-7, True), (-5e-7, True), (5e-6, False), (-5e-6, False), (1e-4, False)])
def test_the_manifold_tolerance_is_a_relative_1e_6_everywhere(kernels, stretch, on):
    """|p_i - p| = l_i to a relative MANIFOLD_TOL = 1e-6 (SPEC §2): cable 2 stretched by hand, checked by
    the Python check, each backend's state check and the controller's refusal."""
    z = Z0.copy()
    z[Z.p2] = Z0[Z.p2] * (1 + stretch)
    assert kernels.state_ok(z, PA) is on
    found = slc.validate.state_violation(z, PA)
    assert (found is None) is on
    if not on:
        assert "|p2 - p|" in found
        with pytest.raises(slc.DomainError, match=r"\|p2 - p\|"):
            slc.PaperController(P, backend=kernels.backend)(0.0, z)


def test_casadi_written_from_the_math_agrees_with_the_derived_kernels():
    """make bench's peer (benchmarks/natural_casadi.py): CasADi's own tensions solve, forward AD
    along the flow, jacobian in u, ū as a 4x4 solve of AD'd rows (closed form) and by the normal
    equations, and the law with AD of U and ω_c. None of it comes from derive/, so its agreement
    checks our derivation, and a wrong peer cannot flatter the benchmark."""
    from pathlib import Path

    from test_backends import _random_args

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    try:
        import natural_casadi
    finally:
        sys.path.pop(0)
    kc = slc.load_kernels("c")
    meta = {k["name"]: k for k in kc.manifest["kernels"]}["closed_loop_input"]
    functions = natural_casadi.natural_functions()
    rng = np.random.default_rng(11)
    worst = {name: 0.0 for name in functions}
    for _ in range(30):
        z, jets, P_, gains = (a[0] for a in _random_args(meta, rng, 1))
        u, nu = rng.normal(0, 10, 6), rng.normal(0, 3, 6)
        for name, f in functions.items():
            gap = natural_casadi.check({name: f}, kc, z, u, nu, P_, jets, gains)
            worst[name] = max(worst[name], gap)
    assert set(worst) >= {"vector_field", "R_affine", "input_transform", "input_transform_normal", "closed_loop_input"}
    # the normal equations square B_R's condition number; every other way agrees to rounding
    assert worst.pop("input_transform_normal") < 1e-6, worst
    assert max(worst.values()) < 1e-10, worst
