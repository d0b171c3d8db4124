"""Animations of a run: an MP4 (imageio-ffmpeg's bundled encoder) and a GIF (Pillow), from a result folder.

``slungload animate RESULT_DIR`` (or ``slungload simulate --animate``) reads ``trajectory.npz`` and
renders the viewer's scene (:mod:`.scene`, colours of :mod:`.palette`) frame by frame with Pillow:
the ground grid in metres, the desired trajectory, the load's path, the cables coloured by tension
(a slack one dashed grey), the vehicles as quadrotors, the load, the time stamp and a legend with the
tension colour bar.  Frames are taken at ``fps`` from the run's own samples (the last sample at or
before each frame's time), so the motion plays at the run's speed whatever its dt.  One pass of
frames serves every format asked for (:func:`animate_all`): the GIF takes every k-th of the MP4's
frames.  Each file is written beside its target and moved into place once complete, so no partial
``animation.mp4`` ever appears; a progress bar shows on a terminal (none in a pipe).

``renderer="mujoco"`` renders a MuJoCo result through MuJoCo's own offscreen renderer instead
(:mod:`.mujoco_frames`).  No system ffmpeg is assumed: the MP4 encoder is the one the
``imageio-ffmpeg`` package ships.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import ParameterError, SlungloadError
from ..layout import Z
from ..process import pid_alive
from .palette import COLORS, rgb, tension_rgb
from .scene import (
    CAMERA,
    HUB,
    ROTOR,
    body_axes,
    camera_eye,
    grid,
    project_to_canvas,
    rotor_centres,
    scene_box,
    thrust_directions,
)

__all__ = ["animate", "animate_all", "FORMATS", "RENDERERS", "load_result"]

FORMATS = ("mp4", "gif")
RENDERERS = ("scene", "mujoco")
DEFAULT_FPS = {"mp4": 30.0, "gif": 15.0}
REQUIRED = ("t", "z", "tensions")  # what a frame needs from trajectory.npz
MIN_FPS, MAX_FPS = 0.1, 240.0
SUPERSAMPLE = 2  # frames are drawn at twice the size and reduced: antialiased lines


def load_result(result_dir: Path) -> dict:
    """The arrays of ``result_dir/trajectory.npz``, checked: a clear :class:`SlungloadError` for a file
    that is missing, not an archive NumPy reads (empty, truncated), not one slungload wrote (arrays
    missing or of other shapes), or that holds no sample."""
    path = Path(result_dir) / "trajectory.npz"
    if not path.is_file():
        raise SlungloadError(f"{result_dir} holds no trajectory.npz: animate a folder written by slungload simulate")
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except Exception as exc:  # zipfile.BadZipFile, EOFError, OSError, ValueError: whatever a damaged file raises
        raise SlungloadError(f"{path} is not a readable NumPy archive ({type(exc).__name__}: {exc}): "
                             "rerun slungload simulate") from None
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise SlungloadError(f"{path} was not written by slungload simulate: it has no {', '.join(missing)}")
    n = len(data["t"]) if data["t"].ndim == 1 else -1
    shapes = {"t": (n,), "z": (n, Z.size), "tensions": (n, 2)}
    bad = [f"{k} {data[k].shape}" for k, shape in shapes.items() if data[k].shape != shape
           or data[k].dtype.kind != "f"]
    if n < 0 or bad:
        raise SlungloadError(f"{path} was not written by slungload simulate: expected float arrays t (n,), "
                             f"z (n, {Z.size}), tensions (n, 2); got {', '.join(bad) or 't ' + str(data['t'].shape)}")
    if n == 0:
        raise SlungloadError(f"{path} holds no sample (the run stopped at its start): nothing to animate")
    bad = ~(np.isfinite(data["t"]) & np.isfinite(data["z"]).all(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise SlungloadError(f"{path} holds a sample that is not finite (sample {k}, t = {data['t'][k]:g} s): "
                             "there is no scene to draw there")
    return data


def _remove_stale_partials(folder: Path) -> None:
    """The ``.animation.partial-PID`` files of renders whose process is gone (killed before its cleanup)."""
    for p in folder.glob(".animation.partial-*"):
        pid = p.name.split("-")[-1].split(".")[0]
        if not (pid.isdigit() and pid_alive(int(pid))):
            p.unlink(missing_ok=True)


def _frames(t: np.ndarray, fps: float) -> np.ndarray:
    """The sample shown in each frame: the last one at or before the frame's time."""
    times = np.arange(0.0, t[-1] - t[0] + 1e-12, 1.0 / fps) + t[0]
    return np.searchsorted(t, times + 1e-9, side="right") - 1


