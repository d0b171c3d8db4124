"""Hybrid cables (Plant(cables="hybrid"), SPEC §11): the derived modes and impulse
against hand-written mechanics, the events located inside the plant steps, the C stepper against the
Python loop, the re-tightening rule, and the MuJoCo plant as an outside truth."""

import json
import subprocess
import sys

import math

import numpy as np
import pytest
from conftest import states
from hypothesis import given
from hypothesis import strategies as st

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError
from slungload_codegen.layout import P as P_
from slungload_codegen.layout import Z
from slungload_codegen.outputs.report import slack_report

E3 = np.array([0.0, 0.0, 1.0])
MODES = [(1.0, 1.0), (0.0, 1.0), (1.0, 0.0), (0.0, 0.0)]
GUST = slc.gust((0.0, 0.0, 6.0), 4.0, 0.3)  # the README's gust: 6 N up on the load from 4.0 s for 0.3 s


def _slackened(z, P, taut, shrink):
    """z with each slack cable's vehicle moved towards the load to (1 - shrink) l_i."""
    z = z.copy()
    for i, block in enumerate((Z.p1, Z.p2)):
        if not taut[i]:
            z[block] = z[Z.p] + (1.0 - shrink) * (z[block] - z[Z.p])
    return z


def _masses(P):
    return P[P_.m], P[P_.m1], P[P_.m2]


# --- the modes: each the mechanics of its cables ------------------------------------------------------
@given(states(), st.lists(st.floats(-20, 20), min_size=15, max_size=15), st.sampled_from(MODES),
       st.floats(0.01, 0.5))
def test_each_mode_is_newton_with_its_taut_cables_kept_at_length(kernels, zP, uf, taut, shrink):
    z, P = zP
    u, f, taut = np.array(uf[:6]), np.array(uf[6:]), np.array(taut)
    z = _slackened(z, P, taut, shrink)
    T = kernels.hybrid_tensions(z, u, f, taut, P)
    zdot = kernels.hybrid_vector_field(z, u, f, taut, P)
    m, m1, m2 = _masses(P)
    p, v = z[Z.p], z[Z.v]
    n = [(z[b] - p) / np.linalg.norm(z[b] - p) for b in (Z.p1, Z.p2)]
    a = zdot[Z.v]
    # Newton, written out by hand: the load pulled by the taut cables, each vehicle by its own
    assert np.allclose(zdot[: 9], z[9:], rtol=0, atol=0)
    assert np.allclose(m * a, T[0] * n[0] + T[1] * n[1] + f[0:3] - m * P[P_.g] * E3, rtol=1e-10, atol=1e-9)
    for i, (mi, ub, fb, ab, pb, vb) in enumerate(((m1, slice(0, 3), slice(3, 6), Z.v1, Z.p1, Z.v1),
                                                   (m2, slice(3, 6), slice(6, 9), Z.v2, Z.p2, Z.v2))):
        assert np.allclose(mi * zdot[ab], u[ub] + f[fb] - T[i] * n[i] - mi * P[P_.g] * E3, rtol=1e-10, atol=1e-9)
        if taut[i]:  # d²/dt² |p_i - p|² / 2 = |v_i - v|² + (p_i - p)·(a_i - a) = 0: the cable keeps its length
            dv, r = z[vb] - v, z[pb] - p
            scale = 1.0 + np.abs(dv @ dv) + np.abs(r) @ (np.abs(zdot[ab]) + np.abs(a))
            assert abs(dv @ dv + r @ (zdot[ab] - a)) < 1e-10 * scale
        else:
            assert T[i] == 0.0


def test_both_taut_is_the_forced_model(kernels):
    z = slc.paper_initial_state()
    P = slc.Params().array()
    u, f = np.array([1.0, -2, 15, 0.5, 1, 22]), np.array([0.3, 0, 1, 0, 0.2, 0, -0.1, 0, 0.4])
    assert np.allclose(kernels.hybrid_vector_field(z, u, f, np.ones(2), P), kernels.forced_vector_field(z, u, f, P),
                       rtol=1e-14, atol=1e-13)
    assert np.allclose(kernels.hybrid_tensions(z, u, f, np.ones(2), P), kernels.forced_tensions(z, u, f, P),
                       rtol=1e-14, atol=1e-13)


