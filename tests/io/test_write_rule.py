"""The one write rule, fault by fault, through the command line in a temporary folder.

Every output path of the package (``run --out``, ``show --out``, ``play`` pictures,
``--movie``, ``--html``, ``--vtk``) refuses links onto its inputs, non-regular
targets and folders, leaves nothing half written on a full disk or a signal, and
keeps the partial results of a killed run. Each test asserts the exit status, the
exact stderr line and that every file that existed before is byte for byte intact.
"""

from __future__ import annotations

import builtins
import errno
import hashlib
import json
import os
import random
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT, call, compiled_before, wait_for, wait_for_states

from bundling_pde.io import safe_write
from bundling_pde.io.run_lock import RunLock
from bundling_pde.io.storage import RunWriter, load_run
from bundling_pde.model.base import make_grid
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene

SCENE = ROOT / "scenes" / "two_filaments.toml"
ENV = os.environ | {"PYTHONPATH": str(ROOT)}
LONG_RUN = ["--bu", "60", "--t-end", "50", "--interval", "0.01"]
EFBIG = "not written: File too large (EFBIG); an earlier file of that name is unchanged"


def digest(folder: Path) -> dict[str, str]:
    """sha256 of every file under `folder` (hidden ones too), by relative path."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.is_symlink()
    }


def line(err: str) -> str:
    """The single stderr line (no traceback)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def good_run(tmp_path, scene, capsys) -> Path:
    out = tmp_path / "run.h5"
    code, _, err = call(
        capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", out
    )
    assert code == 0, err
    return out


def synthetic_run(path: Path, num: int, grid_points: int = 16) -> Path:
    """A complete run file of `num` states (the pair bending step by step),
    written through :class:`RunWriter` without solving anything."""
    scene = Scene.two_filaments(2.0)
    eq = make_pde(scene)
    state = eq.get_initial_state(make_grid(grid_points))
    s = (np.arange(grid_points) + 0.5) / grid_points
    with RunWriter(path, scene, reduced=eq.reduced) as writer:
        tracker = writer.tracker()
        tracker.initialize(state)
        base = state.data.copy()
        for k in range(num):
            data = base.copy()
            data[0] += 0.3 * np.sin(0.2 * k) * s**2
            data[-1] += 0.3 * np.cos(0.2 * k) * s**2
            tracker.append(data, 0.01 * k)
        assert writer.finish("complete")
    return path


def in_subprocess(args, *, limit=None, hook="", cwd=None, **kwargs):
    """`bundling-pde args` in a fresh interpreter; `limit` sets RLIMIT_FSIZE
    (SIGXFSZ ignored) from the start, `hook` is Python run before main."""

    def preexec():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    code = f"import sys\n{hook}\nfrom bundling_pde import cli\nsys.exit(cli.main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *map(str, args)],
        preexec_fn=preexec,
        env=ENV,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


def input_message(target, source, *, play: bool = False) -> str:
    role, option = ("run file", "") if play else ("scene file", "--out ")
    return (
        f"bundling-pde: error: {option}{target} is the {role} {source}: refusing to "
        "overwrite it (even with --force)"
    )


# -- links onto the inputs, for every output path -------------------------------------


@pytest.mark.parametrize("link", ["symlink", "hardlink"])
def test_links_onto_the_scene_refused_for_show_and_run(tmp_path, scene, capsys, link):
    make = os.symlink if link == "symlink" else os.link
    for command, name in [("show", "pic.png"), ("run", "run.h5")]:
        target = tmp_path / name
        make(scene, target)
        before = digest(tmp_path)
        extra = ["--t-end", 0.1, "--grid-points", 16] if command == "run" else []
        code, out, err = call(
            capsys, command, scene, *extra, "--out", target, "--force"
        )
        assert code == 2 and out == ""
        assert line(err) == input_message(target, scene)
        assert digest(tmp_path) == before
        assert target.read_bytes() == SCENE.read_bytes()
        target.unlink()


@pytest.mark.parametrize("link", ["symlink", "hardlink"])
def test_links_onto_the_run_file_refused_for_html_and_vtk(
    tmp_path, good_run, capsys, link
):
    make = os.symlink if link == "symlink" else os.link
    page = tmp_path / "view.html"
    make(good_run, page)
    (tmp_path / "pv").mkdir()
    pvd = tmp_path / "pv" / "run.pvd"  # write_vtk names it after the run file
    make(good_run, pvd)
    before = digest(tmp_path)
    for option, target, bad in [
        ("--html", page, page),
        ("--vtk", tmp_path / "pv", pvd),
    ]:
        code, out, err = call(
            capsys, "play", good_run, option, target, "--out", tmp_path / "p", "--force"
        )
        assert code == 2 and out == ""
        assert line(err) == input_message(bad, good_run, play=True)
        assert digest(tmp_path) == before
        assert not (tmp_path / "p").exists()  # refused before any picture


