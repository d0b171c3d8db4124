"""The MuJoCo plant (slc.MujocoPlant): the engine against our own sampled-data plant, slack cables,
rigid-body quadrotors, the MJCF, the CLI, and a clear error where MuJoCo is missing.

Tolerances come from the engine's settings (slungload_codegen.sim.mujoco's docstring): at a 0.1 ms
RK4 step, solver tolerance 1e-12 and cable impedance 0.9999 the taut cables stretch by ~3e-9 m and
the paper run agrees with our plant (0.1 ms RK4 substeps, projection) to 1.2e-7 m over 10 s; the
constraint force keeps a 1e-4 relative softness (impedance < 1), 3.4e-4 N at most in the tensions.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.errors import ParameterError, SlungloadError
from slungload_codegen.layout import X, Z
from slungload_codegen.sim.mujoco import SlackInterval
from slungload_codegen.sim.slack import slack_intervals as _slack_intervals

try:  # make setup installs it (requirements-dev.txt): a missing MuJoCo fails here rather than skipping
    import mujoco
except ImportError as exc:  # pragma: no cover
    raise ImportError(f"the MuJoCo plant's tests need MuJoCo: make setup installs it ({exc})") from None

P = slc.Params()
RATE = 100.0
POS_TOL = 1e-6  # m: 8x the worst measured over 10 s (1.2e-7), far below what the default solver gives (3e-4)
TENSION_TOL = 1e-3  # N: 3x the impedance's 3.4e-4


@pytest.fixture(scope="module")
def ctrl():
    return slc.PaperController(P)


def _ours(ctrl, t_final, plant=None):
    """Our own sampled-data plant with the engine's step (0.1 ms RK4, projected)."""
    return slc.simulate(ctrl, slc.paper_initial_state(P), t_final=t_final, control_rate=RATE, substeps=100,
                        plant=plant)


def test_point_mass_vehicles_on_mujoco_agree_with_our_sampled_plant(ctrl):
    ref = _ours(ctrl, 2.0)
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=2.0, control_rate=RATE, plant=slc.MujocoPlant())
    assert res.status.ok and res.plant == "mujoco-point" and res.slack == () and res.substeps == 100
    assert res.t.shape == ref.t.shape and np.array_equal(res.t, ref.t)
    assert np.abs(res.z - ref.z).max() < POS_TOL
    assert np.abs(res.u - ref.u).max() < 1e-4  # the law at states POS_TOL apart
    assert np.abs(res.tensions - ref.tensions).max() < TENSION_TOL
    assert np.allclose(res.tensions[0], (2.215, 3.322), atol=2e-3)  # SPEC §9's values at t = 0, from the engine
    lengths = np.linalg.norm(res.z[:, Z.p1] - res.z[:, Z.p], axis=1)
    assert np.abs(lengths - P.l1).max() < 1e-7  # taut cables barely stretch


def test_the_agreement_needs_the_stiff_cable_settings(ctrl):
    """MuJoCo's default constraint softness (solref 0.02 s, solimp 0.9) moves the vehicles by ~0.3 mm:
    the point-mass comparison above would fail with it, so it checks the settings, not only the loop."""
    ref = _ours(ctrl, 1.0)
    soft = slc.MujocoPlant(cable_timeconst=0.02, cable_impedance=0.9, tolerance=1e-8)
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=1.0, control_rate=RATE, plant=soft)
    assert np.abs(res.z - ref.z).max() > 10 * POS_TOL


def test_a_load_mass_mismatch_gives_the_final_error_of_our_perturbed_plant(ctrl):
    heavier = slc.Params(m=1.2 * P.m)
    ref = _ours(ctrl, 3.0, slc.Plant(params=heavier))
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=3.0, control_rate=RATE,
                       plant=slc.MujocoPlant(params=heavier))
    err = [np.linalg.norm(r.z[-1, Z.p] - ctrl.trajectory.position(3.0)) for r in (ref, res)]
    assert err[0] > 1e-3  # the mismatch matters ...
    assert abs(err[0] - err[1]) < POS_TOL and np.abs(res.z - ref.z).max() < POS_TOL  # ... alike on both plants
    assert np.abs(res.tensions - ref.tensions).max() < TENSION_TOL


@pytest.fixture(scope="module")
def projecting():
    return slc.PaperController(P, off_manifold="project")  # acts on the projection of a slack state


