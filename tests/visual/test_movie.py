"""Films: the GIF path, the MP4 path where ffmpeg exists, and the one-line refusal of a
test without frames."""

from __future__ import annotations

import shutil
import subprocess

import pytest
from PIL import Image

from shearbox import cli
from shearbox.output import movie, visual

from .frames import make_run

TEST = "n36-s1-spring-100kpa"


def test_gif_when_ffmpeg_is_absent(tmp_path, monkeypatch):
    run = make_run(tmp_path)
    monkeypatch.setattr(movie, "ffmpeg", lambda: None)
    result = movie.write_movie(run, TEST, tmp_path / "film.mp4", colour="rotation", fps=10)
    assert result.path == tmp_path / "film.gif" and "ffmpeg not found" in result.note
    with Image.open(result.path) as gif:
        assert gif.n_frames == 13 == result.frames
        assert gif.info["duration"] == 100


def test_gif_asked_for_and_frames_subsampled(tmp_path):
    run = make_run(tmp_path)
    result = movie.write_movie(run, TEST, tmp_path / "film.gif", max_frames=5)
    with Image.open(result.path) as gif:
        assert gif.n_frames == 5


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg not installed")
def test_mp4_with_ffmpeg(tmp_path):
    run = make_run(tmp_path)
    result = movie.write_movie(run, TEST, tmp_path / "film.mp4", fps=25)
    assert result.path.suffix == ".mp4" and result.path.stat().st_size > 0
    probe = shutil.which("ffprobe")
    if probe:
        out = subprocess.run([probe, "-v", "error", "-count_frames", "-select_streams", "v:0",
                              "-show_entries", "stream=nb_read_frames,width,height",
                              "-of", "csv=p=0", str(result.path)],
                             capture_output=True, text=True, check=True).stdout.strip()
        width, height, frames = (int(v) for v in out.split(","))
        assert frames == 13 and width % 2 == 0 and height % 2 == 0


def test_frame_png(tmp_path):
    run = make_run(tmp_path)
    path = movie.save_frame_png(run, TEST, tmp_path / "frame.png", step=6000)
    with Image.open(path) as image:
        assert image.size[0] == int(movie.FIGURE_WIDTH_IN * movie.DPI)


def test_movie_of_a_test_without_frames_is_refused_in_one_line(tmp_path, capsys):
    run = make_run(tmp_path, with_frames=False)
    code = cli.main(["movie", str(run), "--test", TEST])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert "no visual frames" in err and f'visual_tests = ["{TEST}"]' in err
    assert "--specimens-from" in err
    with pytest.raises(visual.NoFramesError):
        movie.write_movie(run, TEST)


def test_unknown_test_is_an_error(tmp_path, capsys):
    run = make_run(tmp_path)
    assert cli.main(["movie", str(run), "--test", "nope"]) == 2
    assert TEST in capsys.readouterr().err