def test_html_and_vtk_ask_for_force(tmp_path, good_run, capsys):
    """An existing page or ParaView file is kept unless --force; nothing is drawn."""
    page = tmp_path / "page.html"
    page.write_text("keep me")
    (tmp_path / "pv").mkdir()
    (tmp_path / "pv" / "run_0001.vtp").write_text("keep me too")
    before = digest(tmp_path)
    for option, target, existing in [
        ("--html", page, page),
        ("--vtk", tmp_path / "pv", tmp_path / "pv" / "run_0001.vtp"),
    ]:
        code, out, err = call(
            capsys, "play", good_run, option, target, "--out", tmp_path / "p"
        )
        assert code == 2 and out == ""
        assert line(err) == (
            f"bundling-pde: error: {existing}: exists; give --force to replace it"
        )
        assert digest(tmp_path) == before and not (tmp_path / "p").exists()
    code, out, err = call(
        capsys, "play", good_run, "--html", page, "--vtk", tmp_path / "pv",
        "--out", tmp_path / "p", "--force",
    )  # fmt: skip
    assert code == 0, err
    assert page.stat().st_size > 1e6 and len(list((tmp_path / "pv").glob("*.vtp"))) == 3


def test_play_pictures_ask_for_force(tmp_path, good_run, capsys):
    code, _, err = call(capsys, "play", good_run, "--out", tmp_path / "p")
    assert code == 0, err
    before = digest(tmp_path)
    code, out, err = call(capsys, "play", good_run, "--out", tmp_path / "p")
    assert code == 2 and out == ""
    assert line(err) == (
        f"bundling-pde: error: {tmp_path / 'p' / 'snapshots.png'}: exists; give "
        "--force to replace it"
    )
    assert digest(tmp_path) == before
    code, _, err = call(capsys, "play", good_run, "--out", tmp_path / "p", "--force")
    assert code == 0, err


# -- targets that are not regular files ----------------------------------------------


def test_fifo_target_refused_without_opening_it(tmp_path, scene, good_run, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # a writer would not block
    try:
        for args in [
            ["run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", fifo],
            ["play", good_run, "--html", fifo, "--out", tmp_path / "p"],
        ]:
            code, out, err = call(capsys, *args, "--force")
            assert code == 2 and out == ""
            assert line(err) == (
                f"bundling-pde: error: {fifo}: exists and is a FIFO (named pipe), "
                "not a regular file: refusing to replace it"
            )
            assert stat.S_ISFIFO(os.stat(fifo).st_mode)
            assert os.read(reader, 1) == b""  # nothing was written into it
    finally:
        os.close(reader)


def _no_write_under_dev(monkeypatch):
    """Make any attempt to open, replace or rename onto /dev/* fail the test."""

    def under_dev(path) -> bool:
        try:
            return os.path.realpath(os.fspath(path)).startswith("/dev/")
        except TypeError:
            return False

    def guard(name, original, check):
        def wrapped(*args, **kwargs):
            assert not check(*args, **kwargs), f"{name}{args} touches /dev"
            return original(*args, **kwargs)

        return wrapped

    writing = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND
    real_open, real_os_open = builtins.open, os.open
    real_replace, real_rename, real_h5 = os.replace, os.rename, h5py.File
    monkeypatch.setattr(
        builtins,
        "open",
        guard("open", real_open, lambda f, mode="r", *a, **k: (
            isinstance(f, str | Path) and set(mode) & set("wax+") and under_dev(f)
        )),
    )  # fmt: skip
    monkeypatch.setattr(
        os,
        "open",
        guard("os.open", real_os_open, lambda f, flags, *a, **k: (
            bool(flags & writing) and under_dev(f)
        )),
    )  # fmt: skip
    for name, real in [("replace", real_replace), ("rename", real_rename)]:
        monkeypatch.setattr(
            os, name, guard(f"os.{name}", real, lambda a, b, *r, **k: under_dev(b))
        )
    monkeypatch.setattr(
        h5py,
        "File",
        guard("h5py.File", real_h5, lambda f, mode="r", *a, **k: (
            mode != "r" and under_dev(f)
        )),
    )  # fmt: skip


def test_dev_null_refused_without_being_opened(
    tmp_path, scene, good_run, capsys, monkeypatch
):
    _no_write_under_dev(monkeypatch)
    before = os.stat("/dev/null")
    for args in [
        ["run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", "/dev/null"],
        ["play", good_run, "--html", "/dev/null", "--out", tmp_path / "p"],
    ]:
        code, out, err = call(capsys, *args, "--force")
        assert code == 2 and out == ""
        assert line(err) == (
            "bundling-pde: error: /dev/null: exists and is a character device, not "
            "a regular file: refusing to replace it"
        )
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode)
    assert (after.st_ino, after.st_rdev) == (before.st_ino, before.st_rdev)


