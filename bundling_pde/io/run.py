"""From a scene to a solved run: pick the PDE the scene needs, solve, summarise.

The PDE comes from :func:`~bundling_pde.model.factory.make_pde` (re-exported here), which
leaves out what a scene does not need.

.. autosummary::
   :nosignatures:

   make_pde
   solve_scene
   steady_state
   summarize
   check_grid_points
   estimate_memory
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.diagnostics import describe_state, validity
from ..model.base import make_grid
from ..model.factory import DEFAULT_GRID_POINTS, make_pde
from ..model.scene import Scene
from ..numerics import rosenbrock as _solver  # noqa: F401  (registers solver="rosenbrock")
from ..numerics.interrupt import StepMonitor, StopTracker
from .storage import RunWriter
from .trackers import BendingEnergyTracker, DistanceTracker, SteadyStateTracker

_logger = logging.getLogger(__name__)

MAX_GRID_POINTS = 2048
r"""int: largest number of grid points. The round-off floor of the computed bending
rate is about :math:`16\,\epsilon_{\rm mach} n^4 |\mathbf r|`: 0.06 for a unit
displacement at n = 2048 (steady-state tolerances are raised to four times it,
0.25), and at :math:`n = (16 \epsilon_{\rm mach})^{-1/4} = 4096` it equals the rate
itself; finer grids give round-off, not accuracy"""
MIN_GRID_POINTS = 8
"""int: smallest number of grid points (two four-point end closures)"""


def _is_real(value) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool
    )


def _positive(name: str, value, *, allow_none: bool = False) -> None:
    """Raise TypeError / ValueError unless `value` is a positive finite number."""
    if value is None and allow_none:
        return
    if not _is_real(value):
        raise TypeError(f"{name} must be a positive number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def check_grid_points(grid_points) -> int:
    """Return `grid_points` as an int; TypeError / ValueError naming the range.

    Args:
        grid_points: an integer in [MIN_GRID_POINTS, MAX_GRID_POINTS]
    """
    if not (
        isinstance(grid_points, int | np.integer) and not isinstance(grid_points, bool)
    ):
        raise TypeError(f"grid_points must be an integer, got {grid_points!r}")
    if not MIN_GRID_POINTS <= grid_points <= MAX_GRID_POINTS:
        raise ValueError(
            f"grid_points must lie in [{MIN_GRID_POINTS}, {MAX_GRID_POINTS}], got "
            f"{grid_points} (the round-off of the fourth difference, 16 eps n^4, is "
            f"{16 * 2.0**-52 * MAX_GRID_POINTS**4:.2g} at n = {MAX_GRID_POINTS} and "
            "grows as n^4, swamping the bending rate)"
        )
    return int(grid_points)


def estimate_memory(scene: Scene, grid_points: int, *, reduced: bool) -> int:
    """Bytes a solve of `scene` on `grid_points` needs, estimated from its unknowns.

    Per unknown: the sparse Jacobian (about 6 entries per filament it couples to,
    held in up to four copies of 16 bytes per entry while it is assembled and
    converted), the banded LU (about 21 rows of 8 bytes per coupled filament, the
    bandwidth being about 14 per filament) and some 20 work vectors; plus a
    quarter and 64 MiB of margin (measured peaks: README, "Faults").
    """
    coupled = 1 if reduced else scene.num_filaments
    unknowns = 2 * grid_points * (1 if reduced else scene.num_filaments)
    per_unknown = 64 * 6 * coupled + 2 * 8 * 21 * coupled + 160
    return int(1.25 * unknowns * per_unknown) + 64 * 2**20  # margin, fixed costs


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (MemAvailable), if known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(scene: Scene, grid_points: int, *, reduced: bool) -> None:
    """Raise MemoryError (before allocating) when a solve will not fit in memory."""
    need = estimate_memory(scene, grid_points, reduced=reduced)
    have = available_memory()
    if have is not None and need > have:
        raise MemoryError(
            f"grid_points = {grid_points} with {scene.num_filaments} filament(s) needs "
            f"about {need / 2**30:.3g} GiB, but {have / 2**30:.3g} GiB are available"
        )


@dataclass
class Run:
    """Result of :func:`solve_scene`.

    Attributes:
        scene: the scene
        eq: the PDE solved
        state: final state (of the PDE solved; `positions` has every filament)
        t: final time (the time reached, also when the run was stopped early)
        energy (:class:`BendingEnergyTracker`): bending energy over time
        distance (:class:`DistanceTracker`): minimum distance over time
        steady (:class:`SteadyStateTracker` or None): steady-state detection
        info (dict): py-pde's diagnostics
        stop_reason (str or None): why the run ended early (``"SIGINT"``,
            ``"SIGTERM"``, ``"max_wall"``); `None` when it ran to its end
        storage_path (Path or None): the run file written
        error (dict or None): the error block of the final state
            (:mod:`~bundling_pde.analysis.errors`), with ``error=True``
    """

    scene: Scene
    eq: Any
    state: Any
    t: float
    energy: BendingEnergyTracker
    distance: DistanceTracker
    steady: SteadyStateTracker | None
    info: dict = field(default_factory=dict)
    stop_reason: str | None = None
    storage_path: Path | None = None
    error: dict | None = None

    @property
    def interrupted(self) -> bool:
        """bool: whether the run was ended early on request (signal, wall time)"""
        return self.stop_reason is not None

    @property
    def positions(self) -> np.ndarray:
        """:class:`numpy.ndarray`: final positions of every filament, (N, 2, n)"""
        return self.eq.filament_positions(self.state)

    def summary(self) -> dict[str, Any]:
        """The JSON summary of the final state (see :func:`summarize`), with ``t``,
        ``min_distance_run`` (smallest distance at any tracked time; `None` for one
        filament), ``interrupted`` and ``stop_reason``."""
        out = summarize(self.eq, self.state)
        out["t"] = self.t
        run_min = min(
            self.distance.minimum,
            math.inf if out["min_distance"] is None else out["min_distance"],
        )
        out["min_distance_run"] = run_min if math.isfinite(run_min) else None
        out["interrupted"] = self.interrupted
        out["stop_reason"] = self.stop_reason
        if self.error is not None:
            out["error"] = self.error
        return out


def solve_scene(
    scene: Scene,
    t_end: float,
    *,
    grid_points: int = DEFAULT_GRID_POINTS,
    state=None,
    reduce: bool | None = None,
    solver: str = "rosenbrock",
    backend: str = "numpy",
    interval: float = 0.05,
    steady_tol: float | None = None,
    storage_path=None,
    overwrite: bool = True,
    protect=(),
    progress: bool = False,
    trackers: list | None = None,
    eq=None,
    max_wall: float | None = None,
    monitor: StepMonitor | None = None,
    error: bool | int = False,
    **solver_kwargs,
) -> Run:
    """Solve `scene` from the straight start (or `state`) until `t_end`.

    A run can end early on request, cleanly at its next step: after `max_wall`
    seconds, or when `monitor` is asked to stop (e.g. by SIGINT / SIGTERM inside
    :meth:`~bundling_pde.numerics.interrupt.StepMonitor.catch_signals`). It then returns
    normally with ``run.stop_reason`` set and ``run.t`` the time reached, and its
    run file holds the states reached (status ``"interrupted"``).

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene
        t_end (float): final time (units of the bending time T_b)
        grid_points (int): number of points along the arclength, in
            [MIN_GRID_POINTS, MAX_GRID_POINTS]
        state: initial state (default: straight filaments)
        reduce (bool or None): see :func:`make_pde`
        solver (str): any py-pde solver name; ``"rosenbrock"`` is ours
        backend (str): ``"numpy"`` or ``"numba"`` for the right-hand side
        interval (float): simulation-time interval of the trackers and storage
        steady_tol (float or None): stop once max |dr/dt| falls below this
        storage_path: write the trajectory to this HDF5 file (safely, see
            :class:`~bundling_pde.io.storage.RunWriter`)
        overwrite (bool): replace an existing `storage_path` (else FileExistsError)
        protect: files `storage_path` must never replace (e.g. the scene file)
        progress (bool): show a progress bar (moved at every step with our solver)
        trackers (list): further py-pde trackers
        eq: solve this PDE instead of ``make_pde(scene)`` (e.g. a
            :class:`~bundling_pde.model.protocols.ProtocolPDE`)
        max_wall (float or None): wall-clock budget in seconds
        monitor (:class:`~bundling_pde.numerics.interrupt.StepMonitor` or None): watches
            the steps (stop requests, progress); made from `max_wall` if omitted
        error (bool or int): also estimate the error of the final state
            (``run.error``, the summary's ``"error"`` block, see
            :mod:`~bundling_pde.analysis.errors`): `True` or 2 from a second grid, 3
            from three grids (observed order); a transient run is solved again on
            the other grids and at a tenth of `rtol`, a steady state by Newton
        **solver_kwargs: passed to the solver (e.g. ``rtol``, ``atol``, ``dt``)

    Raises:
        TypeError, ValueError: a parameter out of its range (named)
        MemoryError: the run would not fit in memory (checked before allocating)
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    _positive("t_end", t_end)
    _positive("interval", interval)
    _positive("steady_tol", steady_tol, allow_none=True)
    _positive("max_wall", max_wall, allow_none=True)
    if backend not in ("numpy", "numba", "auto"):
        raise ValueError(f"backend must be 'numpy' or 'numba', got {backend!r}")
    if not isinstance(solver, str):
        raise TypeError(f"solver must be a py-pde solver name, got {solver!r}")
    if monitor is not None and max_wall is not None:
        raise ValueError("give max_wall or monitor (with its own max_wall), not both")
    grids = _error_grids(error, state)
    again = dict(solver_kwargs, reduce=reduce, solver=solver, backend=backend, eq=eq)
    if eq is None:
        eq = make_pde(scene, reduce=reduce)
    if state is None:
        grid_points = check_grid_points(grid_points)
        check_memory(scene, grid_points, reduced=eq.reduced)
        state = eq.get_initial_state(make_grid(grid_points))
    if monitor is None:
        monitor = StepMonitor(max_wall=max_wall)
    monitor.t_end = float(t_end)
    energy = BendingEnergyTracker(eq, interval)
    distance = DistanceTracker(eq, interval)
    tracker_list: list = [energy, distance]
    steady = None
    if steady_tol is not None:
        steady = SteadyStateTracker(eq, interval, tol=steady_tol)
        tracker_list.append(steady)
    bar = None
    if progress:
        if solver == "rosenbrock":
            bar = _ProgressBar(float(t_end))
            monitor.progress = bar
        else:
            tracker_list.append("progress")
    if solver == "rosenbrock":
        solver_kwargs["step_monitor"] = monitor
    else:
        tracker_list.append(StopTracker(monitor, min(interval, 0.01 * t_end)))
    tracker_list.extend(trackers or [])
    dt = solver_kwargs.pop("dt", 1e-6)
    writer = None
    if storage_path is not None:
        writer = RunWriter(
            storage_path,
            scene,
            reduced=eq.reduced,
            overwrite=overwrite,
            protect=protect,
        )
    with writer if writer is not None else contextlib.nullcontext():
        if writer is not None:
            tracker_list.append(writer.tracker(interval))
        monitor.start()
        quiet = _QuietStop(monitor)
        logging.getLogger("pde.solvers.controller").addFilter(quiet)
        try:
            result, info = eq.solve(
                state,
                t_end,
                dt=dt,
                solver=solver,
                backend=backend,
                tracker=tracker_list,
                ret_info=True,
                **solver_kwargs,
            )
        finally:
            logging.getLogger("pde.solvers.controller").removeFilter(quiet)
            if bar is not None:
                bar.close()
        t_final = float(info.get("controller", {}).get("t_final", t_end))
        t_final = float(info.get("solver", {}).get("t_stopped", t_final))
        reason = monitor.reason
        if writer is not None:
            status = "complete" if reason is None else "interrupted"
            extra = {"t_reached": t_final, "stop_reason": reason}
            writer.finish(status, result, t_final, **extra)
    if reason is not None:
        _logger.info("run stopped at t = %g (%s)", t_final, reason)
    path = Path(storage_path) if writer is not None and writer.status else None
    run = Run(scene, eq, result, t_final, energy, distance, steady, info, reason, path)
    if grids:
        run.error = _run_error(run, grids, dict(again, interval=interval, t_end=t_end))
    return run


