"""Faults a user meets, through the command line: data is never lost, nothing hangs.

Each test reproduces one fault in a temporary folder and asserts the exit status,
exactly one line on stderr without a traceback, and that every file that existed
before is byte for byte intact. Signals are sent to a real ``bundling-pde run``
subprocess; the other cases call :func:`bundling_pde.cli.main` in-process.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, call, compiled_before, one_line, wait_for, wait_for_states

from bundling_pde.io.storage import load_run
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import MAX_GRID_POINTS, solve_scene, steady_state

SCENE = ROOT / "scenes" / "two_filaments.toml"
ENV = os.environ | {"PYTHONPATH": str(ROOT)}
LONG_RUN = ["--bu", "60", "--t-end", "50", "--interval", "0.01"]
"""a bundling pair to t = 50: many seconds of steps, states stored often"""


def digest(folder: Path) -> dict[str, str]:
    """sha256 of every file under `folder`, by relative path."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def strict(text: str):
    """Parse JSON strictly: NaN and Infinity are errors."""

    def bad(name):
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=bad)


@pytest.fixture
def good_run(tmp_path, scene, capsys) -> Path:
    """A complete run file in `tmp_path`."""
    out = tmp_path / "run.h5"
    code, _, _ = call(
        capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", out
    )
    assert code == 0
    return out


