"""A MuJoCo result's frames through MuJoCo's own offscreen renderer (``slungload animate --renderer mujoco``).

The result folder's ``model.xml`` (written by ``slungload simulate --plant mujoco``) is loaded, each
frame's sample put into the engine's coordinates (:func:`~slungload_codegen.sim.mujoco.generalized`),
and rendered from the viewer's default camera into an offscreen buffer (``mjr_render``).  That needs
an OpenGL backend without a screen: EGL (``MUJOCO_GL=egl``, the default here) or OSMesa
(``MUJOCO_GL=osmesa``), whichever MuJoCo's own backend choice was; where neither works the error says
what to install.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import SlungloadError
from ..layout import Z
from ..sim.mujoco import generalized, mujoco_module
from .scene import CAMERA, scene_box

__all__ = ["mujoco_renderer"]


def _gl_context(width: int, height: int):
    """An offscreen OpenGL context of the backend ``MUJOCO_GL`` names (``egl`` by default, or ``osmesa``),
    made current."""
    backend = os.environ.get("MUJOCO_GL", "egl").lower().strip() or "egl"
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        raise SlungloadError(f"MUJOCO_GL={backend!r}: the offscreen renderer runs without a screen, on 'egl' or "
                             "'osmesa'")
    context = GLContext(width, height)
    context.make_current()
    return context


def mujoco_renderer(result_dir: Path, data: dict, size=(640, 480)):
    """A function frame index -> RGB array (H, W, 3) of the run in ``result_dir`` rendered by MuJoCo."""
    xml = Path(result_dir) / "model.xml"
    if not xml.is_file():
        raise SlungloadError(f"{result_dir} holds no model.xml: --renderer mujoco renders a MuJoCo result "
                             "(slungload simulate --plant mujoco)")
    mj = mujoco_module()
    model = mj.MjModel.from_xml_path(str(xml))
    rigid = model.nq == 3 + 7 + 7  # a free joint per vehicle; point masses have three slides per body
    states = data.get("zbar") if rigid else data["z"]
    if states is None:
        raise SlungloadError(f"{result_dir}/trajectory.npz has no zbar: its model.xml has rigid vehicles")
    width, height = size
    try:
        context = _gl_context(width, height)
        con = mj.MjrContext(model, mj.mjtFontScale.mjFONTSCALE_150)
    except SlungloadError:
        raise
    except Exception as exc:  # no GL: EGL or OSMesa missing, no device, a context that cannot be made
        raise SlungloadError(
            f"MuJoCo's offscreen renderer needs an OpenGL backend without a screen, and none worked here "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', 'egl')!r}: {type(exc).__name__}: {exc}). Install EGL "
            "(Debian: libegl1 with Mesa) and set MUJOCO_GL=egl, or OSMesa (libosmesa6) and MUJOCO_GL=osmesa; or "
            "drop --renderer mujoco to draw the scene without OpenGL") from None
    mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN, con)
    scene, option, viewport = mj.MjvScene(model, maxgeom=1000), mj.MjvOption(), mj.MjrRect(0, 0, width, height)
    d = mj.MjData(model)
    pts = np.concatenate([data["z"][:, b] for b in (Z.p, Z.p1, Z.p2)])
    centre, radius = scene_box(pts)
    cam = mj.MjvCamera()
    cam.type = mj.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = CAMERA["distance"] * radius
    cam.azimuth, cam.elevation = CAMERA["azimuth"] + 180.0, -CAMERA["elevation"]  # MuJoCo looks along -eye
    rgb = np.zeros((height, width, 3), dtype=np.uint8)

    def frame(k: int) -> np.ndarray:
        context.make_current()
        d.qpos[:], d.qvel[:] = generalized(states[k], rigid)
        mj.mj_forward(model, d)
        mj.mjv_updateScene(model, d, option, None, cam, mj.mjtCatBit.mjCAT_ALL, scene)
        mj.mjr_render(viewport, scene, con)
        mj.mjr_readPixels(rgb, None, viewport, con)
        return rgb[::-1].copy()  # OpenGL's rows run bottom up

    return frame