GUST = slc.gust((0.0, 0.0, 6.0), start=4.0, duration=0.3)  # more than the load's weight (4.9 N)


def test_an_upward_gust_slackens_the_cables_the_slack_is_reported_and_the_loop_reconverges(ctrl, projecting):
    gust = GUST
    res = slc.simulate(projecting, slc.paper_initial_state(P), t_final=10.0, control_rate=RATE,
                       plant=slc.MujocoPlant(force=gust))
    assert res.status.ok, res.status
    assert {s.cable for s in res.slack} == {1, 2}
    first = min(s.start for s in res.slack)
    assert 4.0 <= first < 4.05 and max(s.end for s in res.slack) < 5.5
    assert max(s.max_shortening for s in res.slack) > 1e-3  # centimetres of slack, not solver noise
    slack_samples = (res.t > 4.0) & (res.t < 4.3)
    assert (res.tensions[slack_samples] == 0).any()  # the engine reports no force in a slack cable
    err = np.linalg.norm(res.z[:, Z.p] - ctrl.trajectory.position(res.t), axis=1)
    assert err[res.t > 4.2].max() > 0.02 and err[-1] < 0.01  # knocked off, then back on the trajectory
    assert abs(np.degrees(res.x[-1, X.theta]) - 30.0) < 0.1
    # our own model cannot go on: its taut-cable assumption ends the run at the gust
    ours = _ours(ctrl, 10.0, slc.Plant(force=gust))
    assert ours.status.code is slc.StatusCode.SLACK_CABLE and abs(ours.status.time - 4.0) < 0.02


def test_a_controller_that_refuses_off_manifold_states_ends_the_run_at_the_slack(ctrl):
    res = slc.simulate(ctrl, slc.paper_initial_state(P), t_final=6.0, control_rate=RATE,
                       plant=slc.MujocoPlant(force=GUST))
    assert res.status.code is slc.StatusCode.LEFT_DOMAIN and 4.0 <= res.status.time < 4.05
    assert "off_manifold='project'" in res.status.message and "slack" in res.status.message
    assert res.slack and res.slack[0].start < res.status.time  # the engine saw it go slack first
    with pytest.raises(ParameterError, match="off_manifold='project'"):
        slc.simulate(ctrl, slc.paper_initial_state(P), t_final=0.1, control_rate=RATE,
                     plant=slc.MujocoPlant(noise_std=1e-3))


def test_a_function_controller_follows_the_same_rule(projecting):
    """slc.controller(fn) refuses off-manifold measurements unless it declares off_manifold='project',
    as on our own plant: undeclared controllers are not handed projections behind their backs."""
    seen = []

    def law(t, z):
        seen.append(slc.validate.state_violation(z, P.array()))
        return projecting(t, z)

    z0 = slc.paper_initial_state(P)
    plant = slc.MujocoPlant(force=GUST)
    res = slc.simulate(slc.controller(law), z0, t_final=4.2, control_rate=RATE, plant=plant)
    assert res.status.code is slc.StatusCode.LEFT_DOMAIN and 4.0 <= res.status.time < 4.05
    assert "off_manifold='project'" in res.status.message
    seen.clear()
    res = slc.simulate(slc.controller(law, off_manifold="project"), z0, t_final=4.2, control_rate=RATE, plant=plant)
    assert res.status.ok and res.slack
    assert seen and all(v is None for v in seen)  # fn saw projections only

    class Undeclared:  # a controller class that says nothing about off-manifold states: refused too
        state_width, output = 18, "force"

        def __call__(self, t, z):
            return projecting(t, z)

    res = slc.simulate(Undeclared(), z0, t_final=4.2, control_rate=RATE, plant=plant)
    assert res.status.code is slc.StatusCode.LEFT_DOMAIN and 4.0 <= res.status.time < 4.05


def test_a_gust_the_controller_cannot_recover_from_ends_the_run_by_its_domain_check(projecting):
    res = slc.simulate(projecting, slc.paper_initial_state(P), t_final=3.0, control_rate=RATE,
                       plant=slc.MujocoPlant(force=slc.gust((0.0, 0.0, 30.0), 1.0, 0.5)))
    assert res.status.code is slc.StatusCode.LEFT_DOMAIN and 1.0 < res.status.time < 1.5
    assert "theta" in res.status.message and "cannot act" in res.status.message
    assert res.slack  # it went slack before


@pytest.fixture(scope="module")
def attitude():
    return slc.AttitudeController(P)


