"""``viewer.html``: one self-contained HTML file that plays a run in 3-D (no network, no library).

The page draws the vehicles as quadrotors (two arms and four rotor discs, oriented by the run's
thrust directions: :mod:`.scene`), the load, the cables coloured by tension (a slack one dashed
grey), the desired trajectory, the load's path and (attitude runs) the thrust directions, over a
ground grid with metre ticks and labelled axes; a legend names every colour and carries the tension
colour bar in newtons, and a time bar marks the slack episodes and where the run stopped.  It
orbits (drag), zooms (wheel), follows the load (a checkbox), plays and pauses, has a time slider and
a speed control, and three side panels — θ, ψ and the tensions against time — with a cursor that
follows the 3-D view.  The colours are the figures' (:mod:`.palette`).  Everything it needs is in the
file: the samples as JSON and a small canvas renderer (``viewer_page.html`` beside this module: a
perspective camera on the 2-D canvas API), so it opens from a disk, an e-mail or a CI artifact.

``viewer.html?t=2.5`` opens it paused at t = 2.5 s (the browser test uses that; ``&follow=1`` follows
the load).
"""

from __future__ import annotations

import html
import re
from functools import cache
from importlib.resources import files
from pathlib import Path

import numpy as np

from .. import strict_json
from ..layout import X, Z
from .palette import COLORS, TENSION_STOPS
from .scene import (
    ARM,
    CAMERA,
    HEIGHT,
    HUB,
    ROTOR,
    WIDTH,
    body_axes,
    grid,
    project_to_canvas,
    scene_box,
    thrust_directions,
)

__all__ = ["write_viewer", "viewer_html", "script_json", "Viewer", "COLORS", "CAMERA", "project_to_canvas"]

MAX_FRAMES = 2000
FOLLOW_RADIUS = 0.8  # [m] the scene radius the follow camera frames around the load


def _frames(res, trajectory):
    n = len(res.t)
    step = max(1, int(np.ceil(n / MAX_FRAMES)))
    idx = np.arange(0, n, step)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    z = res.z[idx]
    zbar = getattr(res, "zbar", None)
    d1, d2 = thrust_directions(z, res.u[idx], None if zbar is None else zbar[idx])
    (x1, y1), (x2, y2) = body_axes(d1), body_axes(d2)
    T = res.tensions[idx]
    finite = T[np.isfinite(T)]
    data = {
        "t": res.t[idx].round(6).tolist(),
        "p": z[:, Z.p].round(5).tolist(), "p1": z[:, Z.p1].round(5).tolist(), "p2": z[:, Z.p2].round(5).tolist(),
        "x1": x1.round(4).tolist(), "y1": y1.round(4).tolist(), "x2": x2.round(4).tolist(), "y2": y2.round(4).tolist(),
        "T": T.round(5).tolist(), "tmax": round(max(float(finite.max()) if finite.size else 0.0, 1e-9), 5),
        "theta": np.degrees(res.x[idx, X.theta]).round(5).tolist(),
        "psi": np.degrees(res.x[idx, X.psi]).round(5).tolist(),
        "status": str(res.status),
        "stop": {"ok": bool(res.status.ok), "t": float(res.status.time), "code": res.status.code.value},
        "slack": [[s.cable, s.start, s.end] for s in (res.slack or ())],
    }
    if trajectory is not None and n:
        tt = np.linspace(res.t[0], res.t[-1], 400)
        data["desired"] = trajectory.position(tt).round(5).tolist()
    if zbar is not None:  # attitude runs: the thrust directions r_i, drawn as arrows
        data["r1"] = zbar[idx, Z.size:Z.size + 3].round(5).tolist()
        data["r2"] = zbar[idx, Z.size + 3:Z.size + 6].round(5).tolist()
    return data


def _points(data):
    return np.concatenate([np.asarray(data[k], dtype=float).reshape(-1, 3) for k in ("p", "p1", "p2", "desired")
                           if k in data])


def _scene(data):
    """Centre and radius of everything drawn (the camera frames them)."""
    return scene_box(_points(data))


def script_json(value) -> str:
    """``value`` as JSON that is safe inside an HTML ``<script>`` element: ``<``, ``>`` and ``&`` are
    written as ``\\u003c``-style escapes (no ``</script>`` or ``<!--`` can close the element) and so are
    U+2028 and U+2029 (line terminators in older JavaScript).  JSON.parse and a JS literal read it as
    the same value."""
    text = strict_json.dumps(value, separators=(",", ":"), ensure_ascii=False)
    for char, escape in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"), ("\u2028", "\\u2028"),
                         ("\u2029", "\\u2029")):
        text = text.replace(char, escape)
    return text


_SLOT = re.compile(r"__(TITLE|DATA|CONFIG)__")


@cache
def _page() -> str:
    return files("slungload_codegen.outputs").joinpath("viewer_page.html").read_text(encoding="utf-8")


def viewer_html(res, trajectory=None, title: str = "slungload run") -> str:
    """The viewer page of ``res`` (a SimulationResult) as a string.

    The template is filled in one pass, each slot escaped for its context: the title as HTML text,
    the samples and the settings as JSON inside the page's script (:func:`script_json`), so no text
    of a run (a stop message, a scenario name) can add markup or fill another slot."""
    data = _frames(res, trajectory)
    centre, radius = _scene(data)
    config = {"camera": CAMERA, "centre": np.asarray(centre).round(6).tolist(), "radius": round(radius, 6),
              "follow_radius": FOLLOW_RADIUS, "colors": COLORS, "tension_stops": list(TENSION_STOPS),
              "width": WIDTH, "height": HEIGHT, "arm": ARM, "rotor": ROTOR, "hub": HUB,
              "grid": grid(_points(data), centre, radius)}
    values = {"TITLE": html.escape(str(title)), "DATA": script_json(data), "CONFIG": script_json(config)}
    return _SLOT.sub(lambda m: values[m.group(1)], _page())


def write_viewer(res, path, trajectory=None, title: str = "slungload run") -> Path:
    """Write ``viewer.html`` for ``res`` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(viewer_html(res, trajectory, title), encoding="utf-8")
    return path


class Viewer:
    """The viewer of a run, shown inline by Jupyter (``_repr_html_``: the page in an ``<iframe>``),
    or written with :meth:`save`.  Made by ``res.show()``."""

    def __init__(self, page: str, width: int = 1200, height: int = 660):
        self.page, self.width, self.height = page, width, height

    def _repr_html_(self) -> str:
        return (f'<iframe srcdoc="{html.escape(self.page, quote=True)}" width="{self.width}" '
                f'height="{self.height}" style="border: 0" sandbox="allow-scripts"></iframe>')

    def save(self, path) -> Path:
        """Write the page to ``path`` (a self-contained ``viewer.html``); returns the path."""
        path = Path(path)
        path.write_text(self.page, encoding="utf-8")
        return path
