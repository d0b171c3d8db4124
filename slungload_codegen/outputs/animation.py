"""Animations of a run: an MP4 (imageio-ffmpeg's bundled encoder) and a GIF (Pillow), from a result folder.

``slungload animate RESULT_DIR`` (or ``slungload simulate --animate``) reads ``trajectory.npz`` and
draws, frame by frame, the two vehicles, the cables coloured by tension (a slack one dashed grey),
the load, the desired trajectory, the load's trail, the time stamp and, for attitude runs, the
thrust directions as arrows.  Frames are taken at ``fps`` from the run's own samples (the last
sample at or before each frame's time), so the motion plays at the run's speed whatever its dt.
No system ffmpeg is assumed: the MP4 encoder is the one the ``imageio-ffmpeg`` package ships.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ParameterError, SlungloadError
from ..layout import Z

__all__ = ["animate", "FORMATS"]

FORMATS = ("mp4", "gif")


REQUIRED = ("t", "z", "tensions")  # what a frame needs from trajectory.npz
MIN_FPS, MAX_FPS = 0.1, 240.0


def _load(result_dir: Path) -> dict:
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
    return data


def _frames(t: np.ndarray, fps: float) -> np.ndarray:
    """The sample shown in each frame: the last one at or before the frame's time."""
    times = np.arange(0.0, t[-1] - t[0] + 1e-12, 1.0 / fps) + t[0]
    return np.searchsorted(t, times + 1e-9, side="right") - 1


def _renderer(data: dict, size=(640, 480), dpi=100):
    """A function frame index -> RGB array (H, W, 3) of that frame."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    z, T = data["z"], data["tensions"]
    p, p1, p2 = z[:, Z.p], z[:, Z.p1], z[:, Z.p2]
    pts = np.concatenate([p, p1, p2] + ([data["p_star"]] if "p_star" in data else []))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.5)
    tmax = max(float(np.nanmax(T)), 1e-9) if np.isfinite(T).any() else 1.0
    fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")

    def draw(k: int) -> np.ndarray:
        ax.cla()
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
        if "p_star" in data:
            ax.plot(*data["p_star"].T, "--", color="0.6", lw=1)
        ax.plot(*p[: k + 1].T, color="C2", lw=1.2)
        for i, pi in enumerate((p1, p2)):
            tension = T[k, i]
            share = min(1.0, max(0.0, tension / tmax))
            color = "0.6" if tension <= 0 else (0.2 + 0.8 * share, 0.2, 0.8 - 0.6 * share)
            ax.plot(*np.stack([p[k], pi[k]]).T, "--" if tension <= 0 else "-", color=color, lw=2)
        if "zbar" in data:
            r = data["zbar"][:, Z.size:]
            for pi, ri in ((p1, r[:, 0:3]), (p2, r[:, 3:6])):
                ax.quiver(*pi[k], *(0.25 * half * ri[k]), color="orange", lw=2)
        ax.scatter(*p1[k], color="red", s=40)
        ax.scatter(*p2[k], color="blue", s=40)
        ax.scatter(*p[k], color="black", s=30)
        ax.set_title(f"t = {data['t'][k]:.2f} s")
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    return draw


def animate(result_dir, out=None, fmt: str = "mp4", fps: float = 30.0, size=(640, 480)) -> Path:
    """Write the run in ``result_dir`` as ``animation.<fmt>`` (or ``out``); returns the path."""
    if fmt not in FORMATS:
        raise ParameterError(f"format must be one of {FORMATS}; got {fmt!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not MIN_FPS <= fps <= MAX_FPS:
        raise ParameterError(f"fps must be a number of frames per second in [{MIN_FPS:g}, {MAX_FPS:g}]; got {fps!r}")
    data = _load(Path(result_dir))
    out = Path(out) if out is not None else Path(result_dir) / f"animation.{fmt}"
    draw = _renderer(data, size)
    frames = _frames(data["t"], fps)
    if fmt == "gif":
        from PIL import Image

        images = [Image.fromarray(draw(int(k))) for k in frames]
        images[0].save(out, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)
        return out
    try:
        import imageio_ffmpeg
    except ImportError:
        raise SlungloadError("MP4 needs imageio-ffmpeg (it ships its own ffmpeg): pip install imageio-ffmpeg, "
                             "or use --format gif") from None
    writer = imageio_ffmpeg.write_frames(str(out), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=1, ffmpeg_log_level="error")
    writer.send(None)
    try:
        for k in frames:
            writer.send(np.ascontiguousarray(draw(int(k))))
    finally:
        writer.close()
    return out
