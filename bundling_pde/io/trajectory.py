"""What every picture of a stored run starts from: the run, its frames and limits.

Shared by :mod:`~bundling_pde.io.playback` (pictures, movie),
:mod:`~bundling_pde.io.html_view` (3D page) and :mod:`~bundling_pde.io.vtk_export`
(ParaView files), which import it and not each other.

.. autosummary::
   :nosignatures:

   open_run
   Trajectory
   as_trajectory
   frame_indices
   limits
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.scene import Scene
from .storage import StoredRun, load_run


def open_run(run_file: str | Path | StoredRun) -> StoredRun:
    """The stored run in `run_file` (a path, or an already loaded run).

    Raises:
        ValueError: if the file is missing, damaged, was not written by
            bundling_pde or holds no stored state
    """
    if isinstance(run_file, StoredRun):
        return run_file
    path = Path(run_file)
    stored = load_run(path)
    if len(stored.times) == 0:
        raise ValueError(f"run file {path} holds no stored states")
    return stored


@dataclass
class Trajectory:
    """What a view needs of a run: scene, times (T,), positions (T, N, 2, n)."""

    scene: Scene
    times: np.ndarray
    positions: np.ndarray
    source: str | None = None

    @property
    def bending_energy(self) -> np.ndarray:
        """:class:`numpy.ndarray`: bending energy, shape (times, N)"""
        from ..model.base import bending_energy

        return np.array([bending_energy(p, self.scene.bases) for p in self.positions])


def as_trajectory(run) -> Trajectory:
    """A run file, a :class:`~bundling_pde.io.storage.StoredRun` or a tuple
    ``(scene, times, positions)`` as a :class:`Trajectory`."""
    if isinstance(run, tuple):
        if len(run) != 3 or not isinstance(run[0], Scene):
            raise TypeError(
                "run must be a run file, a StoredRun or a tuple (scene, times, "
                f"positions), got a tuple of {len(run)} items"
            )
        scene, times, positions = run
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float)
        nf = scene.num_filaments
        if positions.ndim != 4 or positions.shape[1:3] != (nf, 2):
            raise ValueError(
                f"positions must have shape (times, {nf}, 2, n), got {positions.shape}"
            )
        if times.shape != (len(positions),) or len(times) == 0:
            raise ValueError(
                f"times must have one entry per stored state ({len(positions)}), got "
                f"shape {times.shape}"
            )
        return Trajectory(scene, times, positions)
    stored = open_run(run)
    source = None if stored.path is None else str(stored.path)
    return Trajectory(stored.scene, stored.times, stored.positions, source)


def frame_indices(run, max_frames: int, spacing: str = "change") -> np.ndarray:
    """Indices of the stored states shown in a movie or page (first and last in).

    ``"time"`` spreads them evenly in time; ``"change"`` evenly in the accumulated
    change of shape (sum of the rms displacement between stored states), topped up
    with evenly timed states, so a run that settles early still shows its motion.

    Args:
        run: anything with ``times`` (T,) and ``positions`` (T, N, 2, n)
        max_frames (int): largest number of frames
        spacing (str): ``"change"`` or ``"time"``
    """
    num = len(run.times)
    if spacing not in ("change", "time"):
        raise ValueError(f"spacing must be 'change' or 'time', got {spacing!r}")
    count = min(num, max_frames)

    def evenly(m):
        return np.unique(np.linspace(0, num - 1, m).round().astype(int))

    if spacing == "time" or num < 2:
        return evenly(count)
    steps = np.sqrt(np.mean(np.diff(run.positions, axis=0) ** 2, axis=(1, 2, 3)))
    progress = np.concatenate([[0], np.cumsum(steps)])
    if progress[-1] == 0:
        return evenly(count)
    targets = np.linspace(0, progress[-1], count)
    picks = np.unique(np.searchsorted(progress, targets).clip(0, num - 1))
    for m in range(count - len(picks), num + 1):  # top up with evenly timed states
        both = np.union1d(picks, evenly(m))
        if len(both) >= count:
            added = np.setdiff1d(both, picks)
            excess = len(both) - count  # drop that many of the added, spread out
            drop = added[np.linspace(0, len(added) - 1, excess).round().astype(int)]
            return np.setdiff1d(both, drop[:excess]) if excess else both
    return picks


def limits(positions: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Square x and y limits holding every filament at every time."""
    x, y = positions[..., 0, :], positions[..., 1, :]
    cx, cy = (x.max() + x.min()) / 2, (y.max() + y.min()) / 2
    half = 0.55 * max(x.max() - x.min(), y.max() - y.min(), 1e-3)
    return (cx - half, cx + half), (cy - half, cy + half)
