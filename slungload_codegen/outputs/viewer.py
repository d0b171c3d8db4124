"""``viewer.html``: one self-contained HTML file that plays a run in 3-D (no network, no library).

The page draws the load, the two vehicles, the cables coloured by tension, the desired trajectory,
the load's trail and (attitude runs) the thrust directions, with a time stamp; it orbits (drag),
zooms (wheel), plays and pauses, has a time slider and a speed control, and three side panels —
θ, ψ and the tensions against time — with a cursor that follows the 3-D view.  Everything it needs
is in the file: the samples as JSON and a small canvas renderer written here (a perspective camera
on the 2-D canvas API), so it opens from a disk, an e-mail or a CI artifact.

``viewer.html?t=2.5`` opens it paused at t = 2.5 s (the browser test uses that).  The colours of the
bodies are fixed (:data:`COLORS`) so that a screenshot can be checked against the data.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np

from ..layout import X, Z

__all__ = ["write_viewer", "viewer_html", "script_json", "COLORS", "CAMERA", "project_to_canvas"]

COLORS = {"load": "#000000", "vehicle1": "#ff0000", "vehicle2": "#0000ff"}
# the default camera: azimuth and elevation [deg] about the scene's centre, distance in scene radii,
# vertical field of view [deg]; the canvas is WIDTH x HEIGHT pixels at the page's top-left corner
CAMERA = {"azimuth": -60.0, "elevation": 25.0, "distance": 2.3, "fov": 45.0}
WIDTH, HEIGHT = 800, 600
MAX_FRAMES = 2000


def _frames(res, trajectory):
    n = len(res.t)
    step = max(1, int(np.ceil(n / MAX_FRAMES)))
    idx = np.arange(0, n, step)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    z = res.z[idx]
    data = {
        "t": res.t[idx].round(6).tolist(),
        "p": z[:, Z.p].round(5).tolist(), "p1": z[:, Z.p1].round(5).tolist(), "p2": z[:, Z.p2].round(5).tolist(),
        "T": res.tensions[idx].round(5).tolist(),
        "theta": np.degrees(res.x[idx, X.theta]).round(5).tolist(),
        "psi": np.degrees(res.x[idx, X.psi]).round(5).tolist(),
        "status": str(res.status),
    }
    if trajectory is not None and n:
        tt = np.linspace(res.t[0], res.t[-1], 400)
        data["desired"] = trajectory.position(tt).round(5).tolist()
    zbar = getattr(res, "zbar", None)
    if zbar is not None:  # attitude runs: the thrust directions r_i, drawn as arrows
        data["r1"] = zbar[idx, Z.size:Z.size + 3].round(5).tolist()
        data["r2"] = zbar[idx, Z.size + 3:Z.size + 6].round(5).tolist()
    return data


def _scene(data):
    """Centre and radius of everything drawn (the camera frames them); a run with no samples frames
    the origin."""
    pts = np.concatenate([np.asarray(data[k], dtype=float).reshape(-1, 3)
                          for k in ("p", "p1", "p2", "desired") if k in data])
    if not len(pts):
        return np.zeros(3), 0.5
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.5)
    return centre, radius


def project_to_canvas(points, centre, radius, camera=CAMERA, width=WIDTH, height=HEIGHT):
    """Pixel coordinates of 3-D points under the viewer's default camera (the same formulas as its JS)."""
    az, el = np.radians(camera["azimuth"]), np.radians(camera["elevation"])
    eye_dir = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    forward = -eye_dir
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    eye = np.asarray(centre) + camera["distance"] * radius * eye_dir
    d = np.asarray(points, dtype=float) - eye
    xc, yc, zc = d @ right, d @ up, d @ forward
    f = (height / 2) / np.tan(np.radians(camera["fov"]) / 2)
    return np.stack([width / 2 + f * xc / zc, height / 2 - f * yc / zc], axis=-1)


def script_json(value) -> str:
    """``value`` as JSON that is safe inside an HTML ``<script>`` element: ``<``, ``>`` and ``&`` are
    written as ``\\u003c``-style escapes (no ``</script>`` or ``<!--`` can close the element) and so are
    U+2028 and U+2029 (line terminators in older JavaScript).  JSON.parse and a JS literal read it as
    the same value."""
    text = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
    for char, escape in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"), ("\u2028", "\\u2028"),
                         ("\u2029", "\\u2029")):
        text = text.replace(char, escape)
    return text


_SLOT = re.compile(r"__(TITLE|DATA|CONFIG)__")


def viewer_html(res, trajectory=None, title: str = "slungload run") -> str:
    """The viewer page of ``res`` (a SimulationResult) as a string.

    The template is filled in one pass, each slot escaped for its context: the title as HTML text,
    the samples and the settings as JSON inside the page's script (:func:`script_json`), so no text
    of a run (a stop message, a scenario name) can add markup or fill another slot."""
    data = _frames(res, trajectory)
    centre, radius = _scene(data)
    config = {"camera": CAMERA, "centre": np.asarray(centre).round(6).tolist(), "radius": round(radius, 6),
              "colors": COLORS, "width": WIDTH, "height": HEIGHT}
    values = {"TITLE": html.escape(str(title)), "DATA": script_json(data), "CONFIG": script_json(config)}
    return _SLOT.sub(lambda m: values[m.group(1)], _PAGE)


