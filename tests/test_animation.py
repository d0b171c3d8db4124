"""Animations from a result folder: MP4 (imageio-ffmpeg's encoder) and GIF."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import slungload_codegen as slc
from slungload_codegen.cli import main
from slungload_codegen.outputs import animation
from slungload_codegen.outputs.animation import _frames, animate, animate_all


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim") / "run"
    assert main(["simulate", "--t-final", "1", "--dt", "0.02", "--no-figures", "--out", str(out)]) == 0
    return out


def test_mp4_and_gif_follow_the_runs_own_time(result):
    mp4 = animate(result, fmt="mp4", fps=10, size=(320, 240))
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (320, 240) and meta["fps"] == 10 and len(frames) == 11  # t = 0, 0.1, ..., 1.0 s
    gif = Image.open(animate(result, fmt="gif", fps=5, size=(320, 240)))
    assert gif.n_frames == 6 and gif.info["duration"] == 200
    first, last = np.asarray(gif.convert("RGB")), None
    gif.seek(5)
    last = np.asarray(gif.convert("RGB"))
    assert first.std() > 1 and np.abs(first.astype(int) - last).max() > 0  # drawn, and it moves


def test_frames_take_the_last_sample_at_or_before_their_time():
    t = np.arange(34) * 0.03  # dt = 0.03 s, not a multiple of the frame period; the run ends at 0.99 s
    k = _frames(t, 10)
    assert len(k) == 10  # frames at 0, 0.1, ..., 0.9 s
    assert all(t[i] <= j / 10 + 1e-9 < t[i + 1] for j, i in enumerate(k))


def test_the_command_line_animates_and_names_its_errors(result, tmp_path, capsys):
    assert main(["animate", str(result), "--format", "gif", "--fps", "4"]) == 0
    assert (result / "animation.gif").exists()
    assert main(["animate", str(tmp_path)]) == 2
    assert "holds no trajectory.npz" in capsys.readouterr().err
    with pytest.raises(slc.ParameterError, match="fps must be a number"):
        animate(result, fps=0)


def test_one_pass_of_frames_serves_the_mp4_and_the_gif(result, monkeypatch):
    drawn = []
    real = animation._renderer

    def counting(data, size):
        draw = real(data, size)
        return lambda k: (drawn.append(k), draw(k))[1]

    monkeypatch.setattr(animation, "_renderer", counting)
    mp4, gif = animate_all(result, ("mp4", "gif"), fps=20, size=(320, 240))
    assert len(drawn) == 21  # t = 0, 0.05, ..., 1.0 s, each drawn once
    frames = list(imageio_ffmpeg.read_frames(str(mp4)))[1:]
    assert len(frames) == 21
    image = Image.open(gif)
    assert image.n_frames == 11 and image.info["duration"] == 100  # every other frame, at 10 per second


def test_no_partial_file_appears_and_a_failed_render_leaves_none(result, monkeypatch):
    for f in result.glob("animation.*"):
        f.unlink()
    seen = []
    real = animation._renderer

    def failing(data, size):
        draw = real(data, size)

        def frame(k):
            seen.append(sorted(p.name for p in result.iterdir()))
            if k >= 10:
                raise RuntimeError("the renderer fails half way")
            return draw(k)
        return frame

    monkeypatch.setattr(animation, "_renderer", failing)
    with pytest.raises(RuntimeError, match="half way"):
        animate(result, fmt="mp4", fps=20, size=(320, 240))
    assert all("animation.mp4" not in names for names in seen)  # never under its own name while rendering
    assert not [p.name for p in result.iterdir() if "animation" in p.name]  # nothing left behind


def test_a_progress_bar_on_a_terminal_and_none_in_a_pipe(result, capsys):
    animate(result, fmt="gif", fps=5, size=(160, 120), progress=True)
    bar = capsys.readouterr().err
    assert "100% (6/6 frames)" in bar and "\r" in bar
    animate(result, fmt="gif", fps=5, size=(160, 120))  # pytest's stderr is not a terminal
    assert capsys.readouterr().err == ""


@pytest.fixture(scope="module")
def mujoco_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim_mj") / "run"
    assert main(["simulate", "--plant", "mujoco", "--control-rate", "100", "--t-final", "0.5", "--no-figures",
                 "--out", str(out)]) == 0
    return out


def test_a_mujoco_result_renders_through_mujocos_own_renderer(mujoco_result):
    path = animate(mujoco_result, fmt="gif", fps=10, size=(320, 240), renderer="mujoco")
    image = Image.open(path)
    assert image.n_frames == 6
    first = np.asarray(image.convert("RGB"), dtype=int)
    image.seek(5)
    last = np.asarray(image.convert("RGB"), dtype=int)
    assert first.std() > 5 and np.abs(first - last).max() > 0  # drawn, and it moves


def test_without_opengl_the_mujoco_renderer_says_what_to_install(mujoco_result, monkeypatch):
    from slungload_codegen.outputs import mujoco_frames

    def no_gl(*args, **kwargs):
        raise RuntimeError("Failed to initialize OpenGL")

    monkeypatch.setattr(mujoco_frames, "_gl_context", no_gl)
    with pytest.raises(slc.SlungloadError, match="needs an OpenGL backend.*MUJOCO_GL=egl.*libosmesa6"):
        animate(mujoco_result, fmt="gif", fps=5, renderer="mujoco")
    with pytest.raises(slc.SlungloadError, match="holds no model.xml"):
        animate(_no_model(mujoco_result), fmt="gif", renderer="mujoco")


def _no_model(folder):
    """A copy of a result folder without its model.xml."""
    import shutil

    copy = folder.parent / "no_model"
    if not copy.exists():
        shutil.copytree(folder, copy)
        (copy / "model.xml").unlink()
    return copy
