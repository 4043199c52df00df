"""HDF5 runs that carry their scene, written safely and loaded back as scene plus trajectory.

A run file has the layout of py-pde's :class:`~pde.storage.FileStorage` (datasets
``times`` and ``data``, JSON attributes), so py-pde reads it too; its attributes hold
the scene (in scene-file form), whether the reduced ring equation was solved, the
format name and the run's ``status``, so :func:`load_run` rebuilds the PDE and every
filament's positions.

Writing never loses data (:class:`RunWriter`):

- the run goes to a temporary file beside the target (``NAME.partial``), scene and
  format first, so any file that exists is a playable run; every stored state is
  flushed and the file closed between states;
- a lock file ``NAME.lock``, created exclusively, refuses a second writer of the
  same target while the first runs;
- only at the end is the temporary file renamed over the target (atomically, with
  :func:`os.replace`): a complete run (``status = "complete"``) or one ended early by
  a signal or a wall-time budget (``"interrupted"``, holding the states reached). A
  run that fails with an error leaves the target as it was.

.. autosummary::
   :nosignatures:

   RunWriter
   RunFileTracker
   load_run
   StoredRun
   run_storage
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pde import FileStorage
from pde.trackers.base import TrackerBase

from ..model.factory import make_pde
from ..model.scene import Scene

FORMAT = "bundling_pde.run/1"
"""str: identifies files written by :class:`RunWriter` and :func:`run_storage`"""
STATUSES = ("partial", "complete", "interrupted")
"""tuple: values of a run file's ``status``: still being written (or the writer
died), reached its end, ended early on request"""


def _attr(value) -> str:
    return json.dumps(value)


class RunFileTracker(TrackerBase):
    """py-pde tracker writing states into a run file, flushed and closed per state.

    HDF5's own file locking is off for the writer (:class:`RunWriter`'s lock file
    keeps writers apart), so a reader holding the file open, e.g. ``bundling-pde
    play NAME.partial`` during the run, cannot make the run fail.

    Args:
        path: the HDF5 file (created by :meth:`initialize`, truncated)
        info (dict): attributes written first (scene, format, ...)
        interrupts: when to store (a number is a simulation-time interval)
    """

    name = "bundling_run_file"

    def __init__(self, path: str | Path, info: dict, interrupts=0.05):
        super().__init__(interrupts=interrupts)
        self.path = Path(path)
        self.info = dict(info)
        self.count = 0
        self.last_time = -np.inf

    def initialize(self, field, info=None) -> float:
        """Create the file: attributes and empty datasets, before any state."""
        import h5py
        import pde

        with h5py.File(self.path, "w", locking=False) as f:
            attrs = self.info | {
                "status": "partial",
                "package_version": pde.__version__,
                "field_attributes": field.attributes_serialized,
            }
            for key, value in attrs.items():
                f.attrs[key] = _attr(value)
            shape = field.data.shape
            opts = {"chunks": (1, *shape), "compression": "gzip"}
            f.create_dataset(
                "times", shape=(0,), maxshape=(None,), chunks=(1,), dtype="f8"
            )
            f.create_dataset(
                "data",
                shape=(0, *shape),
                maxshape=(None, *shape),
                dtype=field.data.dtype,
                **opts,
            )
        return super().initialize(field, info)

    def handle(self, field, t: float) -> None:
        """Append the state `field` at time `t` (data first, then its time)."""
        self.append(field.data, t)

    def append(self, data: np.ndarray, t: float) -> None:
        """Append one state; the file is consistent again when this returns."""
        import h5py

        with h5py.File(self.path, "a", locking=False) as f:
            k = self.count
            f["data"].resize(k + 1, axis=0)
            f["data"][k] = data
            f["times"].resize(k + 1, axis=0)
            f["times"][k] = t
            f.flush()
        self.count += 1
        self.last_time = float(t)

    def set_status(self, status: str, **extra) -> None:
        """Record the run's `status` (one of :data:`STATUSES`) and further attributes."""
        import h5py

        if status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {status!r}")
        with h5py.File(self.path, "a", locking=False) as f:
            f.attrs["status"] = _attr(status)
            for key, value in extra.items():
                f.attrs[key] = _attr(value)
            f.flush()