# -- folders ---------------------------------------------------------------------------


def test_trailing_slash_is_a_folder(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = f"{tmp_path}/new/"
    code, out, err = call(capsys, "run", scene, "--t-end", 0.1, "--out", target)
    assert code == 2 and out == ""
    assert line(err) == (
        f"bundling-pde: error: {target}: names a folder ({tmp_path / 'new'}); give a "
        "run file name"
    )
    assert not (tmp_path / "new").exists()
    code, out, err = call(capsys, "show", scene, "--out", "pics/")
    assert code == 0, err
    assert json.loads(out)["out"] == "pics/scene_scene.png"
    assert (tmp_path / "pics" / "scene_scene.png").stat().st_size > 0


def test_out_dot_says_it_is_a_folder(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = digest(tmp_path)
    code, out, err = call(capsys, "run", scene, "--t-end", 0.1, "--out", ".")
    assert code == 2 and out == ""
    assert line(err) == (
        f"bundling-pde: error: .: names a folder ({tmp_path}); give a run file name"
    )
    assert digest(tmp_path) == before


# -- library messages speak of parameters ---------------------------------------------


def test_library_messages_name_parameters_not_flags(tmp_path):
    path = tmp_path / "x.png"
    path.write_text("x")
    with pytest.raises(FileExistsError) as info:
        safe_write.check_target(path)
    assert str(info.value) == (
        f"[Errno 17] exists; pass overwrite=True to replace it: '{path}'"
    )
    with pytest.raises(safe_write.TargetIsInputError, match="overwrite=True"):
        safe_write.check_target(path, overwrite=True, inputs=[path])
    with pytest.raises(TypeError, match="overwrite must be True or False"):
        safe_write.check_target(path, overwrite="no")
    for error in (info.value,):
        assert "--" not in str(error)


# -- a full disk (a file-size limit) -----------------------------------------------------


def test_full_disk_during_run_keeps_the_earlier_file(tmp_path, good_run):
    before = digest(tmp_path)
    proc = in_subprocess(
        ["run", "scene.toml", "--t-end", 1, "--grid-points", 32, "--out", "run.h5", "--force"],
        limit=20000,
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stdout == ""
    assert line(proc.stderr) == f"bundling-pde: error: run.h5: {EFBIG}"
    assert digest(tmp_path) == before  # no .partial, no lock, no 0-byte file


MOVIE_LIMIT = """
import resource, signal
import bundling_pde.io.playback as pb
_movie = pb.write_movie
def _limited(*args, **kwargs):  # the pictures fit, the movie does not
    resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
    return _movie(*args, **kwargs)
pb.write_movie = _limited
"""


@pytest.mark.slow
def test_full_disk_during_movie_leaves_no_movie(tmp_path):
    run = synthetic_run(tmp_path / "many.h5", 20)
    before = digest(tmp_path)
    proc = in_subprocess(
        ["play", run, "--movie", "--out", tmp_path / "p"],
        hook=MOVIE_LIMIT.format(limit=20000),
    )
    assert proc.returncode == 2 and proc.stdout == ""
    movie = tmp_path / "p" / "movie.mp4"
    assert line(proc.stderr) == f"bundling-pde: error: {movie}: {EFBIG}"
    names = sorted(p.name for p in (tmp_path / "p").iterdir())
    assert names == ["bending_energy.png", "kymograph.png", "snapshots.png"]
    assert {k: v for k, v in digest(tmp_path).items() if "/" not in k} == before


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "group", "status"), [
    ("SIGINT", True, 130), ("SIGTERM", False, 143),
])  # fmt: skip
def test_signal_during_movie_leaves_no_movie(tmp_path, sig, group, status):
    """Ctrl-C (to the process group, as a terminal sends it: ffmpeg dies too) or
    SIGTERM while the movie is written: no movie, no temporary, one line."""
    run = synthetic_run(tmp_path / "many.h5", 200)
    out = tmp_path / "p"
    proc = subprocess.Popen(
        [sys.executable, "-m", "bundling_pde", "play", str(run), "--movie", "--out", str(out)],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    start = time.monotonic()
    while not list(out.glob(".movie.mp4.*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < 120
        time.sleep(0.02)
    time.sleep(0.3)
    (os.killpg if group else os.kill)(proc.pid, getattr(signal, sig))
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == status and stdout == ""
    assert line(stderr) == f"bundling-pde: interrupted ({sig})"
    names = sorted(p.name for p in out.iterdir())
    assert names == ["bending_energy.png", "kymograph.png", "snapshots.png"]


# -- partial results and locks ----------------------------------------------------------


def test_lock_of_a_live_unrelated_process_is_taken_over(tmp_path, scene, capsys):
    """A reused PID: the lock names a live `sleep`, not a bundling_pde run."""
    sleeper = subprocess.Popen(["sleep", "60"])
    try:
        lock = tmp_path / "run.h5.lock"
        for record in [f"{sleeper.pid}\n", f"{sleeper.pid}\n12345\nbundling-pde run\n"]:
            lock.write_text(record)
            code, _, err = call(
                capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16,
                "--out", tmp_path / "run.h5", "--force",
            )  # fmt: skip
            assert code == 0, err
            assert not lock.exists() and sleeper.poll() is None
    finally:
        sleeper.kill()
        sleeper.wait()


@pytest.mark.parametrize("force", [False, True])
def test_a_users_file_with_the_lock_name_is_never_deleted(
    tmp_path, scene, capsys, force
):
    """A file named like the lock that is no lock (here a run file) is kept, with
    and without --force; an empty one (a writer killed before filling it) is stale."""
    out, lock = tmp_path / "a.h5", tmp_path / "a.h5.lock"
    args = ["run", scene, "--t-end", 0.01, "--grid-points", 16]
    assert call(capsys, *args, "--out", lock)[0] == 0  # a good run, named a.h5.lock
    before = digest(tmp_path)
    code, stdout, err = call(
        capsys, *args, "--out", out, *(["--force"] if force else [])
    )
    assert code == 2 and stdout == ""
    assert line(err) == (
        f"bundling-pde: error: {lock}: exists and is not a lock file of bundling_pde "
        "(never deleted); move it away or choose another run file name"
    )
    assert digest(tmp_path) == before
    lock.write_text("")
    assert call(capsys, *args, "--out", out)[0] == 0 and not lock.exists()


def test_live_lock_says_how_to_clear_it(tmp_path, scene, capsys):
    out = tmp_path / "run.h5"
    holder = RunLock(tmp_path / "run.h5.lock", out)
    holder.acquire()  # held by this (live, bundling_pde) process
    try:
        before = digest(tmp_path)
        code, stdout, err = call(
            capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", out
        )
        assert code == 2 and stdout == ""
        lock = tmp_path / "run.h5.lock"
        assert line(err) == (
            f"bundling-pde: error: {out}: is being written by another run (process "
            f"{os.getpid()}, lock file {lock}; if no such run is going on, delete "
            f"{lock})"
        )
        assert digest(tmp_path) == before
    finally:
        holder.release()


def start_run(tmp_path: Path, out: Path, *extra: str) -> subprocess.Popen:
    """The long run in a child, its kernels in the disk cache first (so that it
    steps and stores states at once, and notes no compiling on stderr)."""
    compiled_before(SCENE)
    return subprocess.Popen(
        [sys.executable, "-m", "bundling_pde", "run", str(SCENE), "--out", str(out)]
        + [*LONG_RUN, *extra],
        cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip


def test_reading_while_a_run_writes_never_fails(tmp_path):
    """Many reads of the .partial during the run: each gives the last complete
    states (never fewer than before), none fails."""
    out = tmp_path / "run.h5"
    proc = start_run(tmp_path, out)
    partial = tmp_path / "run.h5.partial"
    try:
        wait_for(partial, proc)
        counts = []
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline:
            stored = load_run(partial)
            assert np.all(np.isfinite(stored.positions)) and stored.dropped == 0
            counts.append(len(stored.times))
        assert len(counts) >= 20 and counts[-1] > counts[0]
        assert counts == sorted(counts)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert load_run(out).status == "interrupted"


# -- stored files that lie -----------------------------------------------------------------


def test_flipped_reduced_attribute_named(tmp_path, good_run, capsys):
    with h5py.File(good_run, "a") as f:
        f.attrs["reduced"] = json.dumps(not json.loads(f.attrs["reduced"]))
    code, out, err = call(capsys, "play", good_run, "--out", tmp_path / "p")
    assert code == 2 and out == ""
    text = line(err)
    assert text.startswith(f"bundling-pde: error: run file {good_run} is damaged")
    assert "reshape" not in text


def test_non_finite_stored_states_are_reported(tmp_path, capsys):
    run = synthetic_run(tmp_path / "run.h5", 6)
    with h5py.File(run, "a") as f:
        f["data"][3, 0, 5] = np.nan
    code, out, err = call(capsys, "play", run, "--out", tmp_path / "p")
    assert code == 0
    assert line(err) == (
        f"bundling-pde: note: run file {run}: 3 of 6 stored states left out from "
        "t = 0.03 on (not finite or out of time order)"
    )
    summary = json.loads(out)
    assert summary["dropped_states"] == 3 and summary["times"]["stored"] == 3


# -- loops ------------------------------------------------------------------------------


@pytest.mark.slow
def test_random_sigkill_loop(tmp_path, capsys):
    """Kill -9 at random times after the first stored state: each .partial plays,
    the good file is never hurt."""
    out = tmp_path / "run.h5"
    synthetic_run(out, 5)
    good = out.read_bytes()
    rng = random.Random(18)
    for _ in range(3):
        proc = start_run(tmp_path, out, "--force")
        wait_for_states(tmp_path / "run.h5.partial", proc, 1)
        time.sleep(rng.uniform(0.0, 2.0))
        proc.kill()
        proc.communicate(timeout=30)
        assert out.read_bytes() == good
        code, played, err = call(
            capsys, "play", tmp_path / "run.h5.partial", "--out", tmp_path / "p",
            "--force",
        )  # fmt: skip
        assert code == 0, err
        assert json.loads(played)["status"] == "partial"


@pytest.mark.slow
def test_disk_full_loop(tmp_path, good_run):
    """Several file-size limits: a run either completes or ends with the one line,
    the earlier file unchanged; never a crash."""
    good = good_run.read_bytes()
    for limit in (4000, 12000, 20000, 40000, 400000):
        proc = in_subprocess(
            ["run", "scene.toml", "--t-end", 0.5, "--grid-points", 32,
             "--out", "run.h5", "--force"],
            limit=limit, cwd=tmp_path,
        )  # fmt: skip
        assert proc.returncode in (0, 2), proc.stderr
        names = sorted(p.name for p in tmp_path.iterdir())
        assert names == ["run.h5", "scene.toml"]
        if proc.returncode == 2:
            assert line(proc.stderr) == f"bundling-pde: error: run.h5: {EFBIG}"
            assert good_run.read_bytes() == good
        else:
            assert load_run(good_run).status == "complete"
            good = good_run.read_bytes()
    assert proc.returncode == 0  # the largest limit fits


# -- a really full disk: a small tmpfs (where this process may mount one) ----------------


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs at tmp_path/disk; skipped where mounting is not allowed."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mount = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(disk)],
        capture_output=True,
    )
    if mount.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


MOVIE_FILLS_DISK = """
import os
import bundling_pde.io.playback as pb
_movie = pb.write_movie
def _fill_then_write(*args, **kwargs):  # the pictures fit; then 50 kB are left
    stat = os.statvfs("{filler}".rsplit("/", 1)[0])
    with open("{filler}", "wb") as fh:
        fh.write(bytes(stat.f_bavail * stat.f_frsize - 50_000))
    return _movie(*args, **kwargs)
pb.write_movie = _fill_then_write
"""


@pytest.mark.slow
def test_no_space_left_during_run_and_movie(tmp_path, small_disk, scene):
    """ENOSPC (not a file-size limit): one line naming the file and the cause, no
    traceback, no crash, and nothing half-written left on the full disk."""
    full = f"not written: {os.strerror(errno.ENOSPC)} (ENOSPC); an earlier file of that name is unchanged"
    out = small_disk / "run.h5"
    proc = in_subprocess(
        ["run", scene, "--t-end", 10, "--interval", 0.002, "--grid-points", 128, "--bu", 2, "--out", out],
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stdout == ""
    assert line(proc.stderr) == f"bundling-pde: error: {out}: {full}"
    assert list(small_disk.iterdir()) == []
    run = synthetic_run(tmp_path / "many.h5", 400, grid_points=128)
    proc = in_subprocess(
        ["play", run, "--movie", "--out", small_disk / "p"],
        hook=MOVIE_FILLS_DISK.format(filler=small_disk / "filler"),
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert (
        line(proc.stderr)
        == f"bundling-pde: error: {small_disk / 'p' / 'movie.mp4'}: {full}"
    )
    assert not (small_disk / "p" / "movie.mp4").exists()
    names = sorted(p.name for p in (small_disk / "p").iterdir())
    assert names == ["bending_energy.png", "kymograph.png", "snapshots.png"]