def start_run(tmp_path: Path, out: Path, *extra: str) -> subprocess.Popen:
    """The long run in a child, its kernels in the disk cache first (a child that
    compiled would note it on stderr)."""
    compiled_before(SCENE)
    return subprocess.Popen(
        [sys.executable, "-m", "bundling_pde", "run", str(SCENE), "--out", str(out)]
        + [*LONG_RUN, *extra],
        cwd=tmp_path,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def open_while_written(path: Path, tries: int = 20):
    """Open `path` for reading while a run writes it (retried: a read can meet a
    state half written)."""
    import h5py

    for _ in range(tries - 1):
        try:
            return h5py.File(path, "r")
        except OSError:
            time.sleep(0.02)
    return h5py.File(path, "r")


# -- data is never lost --------------------------------------------------------------


def test_existing_out_refused_unless_force(tmp_path, scene, good_run, capsys):
    before = digest(tmp_path)
    args = ["run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", good_run]
    code, out, err = call(capsys, *args)
    assert code == 2 and out == ""
    assert one_line(err) == (
        f"bundling-pde: error: {good_run}: exists; give --force to replace it"
    )
    assert digest(tmp_path) == before
    code, out, _ = call(capsys, *args, "--bu", 3, "--force")
    assert code == 0 and strict(out)["interrupted"] is False
    stored = load_run(good_run)
    assert stored.status == "complete"
    np.testing.assert_allclose(stored.scene.bundling_number, 3.0)  # replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5", "scene.toml"]


@pytest.mark.parametrize("spelling", ["same", "dotted", "symlink"])
def test_scene_file_never_overwritten(tmp_path, scene, capsys, spelling):
    target = {
        "same": scene,
        "dotted": tmp_path / "." / ".." / tmp_path.name / scene.name,
        "symlink": tmp_path / "link.toml",
    }[spelling]
    if spelling == "symlink":
        target.symlink_to(scene)
    before = digest(tmp_path)
    code, out, err = call(
        capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", target,
        "--force",
    )  # fmt: skip
    assert code == 2 and out == ""
    assert one_line(err) == (
        f"bundling-pde: error: --out {target} is the scene file {scene}: refusing to "
        "overwrite it (even with --force)"
    )
    assert digest(tmp_path) == before


def test_failed_run_keeps_earlier_file(tmp_path, scene, good_run, capsys):
    """Bu = 60 without repulsion squeezes the pair into contact, a guard stops the
    run: exit 1, the earlier file untouched."""
    contact = tmp_path / "contact.toml"
    contact.write_text(
        "[[filament]]\nbase = [0.0, -0.5]\nbu = 60\n\n"
        "[[filament]]\nbase = [0.0, 0.5]\nbu = 60\n\n"
        "[repulsion]\nstrength = 0\n"
    )
    before = digest(tmp_path)
    code, out, err = call(
        capsys, "run", contact, "--t-end", 1, "--grid-points", 32, "--out", good_run,
        "--force",
    )  # fmt: skip
    assert code == 1 and out == ""
    one_line(err, "run failed")
    assert digest(tmp_path) == before  # no stub, no temporary or lock file left


@pytest.mark.parametrize(("sig", "status"), [("SIGTERM", 143), ("SIGINT", 130)])
def test_signal_stops_run_cleanly(tmp_path, capsys, sig, status):
    out = tmp_path / "run.h5"
    proc = start_run(tmp_path, out)
    partial = out.with_name("run.h5.partial")
    wait_for_states(partial, proc, 2)  # steps taken: a state after t = 0 stored
    with open_while_written(partial) as reader:  # a reader must not break the run
        seen = len(reader["times"])
        time.sleep(0.5)
    wait_for_states(partial, proc, seen + 1)  # it kept writing after the read
    proc.send_signal(getattr(signal, sig))
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == status, stderr
    one_line(stderr, sig, str(out.name))
    summary = strict(stdout)
    assert summary["interrupted"] is True and summary["stop_reason"] == sig
    assert 0 < summary["t"] < 50
    stored = load_run(out)
    assert stored.status == "interrupted"
    assert len(stored.times) > seen >= 1  # it kept writing while being read
    assert stored.times[-1] == pytest.approx(summary["t"])  # the state reached
    assert stored.bending_energy[-1][0] == pytest.approx(summary["bending_energy"][0])
    stored.storage.close()
    code, played, err = call(capsys, "play", out, "--out", tmp_path / "pics")
    assert code == 0 and err == ""
    assert strict(played)["times"]["last"] == pytest.approx(summary["t"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pics", "run.h5"]


@pytest.mark.parametrize(
    ("reason", "error", "status", "text"),
    [
        ("SIGTERM", OSError(32, "Broken pipe"), 143, "interrupted (SIGTERM)"),
        ("SIGINT", RuntimeError("ffmpeg died"), 130, "interrupted (SIGINT)"),
        (None, OSError(32, "Broken pipe"), 2, "error: Broken pipe"),
        ("max_wall", RuntimeError("x"), 1, "run failed: x"),
    ],
)
def test_signal_surfacing_as_another_error_is_an_interrupt(
    monkeypatch, capsys, reason, error, status, text
):
    """A signal can break a write (ffmpeg's pipe) before the command sees it: once
    the monitor holds a signal, the command reports the interrupt, whatever the error."""
    from bundling_pde import cli

    def command(args, monitor):
        if reason:
            monitor.request_stop(reason)
        raise error

    monkeypatch.setitem(cli.COMMANDS, "show", command)
    code = cli.main(["show", "scene.toml"])
    assert code == status
    assert capsys.readouterr().err == f"bundling-pde: {text}\n"


def test_concurrent_runs_second_refused(tmp_path, capsys):
    out = tmp_path / "run.h5"
    first = start_run(tmp_path, out, "--max-wall", "30")
    wait_for(out.with_name("run.h5.lock"), first, settle=1.0)
    code, stdout, err = call(
        capsys, "run", SCENE, "--t-end", 0.1, "--grid-points", 16, "--out", out
    )
    assert code == 2 and stdout == ""
    lock = out.with_name("run.h5.lock")
    assert one_line(err) == (
        f"bundling-pde: error: {out}: is being written by another run (process "
        f"{first.pid}, lock file {lock}; if no such run is going on, delete {lock})"
    )
    first.send_signal(signal.SIGTERM)
    summary = strict(first.communicate(timeout=30)[0])
    assert first.returncode == 143
    stored = load_run(out)  # the first run's data, intact
    np.testing.assert_allclose(stored.scene.bundling_number, 60.0)
    assert stored.times[-1] == pytest.approx(summary["t"])
    assert not out.with_name("run.h5.lock").exists()


def test_killed_writer_leaves_playable_partial_and_stale_lock(tmp_path, capsys):
    """SIGKILL cannot be caught: the partial file still plays (status partial); the
    next run to the same --out keeps it (refused, naming it) unless --force, and
    takes over the dead writer's lock."""
    out = tmp_path / "run.h5"
    proc = start_run(tmp_path, out)
    partial = out.with_name("run.h5.partial")
    wait_for_states(partial, proc, 2)
    proc.kill()
    proc.communicate(timeout=30)
    assert out.with_name("run.h5.lock").exists()
    stored = load_run(partial)
    assert stored.status == "partial" and len(stored.times) >= 1
    assert np.all(np.isfinite(stored.positions))
    kept = partial.read_bytes()
    args = ["run", SCENE, "--t-end", 0.1, "--grid-points", 16, "--out", out]
    code, stdout, err = call(capsys, *args)
    assert code == 2 and stdout == ""
    assert one_line(err) == (
        f"bundling-pde: error: {partial}: exists (the states of an earlier run "
        "that did not finish: play it, or move it away); give --force to replace it"
    )
    assert partial.read_bytes() == kept and not out.exists()
    code, played, err = call(capsys, "play", out, "--out", tmp_path / "p")
    assert code == 2
    assert one_line(err) == (
        f"bundling-pde: error: run file {out} does not exist, but {partial} does "
        "(the states of a run that did not finish, or is still running): play that "
        "file"
    )
    code, played, err = call(capsys, "play", partial, "--out", tmp_path / "p")
    assert code == 0 and strict(played)["status"] == "partial"
    code, _, err = call(capsys, *args, "--force")
    assert code == 0, err
    assert load_run(out).status == "complete"
    assert not partial.exists() and not out.with_name("run.h5.lock").exists()


# -- file-system errors are input errors ----------------------------------------------


def test_bad_run_files_for_play(tmp_path, good_run, capsys):
    (tmp_path / "truncated.h5").write_bytes(good_run.read_bytes()[:3000])
    (tmp_path / "text.h5").write_text("not hdf5\n")
    import h5py

    with h5py.File(tmp_path / "foreign.h5", "w") as f:
        f["times"] = [0.0]
        f["data"] = np.zeros((1, 4, 16))
    for name, key, value in [
        ("bad_scene.h5", "scene", json.dumps({"filament": []})),
        ("bad_fields.h5", "field_attributes", "not json"),
    ]:
        shutil.copy(good_run, tmp_path / name)
        with h5py.File(tmp_path / name, "a") as f:
            f.attrs[key] = value
    (tmp_path / "folder.h5").mkdir()
    (tmp_path / "empty.h5").write_bytes(b"")
    before = digest(tmp_path)
    for name, word in [
        ("truncated.h5", "damaged or truncated"),
        ("text.h5", "not an HDF5 file"),
        ("foreign.h5", "not written by bundling_pde"),
        ("bad_scene.h5", "damaged: filament"),
        ("bad_fields.h5", "damaged"),
        ("folder.h5", "is a folder"),
        ("empty.h5", "not an HDF5 file"),
        ("missing.h5", "does not exist"),
    ]:
        code, out, err = call(capsys, "play", tmp_path / name, "--out", tmp_path / "p")
        assert code == 2 and out == "", name
        one_line(err, name, word)
    code, out, err = call(capsys, "play", good_run, "--out", good_run)
    assert code == 2
    one_line(err, str(good_run), "not a folder")
    assert digest(tmp_path) == before


def test_bad_out_paths(tmp_path, scene, capsys):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    before = digest(tmp_path)
    cases = [
        (tmp_path / "adir", "is a folder"),
        (tmp_path / "afile" / "run.h5", "afile is a file, not a folder"),
        (tmp_path / "afile" / "deeper" / "run.h5", "afile is a file, not a folder"),
    ]
    if not os.access("/sys", os.W_OK) or not _writable("/sys"):
        cases.append((Path("/sys/run.h5"), "cannot be written"))  # even for root
    for target, word in cases:
        code, out, err = call(
            capsys, "run", scene, "--t-end", 0.1, "--grid-points", 16, "--out", target
        )
        assert code == 2 and out == "", target
        one_line(err, str(target), word)
    assert digest(tmp_path) == before
    assert sorted(p.name for p in (tmp_path / "adir").iterdir()) == []


def _writable(folder: str) -> bool:
    probe = Path(folder) / f".bundling_pde_probe_{os.getpid()}"
    try:
        probe.touch()
    except OSError:
        return False
    probe.unlink()
    return True


def test_scene_file_not_utf8_named(tmp_path, capsys):
    path = tmp_path / "latin1.toml"
    path.write_bytes(
        "# Bündel\n[[filament]]\nbase = [0, 0]\nbu = 1\n".encode("latin-1")
    )
    code, out, err = call(capsys, "steady", path)
    assert code == 2 and out == ""
    one_line(err, str(path), "UTF-8")


# -- nothing hangs --------------------------------------------------------------------


@pytest.mark.parametrize("command", ["run", "steady"])
def test_huge_bundling_number_ends_at_max_wall(tmp_path, scene, capsys, command):
    """Bu = 1e6 steps at dt ~ 1e-7: --max-wall ends it with the state reached."""
    compiled_before(scene)
    extra = ["--t-end", 0.5, "--out", tmp_path / "run.h5"] if command == "run" else []
    code, out, err = call(
        capsys, command, scene, "--bu", "1e6", "--max-wall", 1.0, *extra
    )
    assert code == 3
    one_line(err, "--max-wall")
    summary = strict(out)
    assert summary["interrupted"] is True and summary["stop_reason"] == "max_wall"
    assert 0 <= summary["t"] < 1e-3  # 0: the budget went in start-up (a loaded machine)
    if command == "run":
        stored = load_run(tmp_path / "run.h5")
        assert stored.status == "interrupted"
        assert stored.times[-1] == pytest.approx(summary["t"])
        stored.storage.close()
    else:
        assert summary["steady"] is False


def test_huge_grid_refused_at_once(scene, capsys):
    code, out, err = call(capsys, "run", scene, "--t-end", 0.5, "--grid-points", 10**6)
    assert code == 2 and out == ""
    one_line(err, "grid_points", str(MAX_GRID_POINTS), "round-off")


def test_memory_estimated_before_allocating(tmp_path, capsys, monkeypatch):
    """A 50-filament scene on 2048 points needs GiB: refused when it cannot fit."""
    import bundling_pde.solve.memory as run_module

    monkeypatch.setattr(run_module, "available_memory", lambda: 2**30)
    lines = ["[[filament]]\nbase = [%r, 0.0]\nbu = 1\n" % (0.5 * k) for k in range(50)]
    path = tmp_path / "fifty.toml"
    path.write_text("\n".join(lines))
    code, out, err = call(capsys, "steady", path, "--grid-points", 2048)
    assert code == 2 and out == ""
    one_line(err, "2048", "50 filament", "GiB", "available")


def test_operators_are_sparse_for_large_grids():
    """The issue's n = 20000 built a dense n x n matrix (3 GB, 46 s): now O(n)."""
    ops = clamped_free_operators(20000)
    assert ops.d4.nnz <= 7 * 20000 and ops.d2.nnz <= 7 * 20000
    # the interior rows are the central stencil
    row = ops.d4.getrow(10000).toarray().ravel()[9998:10003] / 20000**4
    np.testing.assert_allclose(row, [1, -4, 6, -4, 1], rtol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"interval": -0.01}, "interval"),
        ({"interval": 0.0}, "interval"),
        ({"interval": math.nan}, "interval"),
        ({"t_end": -1.0}, "t_end"),
        ({"grid_points": 4}, "grid_points"),
        ({"grid_points": 10**6}, "grid_points"),
        ({"grid_points": 32.5}, "grid_points"),
        ({"max_wall": 0.0}, "max_wall"),
        ({"steady_tol": -1.0}, "steady_tol"),
        ({"backend": "fortran"}, "backend"),
    ],
)
def test_library_validates_arguments(kwargs, name):
    args = {"t_end": 1.0} | kwargs
    t_end = args.pop("t_end")
    with pytest.raises((ValueError, TypeError), match=name):
        solve_scene(Scene.two_filaments(2.0), t_end, **args)


