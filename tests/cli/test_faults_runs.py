"""Faults of issue 28 on the run side: signals and ``--max-wall`` in the re-runs of
``--error``, and scenes too large to expand.

A signal goes to a child process (the command line under a small driver), at a
moment that is certain: the driver writes a marker file when the watched re-run
starts and then waits, step after step, until the stop request has arrived.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT, SCENE, call, compiled_before, one_line

from bundling_pde.io.storage import load_run
from bundling_pde.model.scene import MAX_FILAMENTS, Scene

ENV = os.environ | {"PYTHONPATH": str(ROOT)}

DRIVER = textwrap.dedent(
    """
    import os, sys, time
    from bundling_pde import cli
    from bundling_pde.analysis import errors
    from bundling_pde.numerics.interrupt import EstimateStopped, StepMonitor

    marker, word, mode = sys.argv[1:4]

    def arrived(part):
        with open(marker + ".tmp", "w") as f:
            f.write(part)
        os.replace(marker + ".tmp", marker)

    def wait(check):  # until the stop request has arrived (bounded)
        for _ in range(12000):
            if check():
                return
            time.sleep(0.01)

    step = StepMonitor.__call__

    def hooked_step(self, t, dt):  # the first step of the watched re-run
        if self.part and word in self.part and not os.path.exists(marker):
            self._noticed = True  # no slow-run note
            arrived(self.part)
            if mode == "wall":  # the wall clock of the whole command runs out
                self._start -= 1e6
            else:
                wait(lambda: self.reason is not None)
        return step(self, t, dt)

    near = errors.steady_near

    def hooked_near(eq, data, tol, *, check=None):  # the Newton solve on n2
        if not os.path.exists(marker):
            arrived("newton")
            def stopped():
                try:
                    check()
                except EstimateStopped:
                    return True
                return False
            wait(stopped)
        return near(eq, data, tol, check=check)

    StepMonitor.__call__ = hooked_step
    errors.steady_near = hooked_near
    sys.exit(cli.main(sys.argv[4:]))
    """
)


def driven(
    tmp_path: Path, word: str, mode: str, *args
) -> tuple[subprocess.Popen, Path]:
    """The command line `args` in a child whose re-run named by `word` waits (mode
    ``"signal"``) or uses up the wall time (``"wall"``); the marker file it writes.
    The scene's kernels are compiled first (a child that compiled would note it)."""
    compiled_before(SCENE)
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    marker = tmp_path / "marker"
    proc = subprocess.Popen(
        [sys.executable, str(driver), str(marker), word, mode, *map(str, args)],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    return proc, marker


def signal_at_marker(proc: subprocess.Popen, marker: Path, sig: int):
    """Wait for the marker (the re-run has started and waits), then send `sig`."""
    while not marker.exists():
        if proc.poll() is not None:
            raise AssertionError(proc.communicate())
        time.sleep(0.02)
    proc.send_signal(sig)
    return proc.communicate(timeout=300)


RUN = ("run", SCENE, "--t-end", 0.3, "--grid-points", 32, "--error")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("word", "sig", "status"),
    [("(grid)", "SIGTERM", 143), ("(time)", "SIGINT", 130)],
)
def test_signal_in_an_error_rerun_ends_the_command(tmp_path, word, sig, status):
    """SIGTERM in the coarse-grid re-run, SIGINT in the tight-tolerance one: the
    command ends with 128 + signal, says which re-run was cut, and makes no
    estimate from it (it exited 0 with an estimate from the cut run)."""
    run_file = tmp_path / "run.h5"
    proc, marker = driven(tmp_path, word, "signal", *RUN, "--out", run_file)
    out, err = signal_at_marker(proc, marker, getattr(signal, sig))
    assert proc.returncode == status, err
    summary = json.loads(out)
    part = marker.read_text()
    assert word in part and "re-run" in part
    assert summary["interrupted"] is True and summary["stop_reason"] == sig
    assert summary["stopped_in"] == part
    block = summary["error"]
    assert block["interrupted"] == part and block["asymptotic"] is False
    assert all(v is None for v in block["grid"].values())
    assert all(v is None for v in block["time"].values())
    assert "no estimate from an incomplete run" in block["reason"]
    one_line(err, f"stopped ({sig})", part, f"the run is complete in {run_file}")
    assert load_run(run_file).status == "complete"  # the run itself had ended