def write_viewer(res, path, trajectory=None, title: str = "slungload run") -> Path:
    """Write ``viewer.html`` for ``res`` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(viewer_html(res, trajectory, title), encoding="utf-8")
    return path


_PAGE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<style>
 body { margin: 0; font: 13px sans-serif; background: #fff; }
 #view { position: absolute; left: 0; top: 0; }
 #side { position: absolute; left: 810px; top: 0; width: 380px; }
 #bar { position: absolute; left: 0; top: 606px; width: 800px; }
 #bar input[type=range] { width: 520px; vertical-align: middle; }
 canvas.panel { display: block; margin-bottom: 4px; border: 1px solid #ddd; }
 #status { font-size: 11px; color: #555; white-space: pre-wrap; }
</style></head>
<body>
<canvas id="view" width="800" height="600"></canvas>
<div id="side">
 <canvas class="panel" id="theta" width="380" height="150"></canvas>
 <canvas class="panel" id="psi" width="380" height="150"></canvas>
 <canvas class="panel" id="tension" width="380" height="150"></canvas>
 <div id="status">loading</div>
</div>
<div id="bar">
 <button id="play">play</button>
 <input id="slider" type="range" min="0" value="0" step="1">
 <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option></select>x
 <span id="clock"></span>
</div>
<script>
"use strict";
const D = __DATA__;
const C = __CONFIG__;
const status = document.getElementById("status");
window.onerror = (msg) => { status.textContent = "error: " + msg; };
const view = document.getElementById("view"), g = view.getContext("2d");
const slider = document.getElementById("slider"), clock = document.getElementById("clock");
const n = D.t.length;
slider.max = Math.max(0, n - 1);
let cam = Object.assign({}, C.camera), frame = 0, playing = false, last = null, simTime = D.t[0] || 0;

function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
function unit(a) { const l = Math.hypot(a[0], a[1], a[2]); return [a[0] / l, a[1] / l, a[2] / l]; }

function camera() {  // the same formulas as slungload_codegen.outputs.viewer.project_to_canvas
  const az = cam.azimuth * Math.PI / 180, el = cam.elevation * Math.PI / 180;
  const dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
  const forward = [-dir[0], -dir[1], -dir[2]];
  const right = unit(cross(forward, [0, 0, 1]));
  const up = cross(right, forward);
  const r = cam.distance * C.radius;
  const eye = [C.centre[0] + r * dir[0], C.centre[1] + r * dir[1], C.centre[2] + r * dir[2]];
  const f = (C.height / 2) / Math.tan(cam.fov * Math.PI / 360);
  return (p) => { const d = sub(p, eye); const zc = dot(d, forward);
                  return [C.width / 2 + f * dot(d, right) / zc, C.height / 2 - f * dot(d, up) / zc]; };
}

function line(P, a, b, color, width, dash) {
  const u = P(a), v = P(b);
  g.strokeStyle = color; g.lineWidth = width; g.setLineDash(dash || []);
  g.beginPath(); g.moveTo(u[0], u[1]); g.lineTo(v[0], v[1]); g.stroke(); g.setLineDash([]);
}
function path(P, pts, color, width, dash) {
  if (pts.length < 2) return;
  g.strokeStyle = color; g.lineWidth = width; g.setLineDash(dash || []);
  g.beginPath(); pts.forEach((p, i) => { const u = P(p); if (i) g.lineTo(u[0], u[1]); else g.moveTo(u[0], u[1]); });
  g.stroke(); g.setLineDash([]);
}
function dotAt(P, p, color, radius) {
  const u = P(p); g.fillStyle = color; g.beginPath(); g.arc(u[0], u[1], radius, 0, 2 * Math.PI); g.fill();
}
const Tmax = Math.max(1e-9, ...D.T.map((r) => Math.max(r[0], r[1])));
function tensionColor(T) {
  if (!(T > 0)) return "#999999";  // slack: grey, dashed
  const s = Math.min(1, T / Tmax);
  // from teal (slack-ish) to purple (the largest tension); never the vehicles' pure red and blue
  return "rgb(" + Math.round(40 + 170 * s) + "," + Math.round(40 + 120 * (1 - s)) + "," + Math.round(90 + 110 * (1 - s)) + ")";
}

function draw() {
  const P = camera();
  g.clearRect(0, 0, C.width, C.height);
  // ground grid at the lowest point drawn
  const z0 = Math.min(...D.p.map((p) => p[2])) - 0.2, R = C.radius * 1.4, cx = C.centre[0], cy = C.centre[1];
  for (let i = -4; i <= 4; i++) {
    const s = R * i / 4;
    line(P, [cx - R, cy + s, z0], [cx + R, cy + s, z0], "#eeeeee", 1);
    line(P, [cx + s, cy - R, z0], [cx + s, cy + R, z0], "#eeeeee", 1);
  }
  if (D.desired) path(P, D.desired, "#888888", 1, [5, 4]);
  path(P, D.p.slice(0, frame + 1), "#55aa55", 1.5);
  const p = D.p[frame], p1 = D.p1[frame], p2 = D.p2[frame], T = D.T[frame];
  line(P, p, p1, tensionColor(T[0]), 2, T[0] > 0 ? [] : [4, 3]);
  line(P, p, p2, tensionColor(T[1]), 2, T[1] > 0 ? [] : [4, 3]);
  if (D.r1) {
    const a = 0.25 * C.radius;
    line(P, p1, [p1[0] + a * D.r1[frame][0], p1[1] + a * D.r1[frame][1], p1[2] + a * D.r1[frame][2]], "#ff9900", 2);
    line(P, p2, [p2[0] + a * D.r2[frame][0], p2[1] + a * D.r2[frame][1], p2[2] + a * D.r2[frame][2]], "#ff9900", 2);
  }
  dotAt(P, p1, C.colors.vehicle1, 7);
  dotAt(P, p2, C.colors.vehicle2, 7);
  dotAt(P, p, C.colors.load, 6);
  g.fillStyle = "#000"; g.font = "14px sans-serif";
  g.fillText("t = " + D.t[frame].toFixed(2) + " s", 10, 20);
  clock.textContent = "t = " + D.t[frame].toFixed(2) + " s / " + D.t[n - 1].toFixed(2) + " s";
  slider.value = frame;
  panels();
}

function panel(id, series, labels, unit) {
  const c = document.getElementById(id), q = c.getContext("2d"), w = c.width, h = c.height, m = 28;
  q.clearRect(0, 0, w, h);
  let lo = Infinity, hi = -Infinity;
  series.forEach((s) => s.forEach((v) => { lo = Math.min(lo, v); hi = Math.max(hi, v); }));
  if (hi - lo < 1e-9) { hi += 1; lo -= 1; }
  const t0 = D.t[0], t1 = D.t[n - 1] > t0 ? D.t[n - 1] : t0 + 1;
  const X = (t) => m + (w - m - 6) * (t - t0) / (t1 - t0), Y = (v) => h - 16 - (h - 28) * (v - lo) / (hi - lo);
  const colors = ["#d62728", "#1f77b4"];
  series.forEach((s, k) => { q.strokeStyle = colors[k]; q.beginPath();
    s.forEach((v, i) => { if (i) q.lineTo(X(D.t[i]), Y(v)); else q.moveTo(X(D.t[i]), Y(v)); }); q.stroke(); });
  q.strokeStyle = "#000"; q.beginPath(); q.moveTo(X(D.t[frame]), 8); q.lineTo(X(D.t[frame]), h - 16); q.stroke();
  q.fillStyle = "#000"; q.font = "11px sans-serif";
  q.fillText(labels.join(", ") + " [" + unit + "]", m, 11);
  q.fillText(hi.toPrecision(3), 0, 20); q.fillText(lo.toPrecision(3), 0, h - 18);
}
function panels() {
  panel("theta", [D.theta], ["theta"], "deg");
  panel("psi", [D.psi], ["psi"], "deg");
  panel("tension", [D.T.map((r) => r[0]), D.T.map((r) => r[1])], ["T1", "T2"], "N");
}

function tick(now) {
  if (!playing) { last = null; return; }
  if (last !== null) simTime += (now - last) / 1000 * parseFloat(document.getElementById("speed").value);
  last = now;
  if (simTime >= D.t[n - 1]) { simTime = D.t[n - 1]; playing = false; document.getElementById("play").textContent = "play"; }
  while (frame < n - 1 && D.t[frame + 1] <= simTime) frame++;
  draw();
  if (playing) requestAnimationFrame(tick);
}
document.getElementById("play").onclick = () => {
  playing = !playing; document.getElementById("play").textContent = playing ? "pause" : "play";
  if (playing) { if (frame >= n - 1) { frame = 0; simTime = D.t[0]; } requestAnimationFrame(tick); }
};
slider.oninput = () => { frame = parseInt(slider.value, 10); simTime = D.t[frame]; draw(); };
let drag = null;
view.onmousedown = (e) => { drag = [e.clientX, e.clientY]; };
window.onmouseup = () => { drag = null; };
window.onmousemove = (e) => { if (!drag) return;
  cam.azimuth -= (e.clientX - drag[0]) * 0.4; cam.elevation = Math.max(-85, Math.min(85, cam.elevation + (e.clientY - drag[1]) * 0.4));
  drag = [e.clientX, e.clientY]; draw(); };
view.onwheel = (e) => { e.preventDefault(); cam.distance = Math.max(0.5, cam.distance * (e.deltaY > 0 ? 1.1 : 1 / 1.1)); draw(); };

const asked = new URLSearchParams(location.search).get("t");
if (asked !== null && n) { const t = parseFloat(asked); while (frame < n - 1 && D.t[frame + 1] <= t + 1e-9) frame++; simTime = D.t[frame]; }
if (n) draw();
status.textContent = (n ? "ok: " + n + " frames, " : "no samples to play: ") + D.status;
</script>
</body></html>
"""