@pytest.mark.parametrize(
    ("kwargs", "name"), [({"t_max": -1}, "t_max"), ({"tol": 0}, "tol")]
)
def test_steady_state_validates_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        steady_state(Scene.two_filaments(2.0), **kwargs)


# -- output is valid and complete -----------------------------------------------------


def test_single_filament_json_is_strict(tmp_path, capsys):
    path = tmp_path / "one.toml"
    path.write_text("[[filament]]\nbase = [0.0, 0.0]\nbu = 5\n")
    code, out, _ = call(capsys, "run", path, "--t-end", 0.1, "--grid-points", 16)
    assert code == 0
    summary = strict(out)
    assert summary["min_distance"] is None and summary["min_distance_run"] is None
    assert summary["winding"] == [] and summary["interrupted"] is False


@pytest.mark.parametrize(
    ("make", "error"),
    [
        (lambda: Scene.two_filaments(30, bending_coupling="no"), TypeError),
        (lambda: Scene([[0, -0.5], [0, 0.5]], "30"), TypeError),
        (lambda: Scene([[0, -0.5], [0, "0.5"]], 30), TypeError),
        (lambda: Scene.two_filaments(30, eps_a="1e-3"), TypeError),
        (lambda: Scene.ring(3, "30"), TypeError),
        (lambda: Scene.two_filaments(30, repulsion={"q": 4}), TypeError),
        (lambda: Scene.two_filaments(True), TypeError),
    ],
)
def test_scene_api_validates_types(make, error):
    with pytest.raises(error):
        make()