@pytest.mark.slow
def test_max_wall_covers_the_error_reruns(tmp_path):
    """The wall-time budget counts from the start of the command: used up in the
    coarse-grid re-run, it ends the command with exit 3 and no estimate."""
    proc, marker = driven(tmp_path, "(grid)", "wall", *RUN, "--max-wall", 1e5)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 3, err
    summary = json.loads(out)
    assert summary["stop_reason"] == "max_wall"
    assert summary["stopped_in"] == marker.read_text()
    assert summary["error"]["grid"]["tip"] is None
    one_line(err, "--max-wall used up", "(grid)")


@pytest.mark.slow
def test_signal_in_the_newton_solve_of_a_steady_error(tmp_path):
    """steady --error finds the finer grid's state by Newton: SIGTERM there ends
    the command with 143 and no estimate."""
    args = ("steady", SCENE, "--grid-points", 16, "--bu", 2, "--error")
    proc, marker = driven(tmp_path, "", "signal", *args)
    out, err = signal_at_marker(proc, marker, signal.SIGTERM)
    assert proc.returncode == 143, err
    summary = json.loads(out)
    assert summary["steady"] is True and summary["interrupted"] is True
    assert "Newton solve on n = 32" in summary["stopped_in"]
    assert summary["error"]["grid"]["tip"] is None
    one_line(err, "stopped (SIGTERM)", "Newton solve on n = 32")


def test_stopped_continuation_makes_no_fold_estimate():
    """A continuation stopped on the way (the stop request of the command) gives no
    fold estimate: its re-runs are not started."""
    from bundling_pde.analysis.continuation import continue_branch

    calls = []

    def stop():
        calls.append(1)
        return "SIGTERM" if len(calls) > 3 else None

    branch = continue_branch(
        Scene.two_filaments(1.0), bu_start=0.05, bu_max=40, grid_points=16,
        error=True, stop=stop,
    )  # fmt: skip
    assert branch.stop_reason == "SIGTERM"
    assert branch.error["interrupted"].startswith("the error estimate's continuation")
    assert branch.error["grid"]["tip"] is None


# -- scenes too large to expand ----------------------------------------------------


@pytest.mark.parametrize("count", [5000, 1_000_000])
@pytest.mark.parametrize("command", ["run", "show", "steady", "continue"])
def test_large_ring_refused_before_expanding(tmp_path, capsys, command, count):
    """A 3-line ring of a million filaments hung in the check of its base pairs;
    5000 ran into a MemoryError after 50 s. Both: one line, the size and the limit."""
    path = tmp_path / "ring.toml"
    path.write_text(f"[ring]\nnum_filaments = {count}\nbu = 4\n")
    extra = {"run": ["--t-end", 1], "continue": ["--to", 2]}.get(command, [])
    code, out, err = call(capsys, command, path, *extra)
    assert code == 2 and out == ""
    one_line(err, "ring.num_filaments", str(count), f"limit of {MAX_FILAMENTS}")


def test_many_filament_tables_refused_before_expanding(tmp_path, capsys):
    tables = "[[filament]]\nbase = [0, 0]\nbu = 1\n" * (MAX_FILAMENTS + 1)
    path = tmp_path / "many.toml"
    path.write_text(tables)
    code, out, err = call(capsys, "show", path)
    assert code == 2 and out == ""
    one_line(err, f"{MAX_FILAMENTS + 1} [[filament]] tables", str(MAX_FILAMENTS))