def _error_grids(error, state) -> int:
    """Number of grids of an error estimate (0: none); ValueError if out of range."""
    if error is False or error is None or error == 0:
        return 0
    if error is True:
        return 2
    if not isinstance(error, int) or error not in (2, 3):
        raise ValueError(f"error must be True, False, 2 or 3 (grids), got {error!r}")
    if state is not None:
        raise ValueError(
            "error: the estimate solves again from the straight start; give no state"
        )
    return int(error)


def _run_error(run: Run, grids: int, options: dict) -> dict:
    """The error block of `run` (:mod:`~bundling_pde.analysis.errors`): Newton on the
    other grids for a steady state, the same run again for a transient one."""
    from ..analysis import errors

    if run.interrupted:
        n = run.state.data.shape[-1]
        return errors.no_estimate([n], f"run stopped early ({run.stop_reason})")
    if run.steady is not None and run.steady.reached:
        return errors.steady_error(run.eq, run.state, grids=grids)
    t_end = options.pop("t_end")
    rtol = options.pop("rtol", 1e-4)
    atol = options.pop("atol", rtol / 100)

    def solve(n: int, tol: float):
        factor = tol / rtol
        again = solve_scene(
            run.scene, t_end, grid_points=n, rtol=tol, atol=atol * factor, **options
        )
        return again.state

    return errors.transient_error(run.eq, run.state, solve, grids=grids, rtol=rtol)