def test_rigid_body_quadrotors_fly_the_attitude_loop_short(attitude):
    res = slc.simulate(attitude, slc.paper_initial_state(P, attitude=True), t_final=2.0, control_rate=RATE,
                       plant=slc.MujocoPlant(vehicles="rigid"))
    assert res.status.ok and res.plant == "mujoco-rigid" and res.slack == ()
    assert (res.tensions > 1.0).all()
    assert np.allclose(np.linalg.norm(res.zbar[:, Z.size:Z.size + 3], axis=1), 1.0)  # body z axes
    g = np.degrees(res.gamma)
    assert g[0].max() > 5 and g[-1].max() < 0.5 * g[0].max()  # the thrust directions converge


@pytest.mark.slow
def test_rigid_body_quadrotors_complete_the_paper_run_on_the_rate_loop(attitude):
    """The thrust-direction + body-rate inner loop (Quadrotor(loop='rate')); the default geometric
    loop's run is test_attitude_loop's. The paper's world has no air, so the airframe's drag, which
    rigid vehicles otherwise always feel, is off (with it the paper's bounded law is 65 cm off)."""
    res = slc.simulate(attitude, slc.paper_initial_state(P, attitude=True), t_final=10.0, control_rate=RATE,
                       plant=slc.MujocoPlant(vehicles="rigid", drag=False, quadrotor=slc.Quadrotor(loop="rate")))
    assert res.status.ok
    err = np.linalg.norm(res.z[-1, Z.p] - attitude.trajectory.position(10.0))
    assert err < 0.02  # measured 0.81 cm (ideal thrust-direction kinematics: 0.23 cm)
    assert abs(np.degrees(res.x[-1, X.theta]) - 30.0) < 0.1
    assert np.degrees(res.gamma[res.t >= 3.0]).max() < 0.5  # measured 0.06 deg
    assert (res.tensions > 1.0).all() and not res.saturated.any()


def test_the_mjcf_is_made_from_the_params_and_loads_in_mujoco():
    heavier = slc.Params(m=0.6, l2=0.8)
    xml = slc.MujocoPlant(params=heavier).mjcf(P)
    assert xml.startswith("<!-- Generated by slungload-codegen") and "mujoco.viewer" in xml
    model = mujoco.MjModel.from_xml_string(xml)
    masses = [model.body(n).mass[0] for n in ("load", "vehicle1", "vehicle2")]
    assert masses == [0.6, P.m1, P.m2]
    assert np.allclose(model.tendon_range, [[0, P.l1], [0, 0.8]]) and model.tendon_limited.all()
    assert model.opt.gravity[2] == -P.g and model.opt.timestep == 1e-4
    rigid = mujoco.MjModel.from_xml_string(slc.MujocoPlant(vehicles="rigid").mjcf(P))
    assert rigid.nu == 8 and np.allclose(rigid.body("vehicle1").inertia, P.m1 * np.array([0.0144, 0.0144, 0.0256]))


def test_slack_intervals_are_the_steps_a_cable_is_short():
    short = np.zeros((11, 2))
    short[3:5, 0] = [0.01, 0.02]
    short[8, 0] = 1e-3
    short[2, 1] = 1e-13  # within the margin: taut
    found = _slack_intervals(short, 0.1, 1e-12)
    assert found == [SlackInterval(1, 0.3, 0.4, 0.02), SlackInterval(1, 0.8, 0.8, 1e-3)]
    assert found[0].duration == pytest.approx(0.1)