def _renderer(data: dict, size=(640, 480)):
    """A function frame index -> RGB array (H, W, 3): the viewer's scene under its default camera."""
    from PIL import Image, ImageDraw

    W, H = size[0] * SUPERSAMPLE, size[1] * SUPERSAMPLE
    s = SUPERSAMPLE
    z, T = data["z"], data["tensions"]
    p, p1, p2 = z[:, Z.p], z[:, Z.p1], z[:, Z.p2]
    pts = np.concatenate([p, p1, p2] + ([data["p_star"]] if "p_star" in data else []))
    centre, radius = scene_box(pts)
    G = grid(pts, centre, radius)
    P = lambda q: project_to_canvas(q, centre, radius, CAMERA, W, H)  # noqa: E731
    eye = camera_eye(centre, radius)
    finite = T[np.isfinite(T)]
    tmax = max(float(finite.max()) if finite.size else 0.0, 1e-9)
    d1, d2 = thrust_directions(z, data.get("u"), data.get("zbar"))
    ring = np.linspace(0, 2 * np.pi, 17)
    bodies = []
    for pos, d, color in ((p1, d1, "vehicle1"), (p2, d2, "vehicle2")):
        bx, by = body_axes(d)
        hubs = rotor_centres(pos, bx, by)  # (n, 4, 3)
        discs = hubs[:, :, None, :] + ROTOR * (np.cos(ring)[:, None] * bx[:, None, None, :]
                                               + np.sin(ring)[:, None] * by[:, None, None, :])
        bodies.append((P(pos), P(hubs), P(discs), color, np.linalg.norm(pos - eye, axis=1)))
    pp, pdes = P(p), P(data["p_star"]) if "p_star" in data else None
    grid_lines = [P(np.array([[x, G["y"][0], G["z0"]], [x, G["y"][1], G["z0"]]])) for x in range(G["x"][0], G["x"][1] + 1)]
    grid_lines += [P(np.array([[G["x"][0], y, G["z0"]], [G["x"][1], y, G["z0"]]])) for y in range(G["y"][0], G["y"][1] + 1)]
    # metre ticks along the far edges, as the viewer draws them
    ticks = [(f"{x}", P(np.array([x, G["y"][1], G["z0"]])) + [-3 * s, -14 * s]) for x in range(G["x"][0] + 1, G["x"][1] + 1)]
    ticks += [(f"{y}", P(np.array([G["x"][0], y, G["z0"]])) + [-16 * s, -5 * s]) for y in range(G["y"][0], G["y"][1])]
    ticks += [("x [m]", P(np.array([(G["x"][0] + G["x"][1]) / 2, G["y"][1] + 0.7, G["z0"]])) + [-10 * s, -14 * s]),
              ("y [m]", P(np.array([G["x"][0] - 0.7, (G["y"][0] + G["y"][1]) / 2, G["z0"]])) + [-24 * s, -5 * s])]
    r_dirs = None
    if "zbar" in data:
        r_dirs = (data["zbar"][:, Z.size:Z.size + 3], data["zbar"][:, Z.size + 3:Z.size + 6])
    col = {k: tuple(int(v) for v in rgb(c)) for k, c in COLORS.items()}
    bar = np.array([tension_rgb(i / 99) for i in range(100)])

    def seg(draw, a, b, fill, width, dash=False):
        if not dash:
            draw.line([tuple(a), tuple(b)], fill=fill, width=width)
            return
        n = max(1, int(np.hypot(*(b - a)) / (8 * s)))
        for j in range(0, n, 2):
            draw.line([tuple(a + (b - a) * j / n), tuple(a + (b - a) * min(j + 1, n) / n)], fill=fill, width=width)

    def frame(k: int) -> np.ndarray:
        img = Image.new("RGB", (W, H), "white")
        draw = ImageDraw.Draw(img, "RGBA")
        for ln in grid_lines:
            draw.line([tuple(q) for q in ln], fill=col["grid"], width=s)
        for label, q in ticks:
            draw.text((q[0], q[1]), label, fill=(110, 110, 110), font_size=10 * s)
        if pdes is not None:
            for j in range(0, len(pdes) - 1, 2):
                draw.line([tuple(pdes[j]), tuple(pdes[j + 1])], fill=col["desired"], width=s)
        if k > 0:
            draw.line([tuple(q) for q in pp[: k + 1]], fill=col["trail"], width=int(1.5 * s))
        for i, b in enumerate(bodies):
            tension = T[k, i]
            fill = tuple(int(v) for v in tension_rgb(tension / tmax)) if tension > 0 else col["slack"]
            seg(draw, pp[k], b[0][k], fill, int(2.5 * s), dash=not tension > 0)
        for i in sorted(range(2), key=lambda i: -bodies[i][4][k]):  # the farther vehicle first
            pos, hubs, discs, name, _ = bodies[i]
            if r_dirs is not None:
                tip = P(z[k, Z.p1 if i == 0 else Z.p2] + 0.25 * radius * r_dirs[i][k])
                draw.line([tuple(pos[k]), tuple(tip)], fill=col["thrust"], width=2 * s)
            draw.line([tuple(hubs[k, 0]), tuple(hubs[k, 2])], fill=(51, 51, 51), width=3 * s)
            draw.line([tuple(hubs[k, 1]), tuple(hubs[k, 3])], fill=(51, 51, 51), width=3 * s)
            for disc in discs[k]:
                draw.polygon([tuple(q) for q in disc], fill=col[name] + (64,), outline=col[name] + (180,))
            x, y = pos[k]
            draw.ellipse([x - HUB * s, y - HUB * s, x + HUB * s, y + HUB * s], fill=col[name])
        x, y = pp[k]
        draw.ellipse([x - HUB * s, y - HUB * s, x + HUB * s, y + HUB * s], fill=col["load"])
        draw.text((10 * s, 8 * s), f"t = {data['t'][k]:.2f} s", fill=(0, 0, 0), font_size=14 * s)
        # the legend: the bodies and the tension colour bar
        lx, ly = W - 150 * s, 8 * s
        for j, (name, label) in enumerate((("vehicle1", "vehicle 1"), ("vehicle2", "vehicle 2"), ("load", "load"))):
            draw.ellipse([lx, ly + j * 14 * s, lx + 9 * s, ly + j * 14 * s + 9 * s], fill=col[name])
            draw.text((lx + 14 * s, ly + j * 14 * s - s), label, fill=(0, 0, 0), font_size=10 * s)
        by0 = ly + 46 * s
        for j, c in enumerate(bar):
            draw.rectangle([lx + j * 1.2 * s, by0, lx + (j + 1) * 1.2 * s, by0 + 8 * s], fill=tuple(int(v) for v in c))
        draw.text((lx, by0 + 10 * s), f"tension 0 .. {tmax:.2f} N", fill=(0, 0, 0), font_size=10 * s)
        return np.asarray(img.resize(size, Image.Resampling.BOX))

    return frame


