"""Playback of stored runs: pictures, kymograph data, movies and ``bundling-pde play``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT

from bundling_pde.cli import main
from bundling_pde.io import playback
from bundling_pde.io.storage import load_run
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene

SCENE = ROOT / "scenes" / "two_filaments.toml"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def pair_run(tmp_path_factory):
    """Bu = 30 pair (solved reduced) from straight to its crossing, stored."""
    path = tmp_path_factory.mktemp("pair") / "pair.h5"
    run = solve_scene(
        Scene.two_filaments(30.0), 0.3, grid_points=32, interval=0.01, storage_path=path
    )
    return run, path


@pytest.fixture(scope="module")
def three_run(tmp_path_factory):
    """Three unequal filaments (full equation, no symmetry), stored."""
    path = tmp_path_factory.mktemp("three") / "three.h5"
    scene = Scene([[0, -0.5], [0, 0.5], [0.9, 0.1]], [10.0, 10.0, -5.0])
    run = solve_scene(scene, 0.1, grid_points=32, interval=0.02, storage_path=path)
    return run, path


def test_play_writes_pictures_and_summary(pair_run, tmp_path):
    """play() draws every picture; its numbers are those of the solved run."""
    run, path = pair_run
    result = playback.play(path, tmp_path / "pics")
    assert set(result["files"]) == {"snapshots", "bending_energy", "kymograph"}
    for name in result["files"].values():
        file = Path(name)
        assert file.parent == tmp_path / "pics"
        assert file.read_bytes()[:8] == PNG
    summary = run.summary()
    assert result["bending_energy_final"] == pytest.approx(summary["bending_energy"])
    assert result["min_distance_final"] == pytest.approx(summary["min_distance"])
    assert result["regime_final"] == summary["regime"] == "crossing"
    assert result["times"] == {"first": 0.0, "last": pytest.approx(0.3), "stored": 31}
    assert result["num_filaments"] == 2 and result["grid_points"] == 32
    # default snapshots: four log-spaced times ending at the last state
    snaps = result["snapshot_times"]
    assert len(snaps) == 4 and snaps[-1] == pytest.approx(0.3)
    assert np.all(np.diff(np.log(snaps)) > 0.5)
    json.dumps(result)  # JSON-ready


def test_play_default_folder_and_times(pair_run):
    """Without a folder the pictures go beside the file; chosen times are honoured."""
    _, path = pair_run
    result = playback.play(path, times=[0.05, 0.2])
    assert Path(result["out"]) == path.with_name("pair_play")
    assert Path(result["files"]["snapshots"]).is_file()
    assert result["snapshot_times"] == pytest.approx([0.05, 0.2])
    with pytest.raises(ValueError, match="times must lie in the stored range"):
        playback.play(path, times=[0.5])


def test_kymograph_is_pair_distance(pair_run):
    """d(s, t) is |r_1 - r_2| of the stored positions, also in the drawn picture."""
    run, path = pair_run
    stored = load_run(path)
    times, s, d = playback.kymograph_data(stored)
    assert d.shape == (len(stored.times), 32)
    np.testing.assert_allclose(times, stored.times)
    np.testing.assert_allclose(s, cell_centres(32))
    for k, pos in enumerate(stored.positions):
        np.testing.assert_allclose(d[k], np.hypot(*(pos[0] - pos[1])))
    # symmetric pair: r_2 = -r_1, so d = 2 |r_1|
    r1 = stored.positions[:, 0]
    np.testing.assert_allclose(d, 2 * np.hypot(r1[:, 0], r1[:, 1]))
    np.testing.assert_allclose(d[0], 1.0)  # straight start: the base spacing h0
    np.testing.assert_allclose(d[:, 0], 1.0, atol=0.01)  # clamped near s = 0
    # the run's distance tracker saw the same minima at the same times
    np.testing.assert_allclose(run.distance.times, times)
    np.testing.assert_allclose(run.distance.distances, d.min(axis=1), rtol=1e-10)
    assert d[-1].min() < 0.2  # they have crossed (d_min ~ 0.1 at Bu = 30)

    ax = playback.plot_kymograph(stored, log_time=False)
    mesh = ax.collections[0]
    np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(32, -1), d.T)
    ax = playback.plot_kymograph(stored)  # auto: log time, t = 0 left out
    assert ax.get_xscale() == "log"
    np.testing.assert_allclose(
        np.asarray(ax.collections[0].get_array()).reshape(32, -1), d[1:].T
    )


def test_energy_is_stored_runs_energy(pair_run):
    """E_b(t) from the file equals what the tracker recorded during the solve."""
    run, path = pair_run
    stored = load_run(path)
    np.testing.assert_allclose(run.energy.times, stored.times)
    np.testing.assert_allclose(stored.bending_energy, run.energy.data, rtol=1e-10)
    assert stored.bending_energy[0] == pytest.approx([0, 0], abs=1e-12)
    assert stored.bending_energy[-1, 0] > 20  # E_b ~ Bu at the crossing


def test_kymograph_three_filaments(three_run):
    """With N = 3 the default is the smallest pair distance; one pair can be chosen."""
    run, path = three_run
    stored = load_run(path)
    assert stored.positions.shape[1] == 3
    _, _, d = playback.kymograph_data(stored)
    _, _, d02 = playback.kymograph_data(stored, pair=(2, 0))
    for k, pos in enumerate(stored.positions):
        pairs = [np.hypot(*(pos[i] - pos[j])) for i, j in [(0, 1), (0, 2), (1, 2)]]
        np.testing.assert_allclose(d[k], np.min(pairs, axis=0))
        np.testing.assert_allclose(d02[k], pairs[1])
    assert np.all(d <= d02)
    with pytest.raises(ValueError, match="pair must be two different filaments"):
        playback.kymograph_data(stored, pair=(1, 3))
    result = playback.play(path, path.parent / "pics")
    assert result["bending_energy_final"] == pytest.approx(
        run.summary()["bending_energy"]
    )


def test_frame_choice(pair_run):
    """Movie frames: first and last state, at most max_frames, dense where it moves."""
    _, path = pair_run
    stored = load_run(path)
    for spacing in ("change", "time"):
        frames = playback._frame_indices(stored, 8, spacing)
        assert len(frames) == 8 and frames[0] == 0 and frames[-1] == 30
    early = [
        np.sum(stored.times[playback._frame_indices(stored, 8, sp)] < 0.1)
        for sp in ("change", "time")
    ]
    assert early[0] > early[1]  # the crossing happens by t ~ 0.1
    assert len(playback._frame_indices(stored, 100)) == 31


def test_movie_mp4(pair_run, tmp_path):
    """An H.264 mp4 with one frame per chosen state."""
    import imageio_ffmpeg

    _, path = pair_run
    movie = playback.write_movie(path, tmp_path / "m.mp4", max_frames=6)
    assert movie == tmp_path / "m.mp4"
    data = movie.read_bytes()
    assert len(data) > 1000 and data[4:8] == b"ftyp"
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(movie))
    assert frames == 6
    with pytest.raises(ValueError, match="max_frames must be an integer >= 1"):
        playback.write_movie(path, tmp_path / "m.mp4", max_frames=0)


def test_movie_gif_without_imageio_ffmpeg(pair_run, tmp_path, monkeypatch):
    """Without imageio-ffmpeg the movie is a GIF (Pillow)."""
    from PIL import Image

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    _, path = pair_run
    result = playback.play(path, tmp_path, movie=True, max_frames=4)
    movie = Path(result["files"]["movie"])
    assert movie == tmp_path / "movie.gif"
    assert movie.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with Image.open(movie) as im:
        assert im.n_frames == result["movie_frames"] == 4


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_play_run_file(capsys, tmp_path):
    """`bundling-pde run --out` then `bundling-pde play --movie` on that file."""
    run_file = tmp_path / "bu2.h5"
    code, out, _ = run_cli(
        capsys, "run", SCENE, "--bu", 2, "--t-end", 0.2, "--grid-points", 32,
        "--out", run_file,
    )  # fmt: skip
    assert code == 0
    summary = json.loads(out)
    code, out, err = run_cli(capsys, "play", run_file, "--movie")
    assert code == 0, err
    data = json.loads(out)
    assert Path(data["out"]) == tmp_path / "bu2_play"
    assert set(data["files"]) == {"snapshots", "bending_energy", "kymograph", "movie"}
    assert all(Path(f).stat().st_size > 0 for f in data["files"].values())
    assert data["files"]["movie"].endswith(".mp4")
    assert data["movie_frames"] == 5  # t = 0, 0.05, ..., 0.2
    assert data["regime_final"] == summary["regime"] == "bent"
    assert data["bending_energy_final"] == pytest.approx(summary["bending_energy"])
    assert data["times"]["last"] == pytest.approx(0.2)


def test_cli_play_out_folder(capsys, pair_run, tmp_path):
    _, path = pair_run
    code, out, _ = run_cli(capsys, "play", path, "--out", tmp_path / "x")
    assert code == 0
    data = json.loads(out)
    assert Path(data["files"]["kymograph"]).parent == tmp_path / "x"
    assert "movie" not in data["files"]


def test_cli_play_foreign_file(capsys, tmp_path):
    """A foreign HDF5 file, a non-HDF5 file, a missing file: one line, exit 2."""
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["data"] = np.arange(5.0)
        f.attrs["format"] = "something else"
    pyfile = tmp_path / "pde.h5"  # a py-pde file of some other model
    with h5py.File(pyfile, "w") as f:
        f["times"] = np.arange(2.0)
        f["data"] = np.zeros((2, 4))
    text = tmp_path / "text.h5"
    text.write_text("not hdf5")
    for path, word in [
        (foreign, "not written by bundling_pde"),
        (pyfile, "not written by bundling_pde"),
        (text, "not an HDF5 file"),
        (tmp_path / "missing.h5", "does not exist"),
    ]:
        code, out, err = run_cli(capsys, "play", path)
        assert code == 2 and out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1 and word in lines[0] and str(path) in lines[0]
    assert not (tmp_path / "foreign_play").exists()