# --- the impulse: momentum, the targets, the energy the inelastic formula loses ------------------------
def _kinetic(z, P):
    m, m1, m2 = _masses(P)
    return 0.5 * (m * z[Z.v] @ z[Z.v] + m1 * z[Z.v1] @ z[Z.v1] + m2 * z[Z.v2] @ z[Z.v2])


def _momentum(z, P):
    m, m1, m2 = _masses(P)
    return m * z[Z.v] + m1 * z[Z.v1] + m2 * z[Z.v2]


def _stretching(z, P, i):
    """z with a closing speed of ~1 m/s added along cable i (vehicle i moving away from the load)."""
    z = z.copy()
    b, vb = (Z.p1, Z.v1) if i == 0 else (Z.p2, Z.v2)
    n = (z[b] - z[Z.p]) / np.linalg.norm(z[b] - z[Z.p])
    z[vb] += 1.0 * n
    return z


@given(states(), st.integers(0, 1), st.floats(0.0, 1.0), st.booleans())
def test_a_retightening_conserves_momentum_and_meets_its_target(kernels, zP, i, e, joint):
    z, P = zP
    z = _stretching(z, P, i)
    taut = np.ones(2) if joint else np.eye(2)[i]
    n = [(z[b] - z[Z.p]) / np.linalg.norm(z[b] - z[Z.p]) for b in (Z.p1, Z.p2)]
    rate = [n[k] @ (z[vb] - z[Z.v]) for k, vb in enumerate((Z.v1, Z.v2))]
    target = np.zeros(2)
    target[i] = -e * rate[i]
    za, J = kernels.cable_impulse(z, target, taut, P)
    p0 = _momentum(z, P)
    assert np.allclose(_momentum(za, P), p0, rtol=0, atol=1e-12 * max(1.0, np.abs(p0).max(), np.abs(J).max()))
    assert np.array_equal(za[:9], z[:9])  # an impulse moves nothing
    for k, vb in enumerate((Z.v1, Z.v2)):
        after = n[k] @ (za[vb] - za[Z.v])
        if taut[k]:  # separation speed e times the closing speed; a taut cable kept at its rate 0 target
            assert abs(after - target[k]) < 1e-12 * max(1.0, abs(rate[k]))
        else:  # no impulse on a cable outside the mode (its rate changes with the load's velocity)
            assert J[k] == 0.0


@given(states(), st.integers(0, 1), st.floats(0.0, 1.0))
def test_one_cable_loses_the_inelastic_formulas_energy(kernels, zP, i, e):
    """ΔK = μ (1 − e²) s² / 2, μ = m m_i / (m + m_i): the two-body impact, by hand."""
    z, P = zP
    z = _stretching(z, P, i)
    b, vb = (Z.p1, Z.v1) if i == 0 else (Z.p2, Z.v2)
    n = (z[b] - z[Z.p]) / np.linalg.norm(z[b] - z[Z.p])
    s = n @ (z[vb] - z[Z.v])
    m, mi = P[P_.m], P[P_.m1 + i]
    target = np.zeros(2)
    target[i] = -e * s
    za, J = kernels.cable_impulse(z, target, np.eye(2)[i], P)
    mu = m * mi / (m + mi)
    assert abs((_kinetic(z, P) - _kinetic(za, P)) - 0.5 * mu * (1 - e * e) * s * s) < 1e-12 * max(1.0, _kinetic(z, P))
    assert abs(J[i] - (1 + e) * mu * s) < 1e-12 * max(1.0, abs(J[i]))


@given(states())
def test_two_cables_lose_the_energy_of_the_constrained_impact(kernels, zP):
    """Both held (targets 0): ΔK = (Gv)ᵀ (G M⁻¹ Gᵀ)⁻¹ (Gv) / 2, G the cables' rows, built by hand."""
    z, P = zP
    z = _stretching(_stretching(z, P, 0), P, 1)
    m, m1, m2 = _masses(P)
    n = [(z[b] - z[Z.p]) / np.linalg.norm(z[b] - z[Z.p]) for b in (Z.p1, Z.p2)]
    G = np.zeros((2, 9))
    G[0, 0:3], G[0, 3:6] = -n[0], n[0]
    G[1, 0:3], G[1, 6:9] = -n[1], n[1]
    Minv = np.diag(np.repeat([1 / m, 1 / m1, 1 / m2], 3))
    Gv = G @ z[9:]
    lost = 0.5 * Gv @ np.linalg.solve(G @ Minv @ G.T, Gv)
    za, J = kernels.cable_impulse(z, np.zeros(2), np.ones(2), P)
    assert abs((_kinetic(z, P) - _kinetic(za, P)) - lost) < 1e-10 * max(1.0, _kinetic(z, P))


