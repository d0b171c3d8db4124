"""viewer.html: a self-contained page that plays a run; checked in a real (headless) browser."""

from __future__ import annotations

import re
import shutil

import numpy as np
import progress
import pytest

import slungload_codegen as slc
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


@pytest.mark.slow  # a real browser (make test-all installs Debian's chromium and runs it)
def test_the_viewer_renders_the_vehicles_where_the_data_says(tmp_path):
    from matplotlib.image import imread

    if CHROMIUM is None:
        pytest.fail("this test needs Chromium: `make test-all` installs Debian's chromium first (make browser)")
    page = tmp_path / "viewer.html"
    page.write_text(viewer_html(RES, CTRL.trajectory))
    data = _frames(RES, CTRL.trajectory)
    centre, radius = _scene(data)
    for t in (2.5, 7.0):
        dom = _browser(tmp_path, f"file://{page}?t={t}", "--dump-dom")
        shown = re.search(r'id="status">([^<]*)<', dom.stdout).group(1)
        assert shown == f"ok: 1001 frames, {RES.status}", shown  # the script ran to its end, no error
        shot = tmp_path / f"shot-{t}.png"
        _browser(tmp_path, f"file://{page}?t={t}", f"--screenshot={shot}")
        img = imread(shot)[:, :WIDTH, :3]
        assert img.std() > 0.01  # not blank
        k = int(round(t / 0.01))
        for body, key in (("vehicle1", "p1"), ("vehicle2", "p2")):
            want = project_to_canvas(np.array(data[key][k]), centre, radius)
            rgb = np.array([int(COLORS[body][i:i + 2], 16) for i in (1, 3, 5)]) / 255
            ys, xs = np.nonzero(np.abs(img - rgb).max(axis=2) < 0.1)
            assert len(xs) > 20, f"no {body} drawn at t = {t}"
            assert np.hypot(xs.mean() - want[0], ys.mean() - want[1]) < 4, (body, t, xs.mean(), ys.mean(), want)
