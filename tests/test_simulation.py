"""SPEC §9: the paper's closed-loop simulation and its claims."""

import json

import numpy as np
import pytest
import reference as ref
from scipy.integrate import solve_ivp

import slungload_codegen as slc
from slungload_codegen.cli import main

P = slc.Params()
W = np.array([P.w1, P.w2])


@pytest.fixture(scope="module")
def ctrl():
    return slc.PaperController(P, backend="c")


@pytest.fixture(scope="module")
def runs(ctrl):
    z0 = slc.paper_initial_state(P)
    return {m: slc.simulate(ctrl, z0, t_final=10.0, dt=0.01, method=m) for m in ("rk4", "euler")}


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_paper_claims(ctrl, runs, method):
    res = runs[method]
    assert res.status.ok, res.status
    assert res.t.shape == (1001,) and res.t[-1] == pytest.approx(10.0) and np.all(res.t == np.arange(1001) * 0.01)
    err = np.linalg.norm(res.z[-1, 0:3] - ctrl.trajectory.position(res.t[-1]))
    assert err < 0.02
    assert abs(np.degrees(res.x[-1, 12]) - 30) < 0.1
    assert abs(np.degrees(res.x[-1, 14])) < 0.1
    assert np.all(res.tensions > 0)
    ratio = res.tensions[:, 0] / res.tensions[:, 1]
    assert np.all(np.abs(ratio - W[0] / W[1]) < 1e-9)
    # the samples are what the docs say they are
    k = ctrl.kernels
    np.testing.assert_allclose(res.u[123], ctrl(res.t[123], res.z[123]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.tensions[123], k.tensions(res.z[123], res.u[123], P), atol=1e-12)
    np.testing.assert_allclose(res.x[123], k.state_transform(res.z[123], P), atol=1e-12)
    # the paper's reported ranges (SPEC §9): tensions about 2.0-3.5 N, thrusts about 16-26 N
    assert 1.8 < res.tensions.min() and res.tensions.max() < 3.6


def test_euler_matches_an_independent_implementation(runs):
    t, Z, U, T = ref.simulate_euler(ref.paper_initial_state(), ref.PAPER_P, t_final=10.0, dt=0.01)
    res = runs["euler"]
    for ours, theirs in ((res.z, Z), (res.u, U), (res.tensions, T)):
        scale = np.maximum(1.0, np.abs(theirs).max(axis=1, keepdims=True))
        assert (np.abs(ours - theirs) / scale).max() < 1e-6


def test_rk4_converges_with_the_step(ctrl, runs):
    fine = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=10.0, dt=0.0025, method="rk4")
    coarse = runs["rk4"]
    assert np.abs(fine.z[::4, 0:3] - coarse.z[:, 0:3]).max() < 1e-6


def test_full_model_and_decoupled_dynamics_are_the_same_system(ctrl, runs):
    """Integrate ẋ = (v, T n − g e3, ω × n, Π(n) τ, ω_θ, τ_θ, ω_ψ, τ_ψ) in x; compare with g(z(t))."""
    k = ctrl.kernels
    g = P.g

    def rhs(t, x):
        nu = k.nu_cl(x, ctrl.jets(t), P, ctrl.G)
        n, w, tau = x[6:9], x[9:12], nu[1:4]
        return np.concatenate([x[3:6], nu[0] * n - [0, 0, g], np.cross(w, n), tau - n * (n @ tau),
                               [x[13], nu[4], x[15], nu[5]]])

    res = runs["rk4"]
    sol = solve_ivp(rhs, (0, 10), res.x[0], method="DOP853", rtol=1e-11, atol=1e-11, t_eval=res.t[::50])
    assert sol.success
    assert np.abs(sol.y.T - res.x[::50]).max() < 1e-5