def test_unknown_repulsion_key_named(tmp_path, capsys):
    path = tmp_path / "rep.toml"
    path.write_text(
        "[[filament]]\nbase = [0.0, 0.0]\nbu = 1\n[repulsion]\nq = 4\nprefactor = 3\n"
    )
    code, _, err = call(capsys, "steady", path)
    assert code == 2
    one_line(err, "repulsion", "prefactor")


def test_progress_moves_with_steps_and_slow_runs_say_so(caplog):
    """Within one tracker interval (0.5) the progress callback sees many steps,
    and a run that will take long logs one warning saying how long."""
    from bundling_pde.numerics.interrupt import StepMonitor

    compiled_before(Scene.two_filaments(1e4))
    seen = []
    monitor = StepMonitor(
        max_wall=1.0, progress=lambda t, dt, k: seen.append((t, k)), progress_every=0
    )
    monitor.notice_after = 0.3
    run = solve_scene(Scene.two_filaments(1e4), 0.5, interval=0.5, monitor=monitor)
    assert run.interrupted and run.stop_reason == "max_wall"
    times, steps = np.array(seen).T
    assert len(seen) > 20 and np.all(np.diff(steps) > 0) and times[-1] > times[0]
    assert run.t < 0.5  # all of it before the first tracker interval
    monitor = StepMonitor(max_wall=1.0)
    monitor.notice_after = 0.3
    with caplog.at_level("WARNING", logger="bundling_pde"):
        solve_scene(Scene.two_filaments(1e4), 0.5, monitor=monitor)
    notes = [r.getMessage() for r in caplog.records if "at this pace" in r.getMessage()]
    assert len(notes) == 1 and "max_wall" in notes[0]