@pytest.mark.parametrize("count", [1e30, 10**30, MAX_FILAMENTS + 1])
def test_library_ring_and_scene_bounded(count):
    """Scene.ring(1e30) gave numpy's 'Maximum allowed size exceeded'."""
    with pytest.raises(ValueError, match=f"limit of {MAX_FILAMENTS} filaments"):
        Scene.ring(count, 1.0, eps_a=1e-9)
    if count == MAX_FILAMENTS + 1:
        with pytest.raises(ValueError, match="num_filaments: 1001 filaments"):
            Scene([[k, 0.0] for k in range(count)], 1.0)


def test_largest_ring_checked_in_one_pass():
    """The limit itself is accepted, and the vectorised pair check names the same
    first pair as the loop it replaced."""
    ring = Scene.ring(MAX_FILAMENTS, 1.0, eps_a=1e-9)
    assert ring.ring_symmetry() == MAX_FILAMENTS
    with pytest.raises(ValueError, match="filaments 2 and 4 coincide"):
        Scene([[0, 0], [1, 0], [2, 0], [1, 0], [2, 0]], 1.0)
    with pytest.raises(ValueError, match="filaments 1 and 3 are 0.01 apart"):
        Scene([[0, 0], [1, 0], [0.01, 0]], 1.0)


def test_play_of_a_run_whose_stored_scene_is_large(tmp_path, capsys):
    """The scene stored in a run file goes through the same check."""
    import h5py

    run = small_run(tmp_path / "big.h5")
    scene = {"filament": [{"base": [k, 0.0], "bu": 1.0} for k in range(5000)]}
    with h5py.File(run, "a") as f:
        f.attrs["scene"] = json.dumps(scene)
    code, out, err = call(capsys, "play", run, "--out", tmp_path / "p")
    assert code == 2 and out == ""
    one_line(err, str(run), "5000 [[filament]] tables", str(MAX_FILAMENTS))


# -- damaged run files ----------------------------------------------------------------


def small_run(path: Path, num: int = 5, grid_points: int = 16) -> Path:
    """A complete run file of `num` states written through the RunWriter."""
    from bundling_pde.io.storage import RunWriter
    from bundling_pde.model.base import make_grid
    from bundling_pde.model.factory import make_pde

    scene = Scene.two_filaments(2.0)
    eq = make_pde(scene)
    state = eq.get_initial_state(make_grid(grid_points))
    with RunWriter(path, scene, reduced=eq.reduced) as writer:
        tracker = writer.tracker()
        tracker.initialize(state)
        s = (np.arange(grid_points) + 0.5) / grid_points
        for k in range(num):
            data = state.data.copy()
            data[0] += 0.1 * k * s**2
            tracker.append(data, 0.01 * k)
        assert writer.finish("complete")
    return path


def _replace(name: str, **kwargs):
    def damage(f):
        del f[name]
        f.create_dataset(name, **kwargs)

    return damage


def _group_for_data(f):
    del f["data"]
    f.create_group("data")


def _huge_declared(f):  # chunked, nothing written: HDF5 would fill 20 GB of zeros
    shape = f["data"].shape[1:]
    del f["data"]
    f.create_dataset("data", shape=(10**8, *shape), chunks=(1, *shape), dtype="f8")


def _huge_contiguous(f):
    del f["times"]
    f.create_dataset("times", shape=(10**9,), dtype="f8")


def _dangling_times(f):
    del f["times"]
    f["times"] = h5py.SoftLink("/nowhere")


def _attr(key, value):
    def damage(f):
        f.attrs[key] = json.dumps(value)

    return damage


def _drop_attr(key):
    def damage(f):
        del f.attrs[key]

    return damage


def _wrong_fields(f):
    data = f["data"][...]
    del f["data"]
    f["data"] = np.concatenate([data, data, data], axis=1)