# --- runs: the README's gust ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def projecting():
    return slc.PaperController(slc.Params(), off_manifold="project")


def _run(ctrl, plant, engine="auto", t_final=10.0, substeps=None):
    return slc.simulate(ctrl, slc.paper_initial_state(), t_final=t_final, control_rate=100, plant=plant,
                        engine=engine, substeps=substeps)


def _error(ctrl, res):
    return float(np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1])))


@pytest.fixture(scope="module")
def gust_c(projecting):
    return _run(projecting, slc.Plant(force=GUST, cables="hybrid"), "c")


@pytest.mark.parametrize("plant", [
    slc.Plant(force=GUST, cables="hybrid"),
    slc.Plant(force=GUST, cables="hybrid", restitution=0.5, noise_std=1e-4, seed=3, thrust_limit=30.0),
], ids=["inelastic", "restitution-noise-limit"])
def test_the_c_stepper_is_the_python_loop(projecting, plant):
    c, py = _run(projecting, plant, "c"), _run(projecting, plant, "python")
    assert c.status == py.status and len(c.t) == len(py.t) == 1001
    for a, b in ((c.z, py.z), (c.u, py.u), (c.tensions, py.tensions)):
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())
    assert np.array_equal(c.saturated, py.saturated)
    assert len(c.slack) == len(py.slack) > 0 and len(c.retightenings) == len(py.retightenings) > 0
    for a, b in zip(c.slack, py.slack):
        assert a.cable == b.cable and abs(a.start - b.start) < 1e-12 and abs(a.max_shortening - b.max_shortening) < 1e-12
        assert (a.end is None) == (b.end is None) and (a.end is None or abs(a.end - b.end) < 1e-12)
    for a, b in zip(c.retightenings, py.retightenings):
        assert (a.cable, a.rule) == (b.cable, b.rule)
        assert abs(a.time - b.time) < 1e-12 and abs(a.impulse - b.impulse) < 1e-12


@pytest.mark.parametrize("engine", ["c", "python"])
def test_the_events_are_located_inside_the_plant_steps(projecting, gust_c, engine):
    """The re-tightenings of 1 ms plant steps are where 0.1 ms steps put them, to far less than a step:
    events found only at step ends would be up to 1 ms off."""
    fine = _run(projecting, slc.Plant(force=GUST, cables="hybrid"), "c", substeps=100)
    coarse = (gust_c if engine == "c" else _run(projecting, slc.Plant(force=GUST, cables="hybrid"), "python"))
    coarse = coarse.retightenings
    assert len(coarse) >= 8
    for a, b in zip(coarse[:8], fine.retightenings[:8]):  # the deep ones, before the stick rule's tail
        assert a.cable == b.cable
        assert abs(a.time - b.time) < 2e-6
        assert abs(a.impulse - b.impulse) < 1e-4 * abs(b.impulse)
    h = 1e-3
    off_grid = [abs(r.time / h - round(r.time / h)) for r in coarse]
    assert min(off_grid) > 1e-6  # none falls on a step boundary


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_cable_never_pushes(projecting, gust_c, engine):
    """Under the restitution rule the other cable, held with the one that snaps, takes a pulling
    impulse or goes slack at that instant; under the stick rule each held cable's impulse over the
    plant step (its impact's and its tension's, Moreau's closure) pulls.  Issue 33: the README gust's
    last (stick) closure pushed cable 1 with -3.75e-4 N s in both engines.  After the gust the cables
    play ping-pong: each snap releases the other cable, which then snaps back a little slower."""
    res = gust_c if engine == "c" else _run(projecting, slc.Plant(force=GUST, cables="hybrid"), "python")
    assert {r.rule for r in res.retightenings} == {"restitution", "stick"}
    assert all(r.impulse > 0 and r.other_impulse >= 0 for r in res.retightenings), min(
        r.other_impulse for r in res.retightenings)
    rest = [r for r in res.retightenings if r.rule == "restitution"]
    snaps = {(r.cable, r.time) for r in rest}
    released = [s for s in res.slack if (3 - s.cable, s.start) in snaps]  # slack the instant the other snaps
    assert len(released) >= 10


