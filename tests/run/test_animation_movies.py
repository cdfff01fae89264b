"""Animations as movies: a GIF always, an MP4 where ffmpeg is installed, and without ffmpeg a
one-line refusal that names the missing tool before anything is simulated or written."""
from __future__ import annotations

import pytest

import fmugen
from conftest import MODELS, require_tool
from fmugen.cli import main as cli


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return fmugen.build_fmu(fmugen.load_model(MODELS / "double_pendulum.toml"),
                            tmp_path_factory.mktemp("movie") / "dp.fmu")


@pytest.mark.slow
def test_a_gif_is_written(fmu, tmp_path):
    out = tmp_path / "a.gif"
    fmugen.simulate(fmu, 0.5, 1e-2, energy=False, animate_file=out)
    assert out.read_bytes()[:6] in (b"GIF87a", b"GIF89a")


@pytest.mark.slow
def test_an_mp4_is_written_with_ffmpeg(fmu, tmp_path):
    require_tool("ffmpeg", "Debian package ffmpeg")
    out = tmp_path / "a.mp4"
    fmugen.simulate(fmu, 0.5, 1e-2, energy=False, animate_file=out)
    assert out.read_bytes()[4:8] == b"ftyp"  # an ISO base media file


def test_without_ffmpeg_an_mp4_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no ffmpeg on it
    out = tmp_path / "a.mp4"
    # refused before the FMU is even opened: this one does not exist
    assert cli(["simulate", str(tmp_path / "none.fmu"), "--stop-time", "0.1", "--animate", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "animate_file" in err and "needs ffmpeg" in err, err
    assert not out.exists()