@pytest.mark.parametrize("kwargs, match", [
    (dict(plant=slc.MujocoPlant()), "give control_rate"),
    (dict(plant=slc.MujocoPlant(), control_rate=100, method="euler"), "own RK4"),
    (dict(plant=slc.MujocoPlant(), control_rate=100, engine="numba"), "got engine=.numba."),
    (dict(plant=slc.MujocoPlant(vehicles="rigid"), control_rate=100), "attitude controller"),
])
def test_bad_runs_are_refused_with_a_reason(ctrl, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        slc.simulate(ctrl, slc.paper_initial_state(P), t_final=0.1, **kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(vehicles="jet"), "vehicles"), (dict(timestep=0.0), "timestep"), (dict(cable_impedance=1.0), "impedance"),
    (dict(quadrotor=slc.Quadrotor), "Quadrotor"), (dict(thrust_limit=-1), "thrust_limit"),
])
def test_bad_plants_are_refused(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        slc.MujocoPlant(**kwargs)


def test_bad_quadrotors_and_gusts_are_refused():
    with pytest.raises(ParameterError, match="inertia"):
        slc.Quadrotor(inertia=[[1, 1, 1]])
    with pytest.raises(ParameterError, match="k_omega"):
        slc.Quadrotor(k_omega=float("nan"))
    with pytest.raises(ParameterError, match="body"):
        slc.gust((0, 0, 1), 0.0, 1.0, body="wing")
    with pytest.raises(ParameterError, match="duration"):
        slc.gust((0, 0, 1), 0.0, -1.0)


def test_without_mujoco_the_plant_says_how_to_install_it(ctrl, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    assert not slc.sim.mujoco.mujoco_available()
    with pytest.raises(SlungloadError, match=r'pip install "mujoco==4\.0\.1"'):
        slc.simulate(ctrl, slc.paper_initial_state(P), t_final=0.1, control_rate=100, plant=slc.MujocoPlant())
    from slungload_codegen.cli import main

    code = main(["simulate", "--plant", "mujoco", "--control-rate", "100", "--t-final", "0.1", "--out",
                 str(tmp_path / "o"), "--no-figures"])
    assert code == 2 and not (tmp_path / "o").exists()


def _cli(tmp_path, *args):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "slungload_codegen.cli", "simulate", "--scenario", "paper",
                           "--out", str(out), "--no-figures", *args], capture_output=True, text=True)
    return proc, out


def test_cli_mujoco_run_writes_the_model_and_the_slack_report(tmp_path):
    proc, out = _cli(tmp_path, "--plant", "mujoco", "--control-rate", "100", "--t-final", "4.6",
                     "--gust", "0", "0", "6", "4", "0.3")
    assert proc.returncode == 0, proc.stderr
    info = json.loads((out / "summary.json").read_text())
    assert info["plant"] == "mujoco-point" and info["provenance"]["plant"]["engine"] == "mujoco"
    rep = info["slack"]
    assert rep["went_slack"] and rep["cable2"]["first_s"] == pytest.approx(4.0, abs=0.01)
    assert rep["cable1"]["total_s"] > 0.1 and rep["intervals"][0]["max_shortening_m"] > 0
    assert "slack cables: cable 1" in proc.stdout and not rep["ends_the_run"]
    mujoco.MjModel.from_xml_path(str(out / "model.xml"))  # the file a user opens in MuJoCo's viewer
    assert 'plant = "mujoco"' in (out / "scenario.toml").read_text()


def test_cli_on_our_model_reports_a_slack_cable_as_the_end_of_the_run(tmp_path):
    proc, out = _cli(tmp_path, "--control-rate", "100", "--t-final", "4.5", "--gust", "0", "0", "6", "4", "0.3")
    assert proc.returncode == 3, proc.stderr  # the run did not complete
    rep = json.loads((out / "summary.json").read_text())["slack"]
    assert rep["went_slack"] and rep["ends_the_run"] and rep["at_s"] == pytest.approx(4.0, abs=0.01)


def test_cli_rigid_vehicles_and_the_plant_flags_checked(tmp_path):
    proc, out = _cli(tmp_path, "--plant", "mujoco", "--vehicles", "rigid", "--control-rate", "100", "--t-final", "0.5")
    assert proc.returncode == 0, proc.stderr
    info = json.loads((out / "summary.json").read_text())
    assert info["plant"] == "mujoco-rigid" and info["attitude"] and not info["slack"]["went_slack"]
    assert "final_gamma_deg" in info
    for args, message in ((("--plant", "mujoco"), "give a control rate"),
                          (("--vehicles", "rigid", "--control-rate", "100"), "needs plant = 'mujoco'"),
                          (("--plant", "mujoco", "--attitude", "--control-rate", "100"), "rigid-body vehicles fly")):
        proc, _ = _cli(tmp_path / "bad", *args)
        assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr


def test_a_model_the_engine_cannot_compile_is_a_parameter_error_that_names_the_value():
    law = slc.PaperController(P, off_manifold="project")
    with pytest.raises(ParameterError, match=r"MuJoCo cannot compile .* m = 1e-300.*mass and inertia"):
        slc.simulate(law, slc.paper_initial_state(P), t_final=0.02, control_rate=100,
                     plant=slc.MujocoPlant(params=slc.Params(m=1e-300)))


