"""Shared fixtures: a random generator, a log-log slope helper, the repository root,
the default scene copied into a test's folder, the command line called in-process with
its one stderr line, a scene's kernels compiled before a timed or signalled run, waits
for a child's run file and its stored states, figure clean-up, and py-pde's ``slow`` marker convention
(``--runslow`` runs the tests marked slow)."""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parents[1]
"""Path: the repository (scenes/, scripts/, bundling_pde/), wherever a test module sits"""
SCENE = ROOT / "scenes" / "two_filaments.toml"
"""Path: the default scene (two filaments, Bu = 30)"""


def pytest_addoption(parser):
    parser.addoption(
        "--runslow", action="store_true", default=False, help="also run slow tests"
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip_slow = pytest.mark.skip(reason="slow: run with --runslow (make test does)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip_slow)


def slope(x, y) -> float:
    """Least-squares slope of log(y) against log(x)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


@pytest.fixture
def rng():
    return np.random.default_rng(1)


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure a test opened."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.fixture
def scene(tmp_path) -> Path:
    """The default scene, copied into the test's folder (so that it may be damaged)."""
    path = tmp_path / "scene.toml"
    shutil.copy(SCENE, path)
    return path


def call(capsys, *args) -> tuple[int, str, str]:
    """``bundling-pde args`` in this process: (exit status, stdout, stderr)."""
    from bundling_pde import cli

    code = cli.main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str, *words: str) -> str:
    """The single stderr line, which must contain `words` and no traceback."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def wait_for(
    path: Path, proc: subprocess.Popen, timeout: float = 90.0, *, settle: float = 0.0
) -> None:
    """Wait until `path` exists (the run of `proc` is stepping), then `settle` seconds
    more (some steps and stored states)."""
    start = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < timeout, f"{path} never appeared"
        time.sleep(0.05)
    time.sleep(settle)


def compiled_before(scene) -> None:
    """A few steps of `scene` (a :class:`~bundling_pde.model.scene.Scene` or a scene
    file) in this process: the kernels of its runs are then in the disk cache, so a
    run under a wall-time budget or a signal, here or in a child, compiles nothing
    (a run that compiles also notes it on stderr)."""
    from bundling_pde.model.scene import Scene
    from bundling_pde.solve.scene import solve_scene

    if not isinstance(scene, Scene):
        scene = Scene.from_file(scene)
    solve_scene(scene, 1.0, grid_points=16, max_steps=3)


def stored_states(path: Path) -> int:
    """The states a run has stored in `path` so far (0 while it cannot be read)."""
    import h5py

    try:
        with h5py.File(path, "r") as reader:
            return len(reader["times"])
    except (OSError, KeyError, RuntimeError):  # not created yet, or half written
        return 0


def wait_for_states(path: Path, proc: subprocess.Popen, count: int) -> None:
    """Wait until the run of `proc` has stored `count` states in `path`: a marker of
    its accepted steps, however long it took to start (compiling kernels not in the
    disk cache); bounded, failing with the run's output if it ended."""
    for _ in range(6000):
        if stored_states(path) >= count:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"{path}: fewer than {count} states stored")