def test_the_gust_rides_out_on_hybrid_cables_as_on_mujoco(projecting, gust_c):
    """The outside truth: MuJoCo's stiff tendons (0.1 ms steps) on the same gust."""
    mj = _run(projecting, slc.MujocoPlant(force=GUST))
    ours, theirs = slack_report(gust_c), slack_report(mj)
    assert gust_c.status.ok and mj.status.ok
    for key in ("cable1", "cable2"):
        assert abs(ours[key]["first_s"] - theirs[key]["first_s"]) < 2e-3
        assert abs(ours[key]["last_s"] - theirs[key]["last_s"]) < 2e-3
        assert abs(ours[key]["max_shortening_m"] / theirs[key]["max_shortening_m"] - 1) < 0.02
        assert ours[key]["deep_intervals"] == theirs[key]["deep_intervals"]
    assert abs(ours["both_taut_again_s"] - theirs["both_taut_again_s"]) < 2e-3
    assert abs(_error(projecting, gust_c) / _error(projecting, mj) - 1) < 0.05


def test_the_stick_rule_ends_the_accumulating_impacts(projecting):
    """Each bounce between the cables is slower than the last: a smaller stick speed adds bounces, and
    moves the time both are taut again by less and less (a geometric accumulation point)."""
    runs = [_run(projecting, slc.Plant(force=GUST, cables="hybrid", stick_speed=s), "c")
            for s in (1e-2, 1e-3, 1e-4, 1e-5)]
    counts = [len(r.retightenings) for r in runs]
    taut = [slack_report(r)["both_taut_again_s"] for r in runs]
    assert counts == sorted(counts) and counts[0] < counts[-1]
    steps = np.abs(np.diff(taut))
    assert steps[0] > steps[1] > steps[2]
    assert all(r.retightenings[-1].rule == "stick" for r in runs)
    speeds = [x.closing_speed for x in runs[-1].retightenings if x.rule == "restitution"]
    assert speeds[2:] == sorted(speeds[2:], reverse=True)  # after the first two snaps, ever slower


@pytest.mark.parametrize("engine", ["c", "python"])
def test_without_a_stick_speed_the_sixteenth_event_of_a_step_sticks(projecting, engine):
    """docs/math.md §11: "after 16 events in one step the impact is plastic": with stick_speed = 0 the
    bounces are never slow enough, and the accumulation is ended by that count alone."""
    res = _run(projecting, slc.Plant(force=GUST, cables="hybrid", stick_speed=0.0), engine, t_final=6.0)
    assert res.status.ok
    sticks = [r for r in res.retightenings if r.rule == "stick"]
    assert len(sticks) == 1 and sticks[0].closing_speed > 0.0  # not below the stick speed: the count
    h = 1e-3  # the plant step of _run (control_rate 100, 10 substeps)
    step = math.floor(sticks[0].time / h)
    in_step = [r for r in res.retightenings if math.floor(r.time / h) == step]
    assert len(in_step) == 16 and in_step[-1] is sticks[0]  # the step's sixteenth located event sticks


def test_with_restitution_a_cable_bounces_off_its_length(projecting):
    res = _run(projecting, slc.Plant(force=GUST, cables="hybrid", restitution=0.6), "c")
    bounces = [r for r in res.retightenings if r.rule == "restitution"]
    assert bounces and res.status.ok
    after = {(s.cable, s.start): s for s in res.slack}
    assert all((r.cable, r.time) in after for r in bounces)  # slack again at the instant of each bounce
    # ... and separating: a bounce faster than 5 cm/s flies apart for more than two plant steps before
    # its cable snaps taut again, and shortens (the worst shortening is sampled at step ends and events)
    fast = [after[(r.cable, r.time)] for r in bounces if r.closing_speed > 0.05]
    assert len(fast) >= 10 and all(s.duration > 2e-3 and s.max_shortening > 0 for s in fast)


