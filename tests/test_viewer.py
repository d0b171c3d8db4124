"""viewer.html: a self-contained page that plays a run; checked in a real (headless) browser."""

from __future__ import annotations

import re
import shutil

import numpy as np
import progress
import pytest

import slungload_codegen as slc
from slungload_codegen.outputs.palette import TENSION_STOPS, rgb, tension_rgb
from slungload_codegen.outputs.scene import ROTOR, body_axes, rotor_centres
from slungload_codegen.outputs.viewer import COLORS, WIDTH, _frames, _scene, project_to_canvas, viewer_html

CTRL = slc.PaperController()
RES = slc.simulate(CTRL, slc.paper_initial_state(), t_final=10.0)


def test_the_page_is_self_contained_and_carries_the_run():
    html = viewer_html(RES, CTRL.trajectory)
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|https?://", html)  # nothing fetched
    data = _frames(RES, CTRL.trajectory)
    assert len(data["t"]) == 1001 and data["status"] == str(RES.status) and len(data["desired"]) == 400
    att = slc.simulate(slc.AttitudeController(), slc.paper_initial_state(attitude=True), t_final=1.0)
    assert "r1" in _frames(att, None)  # the thrust directions of an attitude run are drawn


def test_a_result_folder_has_its_viewer(tmp_path):
    out = tmp_path / "run"
    from slungload_codegen.cli import main

    assert main(["simulate", "--t-final", "1", "--no-figures", "--out", str(out)]) == 0
    html = (out / "viewer.html").read_text()
    assert '"t":[0.0,0.01,' in html and "<title>slungload: paper</title>" in html


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1200,700", "--virtual-time-budget=3000", "--hide-scrollbars"]


def _browser(tmp_path, url, *args):
    profile = tmp_path / "profile"
    out = progress.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args, url])
    return out


def _page(tmp_path, res, trajectory):
    """``viewer.html`` of ``res`` written into ``tmp_path`` (the browser tests need Chromium)."""
    if CHROMIUM is None:
        pytest.fail("this test needs Chromium: `make test-all` installs Debian's chromium first (make browser)")
    page = tmp_path / "viewer.html"
    page.write_text(viewer_html(res, trajectory))
    return page


def _screenshot(tmp_path, page, query, name):
    """The page at ``?query`` as an RGB array in [0, 1] (H, W, 3)."""
    from matplotlib.image import imread

    shot = tmp_path / f"{name}.png"
    _browser(tmp_path, f"file://{page}?{query}", f"--screenshot={shot}")
    return imread(shot)[..., :3]


@pytest.mark.slow  # a real browser (make test-all installs Debian's chromium and runs it)
def test_the_viewer_renders_the_vehicles_where_the_data_says(tmp_path):
    page = _page(tmp_path, RES, CTRL.trajectory)
    data = _frames(RES, CTRL.trajectory)
    centre, radius = _scene(data)
    for t in (2.5, 7.0):
        dom = _browser(tmp_path, f"file://{page}?t={t}", "--dump-dom")
        shown = re.search(r'id="status">([^<]*)<', dom.stdout).group(1)
        assert shown == f"ok: 1001 frames, {RES.status}", shown  # the script ran to its end, no error
        img = _screenshot(tmp_path, page, f"t={t}", f"shot-{t}")[:600, :WIDTH].copy()  # the 3-D view
        assert img.std() > 0.01  # not blank
        img[:140, 595:] = 1.0  # the legend's swatches have the bodies' colours too
        k = int(round(t / 0.01))
        for body, key in (("vehicle1", "p1"), ("vehicle2", "p2")):
            want = project_to_canvas(np.array(data[key][k]), centre, radius)
            rgb = np.array([int(COLORS[body][i:i + 2], 16) for i in (1, 3, 5)]) / 255
            ys, xs = np.nonzero(np.abs(img - rgb).max(axis=2) < 0.1)
            assert len(xs) > 20, f"no {body} drawn at t = {t}"
            assert np.hypot(xs.mean() - want[0], ys.mean() - want[1]) < 4, (body, t, xs.mean(), ys.mean(), want)