DAMAGES = {
    "2-D times": (_replace("times", data=np.zeros((5, 2))), "'times' has shape (5, 2)"),
    "string times": (_replace("times", data=np.array([b"a"] * 5)), "'times' holds"),
    "scalar times": (_replace("times", data=1.0), "'times' has shape ()"),
    "group data": (_group_for_data, "'data' is a group, not a dataset"),
    "huge data": (_huge_declared, "'data' declares 100000000 entries"),
    "huge times": (_huge_contiguous, "'times' declares 1000000000 entries"),
    "2-D data": (_replace("data", data=np.zeros((5, 32))), "'data' has shape (5, 32)"),
    "string data": (_replace("data", data=np.full((5, 2, 16), b"x")), "'data' holds"),
    "complex data": (_replace("data", data=np.zeros((5, 2, 16), complex)), "holds"),
    "empty times": (_replace("times", data=h5py.Empty("f8")), "'times' has shape None"),
    "bool times": (_replace("times", data=np.ones(5, bool)), "'times' holds bool"),
    "dangling times": (_dangling_times, "'times' cannot be opened"),
    "scene a list": (_attr("scene", [1, 2]), "a scene must be a table"),
    "scene not JSON": (lambda f: f.attrs.__setitem__("scene", "{x"), "is damaged: "),
    "no scene": (_drop_attr("scene"), "not written by bundling_pde"),
    "no format": (_drop_attr("format"), "not written by bundling_pde"),
    "no reduced": (_drop_attr("reduced"), "hold 2 fields"),
    "wrong fields": (_wrong_fields, "hold 6 fields"),
}


@pytest.mark.parametrize("case", list(DAMAGES))
def test_damaged_run_file_named(tmp_path, capsys, case):
    """Each damage: one line "run file F is damaged: <reason>" (or "was not written
    by bundling_pde"), exit 2, never numpy/h5py text or "out of memory"."""
    import h5py

    damage, words = DAMAGES[case]
    run = small_run(tmp_path / "run.h5")
    with h5py.File(run, "a") as f:
        damage(f)
    code, out, err = call(capsys, "play", run, "--out", tmp_path / "p")
    assert code == 2 and out == ""
    line = one_line(err, f"run file {run}", words)
    reason = line.split(str(run), 1)[1]
    assert "memory" not in reason
    assert reason.startswith((" is damaged: ", " was not written by bundling_pde"))
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize(
    "times", [[0.0, 0.01, np.nan, 0.03, 0.04], [0, 0.01, 0.005, 0.03, 0.04]]
)
def test_nan_or_unordered_times_cut_the_run_there(tmp_path, times):
    """NaN or backward times: the states before them are kept, with a warning."""
    import h5py

    from bundling_pde.io.storage import load_run

    run = small_run(tmp_path / "run.h5")
    with h5py.File(run, "a") as f:
        f["times"][...] = times
    stored = load_run(run)
    assert stored.dropped == 3 and list(stored.times) == [0.0, 0.01]


# -- play of a run that finishes meanwhile -------------------------------------------


def test_play_of_a_partial_whose_run_finishes_meanwhile(tmp_path, capsys, monkeypatch):
    """The run finishes (NAME.partial renamed to NAME) after the page is written: the
    ParaView files still come from the same read (they failed with "does not
    exist", exit 2, no JSON). The rename is a hook between the stages."""
    import h5py

    from bundling_pde.io import html_view

    final = small_run(tmp_path / "run.h5", num=7)
    partial = tmp_path / "run.h5.partial"
    final.rename(partial)
    with h5py.File(partial, "a") as f:
        f.attrs["status"] = json.dumps("partial")
    write = html_view.write_page

    def write_then_finish(*args, **kwargs):
        written = write(*args, **kwargs)
        partial.rename(final)  # the run ends: its file takes the final name
        return written

    monkeypatch.setattr(html_view, "write_page", write_then_finish)
    out = tmp_path / "p"
    code, text, err = call(capsys, "play", partial, "--out", out, "--html", "--vtk")
    assert code == 0, err
    result = json.loads(text)
    assert final.exists() and not partial.exists()
    assert result["status"] == "partial" and result["times"]["stored"] == 7
    assert result["vtk_files"] == 7 and result["html_frames"] == 7
    assert (out / "view.html").exists() and (out / "vtk" / "run.h5.pvd").exists()
    assert sorted(p.name for p in (out / "vtk").glob("*.vtp")) == [
        f"run.h5_{k:04d}.vtp" for k in range(7)
    ]