def _lock_owner_alive(lock: Path) -> bool:
    """Whether the process named in `lock` still runs (False if unreadable)."""
    try:
        pid = int(lock.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _check_parent(path: Path) -> None:
    """Raise NotADirectoryError if a component above `path` is not a folder."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise NotADirectoryError(
                    errno.ENOTDIR, f"{parent} is a file, not a folder", str(path)
                )
            return


class RunWriter:
    """Write a run to `path` without ever losing data (see the module docstring).

    Use as a context manager around the solve; :meth:`tracker` gives the py-pde
    tracker that stores states, :meth:`finish` puts the run in place. Leaving the
    context without :meth:`finish` (an error) removes the temporary file and keeps
    whatever was at `path`.

    Args:
        path: the run file to write
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene being solved
        reduced (bool): whether the state is the reduced ring (filament 1 only)
        overwrite (bool): replace an existing `path` (otherwise FileExistsError)
        protect: files that must never be replaced (e.g. the scene file), even
            with `overwrite`

    Raises:
        FileExistsError: `path` exists and `overwrite` is False, or another run
            holds its lock
        ValueError: `path` is one of the `protect` files
        OSError: `path` is a folder, under a file, or cannot be written
    """

    def __init__(
        self,
        path: str | Path,
        scene: Scene,
        *,
        reduced: bool,
        overwrite: bool = True,
        protect=(),
    ):
        self.path = Path(path)
        self.info = {
            "format": FORMAT,
            "scene": scene.to_dict(),
            "reduced": bool(reduced),
        }
        self.overwrite = overwrite
        self.protect = [Path(p) for p in protect]
        self.temp = self.path.with_name(self.path.name + ".partial")
        self.lock = self.path.with_name(self.path.name + ".lock")
        self._tracker: RunFileTracker | None = None
        self._locked = False
        self.status: str | None = None

    def check(self) -> None:
        """Raise if `path` may not be written (see the class docstring)."""
        path = self.path
        for other in self.protect:
            same = path.resolve() == other.resolve()
            with contextlib.suppress(OSError):
                same = same or os.path.samefile(path, other)
            if same:
                raise ValueError(
                    f"--out {path} is the scene file {other}: refusing to overwrite "
                    "it (even with --force)"
                )
        _check_parent(path)
        if path.is_dir():
            raise IsADirectoryError(
                errno.EISDIR, "is a folder; give a file name for the run", str(path)
            )
        if path.exists() and not self.overwrite:
            raise FileExistsError(
                errno.EEXIST, "exists; give --force to replace it", str(path)
            )

    def __enter__(self) -> RunWriter:
        self.check()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._acquire_lock()
        except FileExistsError:
            raise
        except OSError as err:
            raise OSError(
                err.errno,
                f"cannot be written ({err.strerror or err}: {err.filename})",
                str(self.path),
            ) from None
        try:
            self.temp.unlink(missing_ok=True)  # left by a writer that died
        except BaseException:
            self._release_lock()
            raise
        return self

    def _acquire_lock(self) -> None:
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                if _lock_owner_alive(self.lock):
                    raise FileExistsError(
                        errno.EEXIST,
                        f"is being written by another run (lock file {self.lock})",
                        str(self.path),
                    ) from None
                self.lock.unlink(missing_ok=True)  # stale: its writer died
                continue
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            self._locked = True
            return
        raise FileExistsError(errno.EEXIST, "lock could not be taken", str(self.lock))

    def _release_lock(self) -> None:
        if self._locked:
            self.lock.unlink(missing_ok=True)
            self._locked = False

    def tracker(self, interval=0.05) -> RunFileTracker:
        """The py-pde tracker storing states into the temporary file."""
        self._tracker = RunFileTracker(self.temp, self.info, interval)
        return self._tracker

    def finish(self, status: str, field=None, t: float | None = None, **extra) -> bool:
        """Put the run in place: store the final `field` at `t` if it is newer than
        the last stored state, record `status`, rename the file over `path`.

        Returns:
            bool: whether a file was written (False when no state was stored)
        """
        tracker = self._tracker
        if tracker is None or not self.temp.exists():
            return False
        if field is not None and t is not None:
            if t > tracker.last_time + 1e-12 * max(1.0, abs(t)):
                tracker.append(field.data, t)
        if tracker.count == 0:
            return False
        tracker.set_status(status, **extra)
        with open(self.temp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(self.temp, self.path)
        with contextlib.suppress(OSError):  # make the rename durable
            dir_fd = os.open(self.path.parent, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
        self.status = status
        return True

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            with contextlib.suppress(OSError):
                self.temp.unlink(missing_ok=True)  # only left when not finished
        finally:
            self._release_lock()


def run_storage(path: str | Path, scene: Scene, *, reduced: bool) -> FileStorage:
    """A plain py-pde FileStorage at `path` that records `scene` alongside the states.

    Writes in place (no temporary file, no lock); :class:`RunWriter` is the safe way
    and what :func:`~bundling_pde.solve.scene.solve_scene` uses.

    Args:
        path: the HDF5 file to write (truncated on first write)
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene being solved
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
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene of the run
        eq: the PDE that was solved (full or reduced)
        times (:class:`numpy.ndarray`): the stored times
        positions (:class:`numpy.ndarray`): shape (times, N, 2, n)
        storage (:class:`~pde.storage.FileStorage`): the underlying py-pde storage
        status (str): ``"complete"``, ``"interrupted"`` (ended early on request)
            or ``"partial"`` (its writer died); files without a status count as
            complete
    """

    scene: Scene
    eq: object
    times: np.ndarray
    positions: np.ndarray
    storage: FileStorage
    status: str = "complete"

    @property
    def bending_energy(self) -> np.ndarray:
        """:class:`numpy.ndarray`: bending energy, shape (times, N)"""
        from ..model.base import bending_energy

        return np.array([bending_energy(p, self.scene.bases) for p in self.positions])

    @property
    def arclength(self) -> np.ndarray:
        """:class:`numpy.ndarray`: the grid points s_i"""
        n = self.positions.shape[-1]
        return (np.arange(n) + 0.5) / n


def _check_run_file(path: Path) -> tuple[int, str]:
    """Raise ValueError unless `path` is a readable run file of bundling_pde.

    Checked with h5py before py-pde opens the file, since py-pde's FileStorage logs
    a warning before failing on some foreign HDF5 files (the command line's error
    stays one line).

    Returns:
        the number of complete stored states and the run's status
    """
    import h5py

    if path.is_dir():
        raise ValueError(f"run file {path} is a folder, not an HDF5 run file")
    if not path.exists():
        raise ValueError(f"run file {path} does not exist")
    try:
        is_hdf5 = h5py.is_hdf5(path)
    except OSError as err:
        raise ValueError(f"run file {path} cannot be read ({err})") from None
    if not is_hdf5:
        raise ValueError(f"run file {path} is not an HDF5 file")
    try:
        with h5py.File(path, "r") as f:
            try:
                fmt = json.loads(f.attrs.get("format", "null"))
            except (TypeError, ValueError):
                fmt = None
            if fmt != FORMAT or "times" not in f or "data" not in f:
                raise ValueError(f"run file {path} was not written by bundling_pde")
            try:
                status = json.loads(f.attrs.get("status", '"complete"'))
            except (TypeError, ValueError):
                status = "partial"
            count = min(len(f["times"]), len(f["data"]))
    except OSError as err:
        raise ValueError(
            f"run file {path} is damaged or truncated (HDF5: {err})"
        ) from None
    return count, status if status in STATUSES else "partial"


def load_run(path: str | Path) -> StoredRun:
    """Load a run written by :class:`RunWriter` or :func:`run_storage`.

    Partial files (interrupted, or whose writer died) load with the states that
    were completely written.

    Raises:
        ValueError: if the file is missing, damaged or was not written by
            bundling_pde
    """
    path = Path(path)
    count, status = _check_run_file(path)
    try:
        storage = FileStorage(path, write_mode="readonly")
        info = storage.info
        if info.get("format") != FORMAT or "scene" not in info:
            raise ValueError(f"run file {path} was not written by bundling_pde")
        scene = Scene.from_dict(info["scene"])
        eq = make_pde(scene, reduce=bool(info.get("reduced")))
        times = np.array(storage.times[:count], dtype=float)
        positions = np.array([eq.filament_positions(storage[i]) for i in range(count)])
    except ValueError as err:
        if str(err).startswith("run file"):
            raise
        raise ValueError(f"run file {path} is damaged: {err}") from None
    except (OSError, KeyError, IndexError, TypeError, RuntimeError) as err:
        raise ValueError(
            f"run file {path} is damaged or truncated ({type(err).__name__}: {err})"
        ) from None
    if count:  # drop states that were not finished (non-finite or out of order)
        ok = np.isfinite(times) & np.all(np.isfinite(positions), axis=(1, 2, 3))
        ok[1:] &= np.diff(times) > 0
        bad = np.flatnonzero(~ok)
        count = int(bad[0]) if bad.size else count
        times, positions = times[:count], positions[:count]
    n = int(storage.data.shape[-1])
    positions = positions.reshape(count, scene.num_filaments, 2, n)
    return StoredRun(scene, eq, times, positions, storage, status)