def _pixels_of(img, color, tol=0.1):
    """(xs, ys) of the pixels within ``tol`` of ``color`` ("#rrggbb") in every channel."""
    ys, xs = np.nonzero(np.abs(img - rgb(color) / 255).max(axis=2) < tol)
    return xs, ys


@pytest.mark.slow  # a real browser
def test_the_viewer_draws_bodies_a_legend_and_a_tension_colour_bar(tmp_path):
    """The quadrotors' rotor discs where the scene puts them, the legend's entries and colours, the
    colour bar equal to the palette's map, and each cable in the colour of its tension."""
    page = _page(tmp_path, RES, CTRL.trajectory)
    data = _frames(RES, CTRL.trajectory)
    centre, radius = _scene(data)
    t, k = 2.5, 250
    dom = _browser(tmp_path, f"file://{page}?t={t}", "--dump-dom").stdout
    for label in ("vehicle 1", "vehicle 2", "load", "desired p*", "slack cable", "cable tension [N]"):
        assert label in dom, label
    for key in ("vehicle1", "vehicle2"):  # the legend's swatches are the bodies' colours
        r, g, b = rgb(COLORS[key])
        assert re.search(rf'id="lg-{key}" style="background: rgb\({r}, {g}, {b}\);', dom), key
    img = _screenshot(tmp_path, page, f"t={t}", "shot")
    # the rotor discs: tinted with the vehicle's colour half a rotor radius off each rotor's centre
    for key, pos in (("vehicle1", "p1"), ("vehicle2", "p2")):
        p = np.array(data[pos][k])[None]
        bx, by = np.array(data["x" + key[-1]][k])[None], np.array(data["y" + key[-1]][k])[None]
        assert np.allclose(body_axes(np.cross(bx, by))[0], bx, atol=1e-3)  # the frame the page was given
        for hub in rotor_centres(p, bx, by)[0]:
            u, v = np.rint(project_to_canvas(hub + 0.5 * ROTOR * by[0], centre, radius)).astype(int)
            patch = img[v - 1:v + 2, u - 1:u + 2].reshape(-1, 3).mean(axis=0)
            tint = rgb(COLORS[key]) / 255
            assert np.dot(patch - 1.0, tint - 1.0) > 0.02, (key, hub, patch)  # off white, towards the colour
    # the colour bar: find its ends (viridis' first and last stops) in the legend, compare along it
    legend = img[:150, 600:800]
    xs0, ys0 = _pixels_of(legend, TENSION_STOPS[0], 0.04)
    xs1, ys1 = _pixels_of(legend, TENSION_STOPS[-1], 0.04)
    assert len(xs0) and len(xs1), "no colour bar in the legend"
    y, a, b = int(np.median(ys0)), xs0.min(), xs1.max()
    assert b - a > 100
    bar = legend[y, a:b + 1]
    want = tension_rgb(np.linspace(0, 1, len(bar))) / 255
    assert np.abs(bar - want).max() < 0.05
    # each cable in its tension's colour, at its middle
    T = np.array(data["T"][k])
    for i, pos in enumerate(("p1", "p2")):
        mid = (np.array(data["p"][k]) + np.array(data[pos][k])) / 2
        u, v = np.rint(project_to_canvas(mid, centre, radius)).astype(int)
        patch = img[v - 1:v + 2, u - 1:u + 2].reshape(-1, 3)
        want = tension_rgb(T[i] / data["tmax"]) / 255
        assert np.abs(patch - want).max(axis=1).min() < 0.08, (i, patch, want)