class _Progress:
    """``\\r[####    ] 45% (135/300 frames)`` on a terminal's stderr; nothing in a pipe."""

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label = total, label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled

    def __call__(self, done: int) -> None:
        if self.enabled and (done == self.total or done % max(1, self.total // 50) == 0):
            width = 30
            full = int(width * done / max(1, self.total))
            sys.stderr.write(f"\r{self.label} [{'#' * full}{' ' * (width - full)}] {100 * done // max(1, self.total):3d}% "
                             f"({done}/{self.total} frames)" + ("\n" if done == self.total else ""))
            sys.stderr.flush()


def _check(fmt_list, fps, renderer):
    for fmt in fmt_list:
        if fmt not in FORMATS:
            raise ParameterError(f"format must be one of {FORMATS}; got {fmt!r}")
    if fps is not None and (isinstance(fps, bool) or not isinstance(fps, (int, float)) or not MIN_FPS <= fps <= MAX_FPS):
        raise ParameterError(f"fps must be a number of frames per second in [{MIN_FPS:g}, {MAX_FPS:g}]; got {fps!r}")
    if renderer not in RENDERERS:
        raise ParameterError(f"renderer must be one of {RENDERERS}; got {renderer!r}")


def animate_all(result_dir, formats=("mp4",), fps: float | None = None, size=(640, 480), renderer: str = "scene",
                progress: bool | None = None) -> list[Path]:
    """Write the run in ``result_dir`` as ``animation.<fmt>`` for each of ``formats`` from one pass of
    frames (at ``fps``, default 30 with an MP4, else 15; the GIF takes every k-th frame, at most 15
    per second); returns the paths.  ``progress``: show a progress bar (default: on a terminal)."""
    formats = tuple(formats)
    _check(formats, fps, renderer)
    result_dir = Path(result_dir)
    data = load_result(result_dir)
    fps = float(fps if fps is not None else DEFAULT_FPS["mp4" if "mp4" in formats else "gif"])
    frames = _frames(data["t"], fps)
    gif_every = max(1, math.ceil(fps / DEFAULT_FPS["gif"] - 1e-9)) if "mp4" in formats else 1
    if renderer == "mujoco":
        from .mujoco_frames import mujoco_renderer

        draw = mujoco_renderer(result_dir, data, size)
    else:
        draw = _renderer(data, size)
    _remove_stale_partials(result_dir)
    outs = {fmt: result_dir / f"animation.{fmt}" for fmt in formats}
    tmps = {fmt: out.with_name(f".{out.stem}.partial-{os.getpid()}{out.suffix}") for fmt, out in outs.items()}
    writer, gif_frames = None, []
    bar = _Progress(len(frames), f"animation ({'+'.join(formats)})", progress)
    try:
        if "mp4" in formats:
            writer = _mp4_writer(tmps["mp4"], size, fps)
        for j, k in enumerate(frames):
            image = np.ascontiguousarray(draw(int(k)))
            if writer is not None:
                writer.send(image)
            if "gif" in formats and j % gif_every == 0:
                gif_frames.append(image)
            bar(j + 1)
        if writer is not None:
            writer.close()
            writer = None
        if "gif" in formats:
            from PIL import Image

            images = [Image.fromarray(f) for f in gif_frames]
            images[0].save(tmps["gif"], save_all=True, append_images=images[1:],
                           duration=int(round(1000 * gif_every / fps)), loop=0)
        for fmt in formats:
            os.replace(tmps[fmt], outs[fmt])
    finally:
        if writer is not None:
            writer.close()
        for tmp in tmps.values():
            tmp.unlink(missing_ok=True)
    return [outs[fmt] for fmt in formats]


def _mp4_writer(path: Path, size, fps: float):
    try:
        import imageio_ffmpeg
    except ImportError:
        raise SlungloadError("MP4 needs imageio-ffmpeg (it ships its own ffmpeg): pip install imageio-ffmpeg, "
                             "or use --format gif") from None
    writer = imageio_ffmpeg.write_frames(str(path), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=1, ffmpeg_log_level="error")
    writer.send(None)
    return writer


def animate(result_dir, out=None, fmt: str = "mp4", fps: float | None = None, size=(640, 480),
            renderer: str = "scene", progress: bool | None = None) -> Path:
    """Write the run in ``result_dir`` as ``animation.<fmt>`` (moved to ``out`` if given); returns the path."""
    _check((fmt,), fps, renderer)
    path = animate_all(result_dir, (fmt,), fps, size, renderer, progress)[0]
    if out is not None and Path(out) != path:
        os.replace(path, out)
        return Path(out)
    return path