def test_a_controller_that_refuses_off_manifold_states_stops_at_the_first_slack_sample():
    refusing = slc.PaperController(slc.Params())
    c, py = (_run(refusing, slc.Plant(force=GUST, cables="hybrid"), e) for e in ("c", "python"))
    assert c.status == py.status
    assert c.status.code.value == "left_domain" and "cable 2 is slack" in c.status.message
    assert abs(c.status.time - 4.01) < 1e-9  # the first sample after the slack at 4.0 s


@pytest.mark.parametrize("kwargs, match", [
    ({"cables": "slack"}, "cables must be one of"),
    ({"cables": "hybrid", "restitution": 1.5}, "restitution"),
    ({"cables": "hybrid", "stick_speed": -1.0}, "stick_speed"),
])
def test_bad_cable_settings_are_named(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        slc.Plant(**kwargs)


def test_hybrid_cables_need_sampled_force_control(projecting):
    with pytest.raises(ParameterError, match="sampled-data control"):
        slc.simulate(projecting, slc.paper_initial_state(), t_final=0.1, plant=slc.Plant(cables="hybrid"))
    with pytest.raises(ParameterError, match="tendons"):
        slc.MujocoPlant(cables="taut")


def test_the_command_line_runs_the_issue_and_reports_it(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "slungload_codegen.cli", "simulate", "--scenario", "paper",
                           "--control-rate", "100", "--gust", "0", "0", "6", "4", "0.3", "--cables", "hybrid",
                           "--out", str(out), "--no-figures"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    info = json.loads((out / "summary.json").read_text())
    slack = info["slack"]
    assert slack["went_slack"] and not slack["ends_the_run"] and slack["both_taut_again_s"] > 4.8
    assert slack["cable2"]["first_s"] == 4.0 and slack["cable2"]["deep_intervals"] == 2
    assert slack["retightenings"][0]["impulse_Ns"] > 0.1
    assert info["provenance"]["plant"]["cables"] == "hybrid"
    again = subprocess.run([sys.executable, "-m", "slungload_codegen.cli", "simulate", "--scenario",
                            str(out / "scenario.toml"), "--out", str(tmp_path / "again"), "--no-figures"],
                           capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert json.loads((tmp_path / "again" / "summary.json").read_text())["slack"] == slack


def test_a_run_that_ends_slack_reports_its_open_intervals(projecting):
    plant = slc.Plant(force=GUST, cables="hybrid")
    c, py = (_run(projecting, plant, e, t_final=4.2) for e in ("c", "python"))
    for res in (c, py):
        assert res.status.ok and len(res.slack) == 2 and all(s.end is None for s in res.slack)
        report = slack_report(res)
        assert report["both_taut_again_s"] is None and report["cable2"]["last_s"] is None
        assert report["cable2"]["max_shortening_m"] > 1e-3  # 0.2 s in, deep already
        assert (res.tensions[-1] == 0).all()  # both slack: no force, reported as 0
    assert [s.max_shortening for s in c.slack] == pytest.approx([s.max_shortening for s in py.slack], abs=1e-12)


def test_a_sweep_flies_gusts_on_hybrid_cables():
    """The sweep vocabulary: cables = "hybrid" under [fixed] (a word, lifted to the top), the gust's
    size as an axis, restitution as a value."""
    from slungload_codegen import sweep

    spec = {"name": "gusts", "t_final": 10.0, "axes": {"gust_z": {"values": [0.0, 6.0]}},
            "fixed": {"cables": "hybrid", "control_rate": 100.0, "gust_start": 4.0, "gust_duration": 0.3,
                      "restitution": 0.0}}
    rows = sorted(sweep(spec, progress=False).rows, key=lambda r: r["run"])
    assert [r["status"] for r in rows] == ["converged", "converged"]
    assert rows[0]["min_tension"] > 1.0 and rows[1]["min_tension"] == 0.0  # the gust slackens the cables
    with pytest.raises(ParameterError, match="cables = 'hybrid' runs sampled-data control"):
        sweep({"axes": {"gust_z": {"values": [0.0, 6.0]}}, "cables": "hybrid"}, progress=False)