def test_a_sweep_runs_rigid_quadrotors_on_mujoco():
    """plant and vehicles are words of a spec, at its top or under [fixed]; rigid vehicles fly the attitude law."""
    spec = {"t_final": 0.1, "fixed": {"plant": "mujoco", "vehicles": "rigid", "control_rate": 100.0, "noise_std": 1e-4},
            "axes": {"load_mass_factor": {"values": [0.9, 1.1]}}}
    res = slc.sweep(spec)
    assert res.spec["plant"] == "mujoco" and res.spec["attitude"] and "plant" not in res.spec["fixed"]
    assert [r["status"] for r in res.rows] == ["not_converged"] * 2 and res.rows[0]["min_tension"] < res.rows[1]["min_tension"]
    with pytest.raises(ParameterError, match="plant is given twice"):
        slc.sweeps.validate_spec({**spec, "plant": "model"})
    with pytest.raises(ParameterError, match="needs plant = 'mujoco'"):
        slc.sweeps.validate_spec({"axes": spec["axes"], "vehicles": "rigid"})


def test_a_mujoco_sweep_gives_the_same_table_on_threads_processes_and_dask():
    """The Monte Carlo's words and keys (airframe, turbulence, engine_step, sensor latency) in a sweep,
    run in threads (the default), in processes and on a Dask cluster: the same rows."""
    from concurrent.futures import ProcessPoolExecutor

    import distributed

    spec = {"t_final": 0.3, "sample": "random", "n": 4, "seed": 3, "chunk_size": 1, "plant": "mujoco",
            "vehicles": "rigid", "airframe": "hummingbird", "turbulence": "dryden",
            "fixed": {"control_rate": 100.0, "engine_step": 1e-3, "sensor_latency": 0.01, "noise_std": 1e-3},
            "axes": {"load_mass_factor": {"low": 0.9, "high": 1.1}}}
    threads = slc.sweep(spec).rows
    with ProcessPoolExecutor(2) as pool:
        processes = slc.sweep(spec, executor=pool).rows
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        dask = slc.sweep(spec, executor=client.get_executor()).rows
    assert threads == processes == dask and len({r["final_error"] for r in threads}) == 4
    assert all(r["status"] != "invalid_initial_state" and r["final_psi_deg"] == r["final_psi_deg"] for r in threads)


@pytest.mark.parametrize("vehicles", ["point", "rigid"])
def test_the_model_file_opens_at_the_runs_initial_state(tmp_path, vehicles):
    """model.xml carries a keyframe of the run's first sample: MuJoCo's own reset puts the bodies there."""
    from slungload_codegen.cli import main

    out = tmp_path / vehicles
    argv = ["simulate", "--plant", "mujoco", "--vehicles", vehicles, "--control-rate", "100", "--t-final", "0.02",
            "--no-figures", "--out", str(out)]
    assert main(argv) == 0
    model = mujoco.MjModel.from_xml_path(str(out / "model.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    mujoco.mj_forward(model, data)
    z0 = np.load(out / "trajectory.npz")["z"][0]
    for body, block in (("load", Z.p), ("vehicle1", Z.p1), ("vehicle2", Z.p2)):
        assert np.abs(data.xpos[model.body(body).id] - z0[block]).max() < 1e-12, body
    assert np.abs(data.ten_length - [P.l1, P.l2]).max() < 1e-9
    if vehicles == "rigid":  # the body z axes along the thrust directions r_i (e3 at the paper's start)
        zbar0 = np.load(out / "trajectory.npz")["zbar"][0]
        assert np.abs(data.xmat[model.body("vehicle1").id].reshape(3, 3)[:, 2] - zbar0[18:21]).max() < 1e-12


def test_a_1_ms_engine_step_stays_within_a_millimetre_of_the_default(attitude):
    """The Monte Carlo's engine step (studies/monte_carlo.py): rigid vehicles with motors, 2 s of
    the paper run, 1 ms against the default 0.1 ms (measured over 10 s: 0.58 mm, 1 mN)."""
    runs = [slc.simulate(attitude, slc.paper_initial_state(P, attitude=True), t_final=2.0, control_rate=RATE,
                         plant=slc.MujocoPlant(vehicles="rigid", timestep=h)) for h in (1e-3, 1e-4)]
    assert runs[0].substeps == 10 and runs[1].substeps == 100
    gap = np.abs(runs[0].z - runs[1].z).max()
    assert 1e-7 < gap < 1e-3 and np.abs(runs[0].tensions - runs[1].tensions).max() < 5e-3