def test_simulation_stops_with_a_status_when_a_cable_goes_slack():
    """A trajectory that asks the load to fall faster than gravity makes the cables slack."""
    import sympy as sp

    t = sp.Symbol("t")
    traj = slc.trajectories.from_sympy([0, 0, -20 * t**2], t)
    c = slc.PaperController(P, trajectory=traj, backend="c")
    res = c and slc.simulate(c, slc.paper_initial_state(P), t_final=2.0, dt=0.01)
    assert res.status.code in (slc.StatusCode.SLACK_CABLE, slc.StatusCode.LEFT_DOMAIN)
    assert res.status.time < 2.0 and len(res.t) == round(res.status.time / 0.01)
    assert np.all(res.tensions > 0)


def test_bad_simulation_input(ctrl):
    z0 = slc.paper_initial_state(P)
    with pytest.raises(slc.ParameterError, match="dt must be positive"):
        slc.simulate(ctrl, z0, dt=0.0)
    with pytest.raises(slc.ParameterError, match="dt must be positive"):
        slc.simulate(ctrl, z0, dt=-0.1)
    with pytest.raises(slc.ParameterError, match="method must be one of"):
        slc.simulate(ctrl, z0, method="midpoint")
    off = z0.copy()
    off[3:6] *= 1.2
    with pytest.raises(slc.DomainError, match=r"initial state: .*off the constraint manifold.*\|p1 - p\|"):
        slc.simulate(ctrl, off)
    wide = ref.paper_initial_state()  # rebuild with cables 50 degrees apart: outside (0, pi/4)
    n1 = np.array([np.sin(0.45), 0, np.cos(0.45)])
    n2 = np.array([-np.sin(0.45), 0.01, np.cos(0.45)])
    n2 /= np.linalg.norm(n2)
    wide[3:6], wide[6:9] = P.l1 * n1, P.l2 * n2
    with pytest.raises(slc.DomainError, match=r"theta = 0\.9.* rad is outside \(0, pi/4\)"):
        slc.simulate(ctrl, wide)


def test_cli_writes_complete_outputs(tmp_path):
    out = tmp_path / "paper"
    assert main(["simulate", "--scenario", "paper", "--method", "euler", "--dt", "0.01", "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert "trajectory.npz" in names and "summary.json" in names
    # lettered as the paper's Fig. 3: (a)-(b) trajectories, (c) error, (d) angles, (e) inputs, (f) tensions
    assert {"fig3a_trajectory_3d.png", "fig3b_trajectory_top.png", "fig3c_position_error.png", "fig3d_angles.png",
            "fig3e_inputs.png", "fig3f_tensions.png"} <= set(names)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["final_position_error_m"] < 0.02
    data = np.load(out / "trajectory.npz")
    assert data["z"].shape == (1001, 18) and data["x"].shape == (1001, 16)
    # an existing folder is not overwritten without --force
    assert main(["simulate", "--out", str(out), "--no-figures"]) == 2
    assert main(["simulate", "--out", str(out), "--no-figures", "--force", "--t-final", "0.1"]) == 0
    assert json.loads((out / "summary.json").read_text())["samples"] == 11


def test_cli_bad_input_writes_nothing(tmp_path, capsys):
    out = tmp_path / "nothing"
    assert main(["simulate", "--scenario", "moon", "--out", str(out)]) == 2
    assert "unknown scenario 'moon'" in capsys.readouterr().err
    assert main(["simulate", "--dt", "-1", "--out", str(out)]) == 2
    assert "dt must be positive" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_the_paper_initial_state_is_the_one_of_spec_section_9():
    """SPEC §9: θ(0) ≈ 20.63°, ψ(0) ≈ 56.55°, tensions at t = 0 under u_cl (2.215, 3.322) N."""
    z = slc.paper_initial_state(P)
    k = slc.load_kernels("numpy")
    x = k.state_transform(z, P)
    assert abs(np.degrees(x[12]) - 20.63) < 0.005 and abs(np.degrees(x[14]) - 56.55) < 0.005
    T = k.tensions(z, slc.PaperController(P, backend="numpy")(0.0, z), P)
    assert np.abs(T - [2.215, 3.322]).max() < 5e-4
    assert np.abs(z[3:9] - [0.05, 0.07, 0.49, -0.07, -0.10, 0.69]).max() < 0.01
