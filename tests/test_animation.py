"""Animations from a result folder: MP4 (imageio-ffmpeg's encoder) and GIF."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import slungload_codegen as slc
from slungload_codegen.outputs.animation import _frames, animate
from slungload_codegen.cli import main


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