@pytest.mark.slow  # a real browser
def test_the_time_bar_marks_the_slack_episodes_and_the_follow_camera_centres_the_load(tmp_path):
    ctrl = slc.PaperController(off_manifold="project")
    res = slc.simulate(ctrl, slc.paper_initial_state(), t_final=6.0, control_rate=100,
                       plant=slc.Plant(force=slc.gust((0, 0, 6.0), 4.0, 0.3), cables="hybrid"))
    img = _screenshot(tmp_path, _page(tmp_path, res, ctrl.trajectory), "t=4.6&follow=1", "follow")
    xs, ys = _pixels_of(img[260:340, 360:440], COLORS["load"], 0.1)  # the load's dot, at the view's centre
    assert len(xs) > 20 and np.hypot(xs.mean() + 360 - 400, ys.mean() + 260 - 300) < 3
    bottom = img[600:, :WIDTH]  # the time bar: cable 2's first slack episode, 4.0 s to its first snap
    first = next(s for s in res.slack if s.cable == 2)
    xs, ys = _pixels_of(bottom, COLORS["vehicle2"], 0.05)
    x_of = lambda t: 4 + (WIDTH - 8) * t / res.t[-1]  # noqa: E731
    row = xs[(xs > x_of(first.start) + 2) & (xs < x_of(first.end) - 2)]
    assert len(row) > 0.8 * (x_of(first.end) - x_of(first.start) - 4)


@pytest.mark.slow  # a real browser
def test_the_time_bar_marks_where_the_run_stopped(tmp_path):
    res = slc.simulate(CTRL, slc.paper_initial_state(), t_final=10.0, control_rate=100,
                       plant=slc.Plant(force=slc.gust((0, 0, 6.0), 4.0, 0.3)))  # taut cables: slack_cable at 4 s
    assert res.status.code.value == "slack_cable"
    img = _screenshot(tmp_path, _page(tmp_path, res, CTRL.trajectory), "t=1.0", "stop")
    xs, _ = _pixels_of(img[600:, :WIDTH], COLORS["stop"], 0.05)
    want = 4 + (WIDTH - 8) * res.status.time / res.t[-1]  # the bar spans the samples kept
    assert len(xs) > 10 and abs(np.median(xs) - want) < 2.5


def test_the_drawn_bodies_axes_are_the_shortest_rotation_scipy_gives():
    """outputs/scene.py's body_axes (Rodrigues by hand) against SciPy's rotation about e3 × d by
    arccos(e3·d): the drawn body frame is that rotation's first two columns, a right-handed frame."""
    from scipy.spatial.transform import Rotation

    from slungload_codegen.outputs.scene import body_axes

    rng = np.random.default_rng(4)
    d = rng.normal(size=(200, 3))
    d[:, 2] = np.abs(d[:, 2]) * rng.choice([1, -1], 200)  # both hemispheres
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    b1, b2 = body_axes(d)
    e3 = np.array([0.0, 0.0, 1.0])
    for i in range(len(d)):
        axis = np.cross(e3, d[i])
        R = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.arccos(np.clip(d[i] @ e3, -1, 1))).as_matrix()
        assert np.allclose(R[:, 2], d[i], atol=1e-12)
        assert np.allclose(b1[i], R[:, 0], atol=1e-9) and np.allclose(b2[i], R[:, 1], atol=1e-9)
    assert np.allclose(np.cross(b1, b2), d, atol=1e-9)  # right-handed, with d the body's z axis
    x_axes, y_axes = body_axes(np.array([[0, 0, 1.0], [0, 0, -1.0]]))  # the poles: identity and half a turn
    assert np.allclose(np.cross(x_axes, y_axes), [[0, 0, 1], [0, 0, -1]])
    # at d = -e3 every half turn about a horizontal axis is shortest; the docstring's is about x
    for pole, R in ((0, np.eye(3)), (1, Rotation.from_rotvec([np.pi, 0.0, 0.0]).as_matrix())):
        assert np.allclose(x_axes[pole], R[:, 0], atol=1e-12) and np.allclose(y_axes[pole], R[:, 1], atol=1e-12)


def test_the_viewer_keeps_at_most_its_documented_frames_and_the_last_sample():
    """viewer.py's MAX_FRAMES = 2000: a 5001-sample run is thinned to every third sample plus the last."""
    import json
    import re

    res = slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=50.0, dt=0.01)
    assert len(res.t) == 5001
    page = viewer_html(res, slc.trajectories.paper())
    data = json.loads(re.search(r"const D = (.*?);\n", page).group(1))
    assert len(data["t"]) == 1668 and len(data["t"]) <= 2001  # ceil(5001 / 2000) = 3: 0, 3, ..., 4998, then 5000
    assert data["t"][-1] == 50.0 and data["t"][1] == 0.03