class _QuietStop(logging.Filter):
    """Drop py-pde's tracker-time warning after a stop inside a step (py-pde then
    counts the interrupted step's time as tracker time)."""

    def __init__(self, monitor: StepMonitor):
        super().__init__()
        self.monitor = monitor

    def filter(self, record: logging.LogRecord) -> bool:
        stopped = self.monitor.reason is not None
        return not (stopped and record.getMessage().startswith("Spent more time"))


class _ProgressBar:
    """A tqdm bar over simulation time, moved from the solver's steps."""

    def __init__(self, t_end: float):
        from tqdm.auto import tqdm

        self.bar = tqdm(
            total=t_end,
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| t = {n:.3g}/{total:g} [{elapsed}<{remaining}"
            "{postfix}]",
        )

    def __call__(self, t: float, dt: float, steps: int) -> None:
        self.bar.n = min(t, self.bar.total)
        self.bar.set_postfix_str(f"dt={dt:.2g} steps={steps}", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def steady_state(
    scene: Scene,
    *,
    grid_points: int = DEFAULT_GRID_POINTS,
    t_max: float = 50.0,
    tol: float = 1e-5,
    **kwargs,
) -> Run:
    """The steady state reached by time stepping from the straight start.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene
        grid_points (int): number of points along the arclength
        t_max (float): give up (the run's `steady.reached` stays False) after this
        tol (float): residual max |dr/dt| of a steady state
        **kwargs: passed to :func:`solve_scene`
    """
    _positive("t_max", t_max)
    _positive("tol", tol)
    kwargs.setdefault("interval", 0.25)
    return solve_scene(scene, t_max, grid_points=grid_points, steady_tol=tol, **kwargs)


def summarize(eq, state) -> dict[str, Any]:
    """JSON-ready summary of a state: the keys of
    :func:`~bundling_pde.analysis.diagnostics.describe_state`, ``residual`` (max |dr/dt|),
    ``validity`` (:func:`~bundling_pde.analysis.diagnostics.validity`) and
    ``hydrodynamics_model``. The model error (local against nonlocal) is part of the
    error estimate (``error=True``, :mod:`~bundling_pde.analysis.errors`).
    """
    pos = eq.filament_positions(state)
    out = describe_state(pos, eq.bending_energy(state))
    out["residual"] = float(np.abs(eq.evolution_rate(state, 0).data).max())
    out["validity"] = validity(pos, eq.scene.eps_a, eq.scene.eps_h)
    out["hydrodynamics_model"] = eq.scene.hydrodynamics_model
    return out


NEWTON_ESTIMATE_LIMIT = 1024
"""int: largest number of unknowns for which :func:`local_model_error` takes a Newton
step of the nonlocal model (a dense solve)"""


def local_model_error(scene: Scene, positions: np.ndarray) -> dict[str, Any] | None:
    """An estimate of the error of the paper's local model at `positions` (N, 2, n).

    For a scene of the local model with two or more filaments: one evaluation of the
    nonlocal model (:meth:`~bundling_pde.model.nonlocal_model.NonlocalPDE.local_model_error`),
    ``rate_difference`` relative to the local hydrodynamic terms, and, up to
    :data:`NEWTON_ESTIMATE_LIMIT` unknowns, one Newton step of the nonlocal model
    (``state_shift``, ``tip_shift``: the first-order change of a steady state).
    `None` for one filament or a scene that is not local.
    """
    if scene.hydrodynamics_model != "local" or scene.num_filaments < 2:
        return None
    from ..model.nonlocal_model import NonlocalPDE

    eq = NonlocalPDE(replace(scene, hydrodynamics_model="nonlocal"))
    data = np.asarray(positions, dtype=float).reshape(2 * scene.num_filaments, -1)
    newton = data.size <= NEWTON_ESTIMATE_LIMIT
    return eq.local_model_error(data, newton=newton)
