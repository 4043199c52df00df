"""HDF5 runs that carry their scene, loaded back as scene plus trajectory.

A run is written with py-pde's :class:`~pde.storage.FileStorage`; its ``info`` holds
the scene (in scene-file form), whether the reduced ring equation was solved, and the
package version, so :func:`load_run` rebuilds the PDE and every filament's positions.

.. autosummary::
   :nosignatures:

   run_storage
   load_run
   StoredRun
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pde import FileStorage

from .factory import make_pde
from .scene import Scene

FORMAT = "bundling_pde.run/1"
"""str: identifies files written by :func:`run_storage`"""


def run_storage(path: str | Path, scene: Scene, *, reduced: bool) -> FileStorage:
    """A py-pde FileStorage at `path` that records `scene` alongside the states.

    Args:
        path: the HDF5 file to write (truncated on first write)
        scene (:class:`~bundling_pde.scene.Scene`): the scene being solved
        reduced (bool): whether the state is the reduced ring (filament 1 only)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = {"format": FORMAT, "scene": scene.to_dict(), "reduced": bool(reduced)}
    return FileStorage(path, info=info, write_mode="truncate_once")


@dataclass
class StoredRun:
    """A stored run: its scene, the PDE, times and every filament's positions.

    Attributes:
        scene (:class:`~bundling_pde.scene.Scene`): the scene of the run
        eq: the PDE that was solved (full or reduced)
        times (:class:`numpy.ndarray`): the stored times
        positions (:class:`numpy.ndarray`): shape (times, N, 2, n)
        storage (:class:`~pde.storage.FileStorage`): the underlying py-pde storage
    """

    scene: Scene
    eq: object
    times: np.ndarray
    positions: np.ndarray
    storage: FileStorage

    @property
    def bending_energy(self) -> np.ndarray:
        """:class:`numpy.ndarray`: bending energy, shape (times, N)"""
        from .model import bending_energy

        return np.array([bending_energy(p, self.scene.bases) for p in self.positions])

    @property
    def arclength(self) -> np.ndarray:
        """:class:`numpy.ndarray`: the grid points s_i"""
        n = self.positions.shape[-1]
        return (np.arange(n) + 0.5) / n


def _check_run_file(path: Path) -> None:
    """Raise ValueError unless `path` is an HDF5 run file of bundling_pde.

    Checked with h5py before py-pde opens the file, since py-pde's FileStorage logs
    a warning before failing on some foreign HDF5 files (the command line's error
    stays one line).
    """
    import h5py

    if not path.is_file():
        raise ValueError(f"run file {path} does not exist")
    if not h5py.is_hdf5(path):
        raise ValueError(f"run file {path} is not an HDF5 file")
    with h5py.File(path, "r") as f:
        try:
            fmt = json.loads(f.attrs.get("format", "null"))
        except (TypeError, ValueError):
            fmt = None
        if fmt != FORMAT or "times" not in f or "data" not in f:
            raise ValueError(f"run file {path} was not written by bundling_pde")


def load_run(path: str | Path) -> StoredRun:
    """Load a run written through :func:`run_storage` (e.g. by ``bundling-pde run``).

    Raises:
        ValueError: if the file is missing or was not written by bundling_pde
    """
    path = Path(path)
    _check_run_file(path)
    storage = FileStorage(path, write_mode="read_only")
    info = storage.info
    if info.get("format") != FORMAT or "scene" not in info:
        raise ValueError(f"run file {path} was not written by bundling_pde")
    scene = Scene.from_dict(info["scene"])
    eq = make_pde(scene, reduce=bool(info.get("reduced")))
    positions = np.array([eq.filament_positions(field) for field in storage])
    return StoredRun(scene, eq, np.array(storage.times), positions, storage)
