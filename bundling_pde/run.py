"""From a scene to a solved run: pick the PDE the scene needs, solve, summarise.

"Leave out what a scene does not need" lives here: a symmetric ring of identical
filaments (the paper's pair included) is solved as one filament with the reduced
equation (:class:`~bundling_pde.reduced.RingPDE`); any other scene with the full
:class:`~bundling_pde.model.BundlingPDE`. Terms that are off in the scene (repulsion,
bending coupling) are skipped inside the PDE.

.. autosummary::
   :nosignatures:

   make_pde
   solve_scene
   steady_state
   summarize
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import solver as _solver  # noqa: F401  (registers solver="rosenbrock")
from .diagnostics import classify_regime, min_distance, winding_angle
from .model import BundlingPDE, make_grid
from .operators import clamped_free_operators
from .reduced import RingPDE
from .scene import Scene
from .storage import run_storage
from .trackers import BendingEnergyTracker, DistanceTracker, SteadyStateTracker

DEFAULT_GRID_POINTS = 128
"""int: default number of grid points along the arclength"""


def make_pde(scene: Scene, *, reduce: bool | None = None) -> BundlingPDE | RingPDE:
    """The PDE for `scene`: the reduced ring equation when it applies.

    Args:
        scene (:class:`~bundling_pde.scene.Scene`): the scene
        reduce (bool or None): `None` reduces whenever the scene is a symmetric ring;
            `True` insists (error if it is not); `False` always solves in full
    """
    if scene.hydrodynamics_model != "local":
        if reduce:
            raise ValueError("reduce: the nonlocal model has no reduced ring form")
        from .nonlocal_model import NonlocalPDE

        return NonlocalPDE(scene)
    ring = scene.ring_symmetry()
    if reduce is None:
        reduce = ring >= 2
    if reduce:
        return RingPDE(scene)
    return BundlingPDE(scene)


@dataclass
class Run:
    """Result of :func:`solve_scene`.

    Attributes:
        scene: the scene
        eq: the PDE solved
        state: final state (of the PDE solved; `positions` has every filament)
        t: final time
        energy (:class:`BendingEnergyTracker`): bending energy over time
        distance (:class:`DistanceTracker`): minimum distance over time
        steady (:class:`SteadyStateTracker` or None): steady-state detection
        info (dict): py-pde's diagnostics
    """

    scene: Scene
    eq: Any
    state: Any
    t: float
    energy: BendingEnergyTracker
    distance: DistanceTracker
    steady: SteadyStateTracker | None
    info: dict = field(default_factory=dict)

    @property
    def positions(self) -> np.ndarray:
        """:class:`numpy.ndarray`: final positions of every filament, (N, 2, n)"""
        return self.eq.filament_positions(self.state)

    def summary(self) -> dict[str, Any]:
        """The JSON summary of the final state (see :func:`summarize`)."""
        out = summarize(self.eq, self.state)
        out["t"] = self.t
        out["min_distance_run"] = min(self.distance.minimum, out["min_distance"])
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
    progress: bool = False,
    trackers: list | None = None,
    eq=None,
    **solver_kwargs,
) -> Run:
    """Solve `scene` from the straight start (or `state`) until `t_end`.

    Args:
        scene (:class:`~bundling_pde.scene.Scene`): the scene
        t_end (float): final time (units of the bending time T_b)
        grid_points (int): number of points along the arclength
        state: initial state (default: straight filaments)
        reduce (bool or None): see :func:`make_pde`
        solver (str): any py-pde solver name; ``"rosenbrock"`` is ours
        backend (str): ``"numpy"`` or ``"numba"`` for the right-hand side
        interval (float): simulation-time interval of the trackers and storage
        steady_tol (float or None): stop once max |dr/dt| falls below this
        storage_path: write the trajectory to this HDF5 file
        progress (bool): show py-pde's progress bar
        trackers (list): further py-pde trackers
        eq: solve this PDE instead of ``make_pde(scene)`` (e.g. a
            :class:`~bundling_pde.protocols.ProtocolPDE`)
        **solver_kwargs: passed to the solver (e.g. ``rtol``, ``atol``, ``dt``)
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a positive time, got {t_end}")
    if eq is None:
        eq = make_pde(scene, reduce=reduce)
    if state is None:
        state = eq.get_initial_state(make_grid(grid_points))
    energy = BendingEnergyTracker(eq, interval)
    distance = DistanceTracker(eq, interval)
    tracker_list: list = [energy, distance]
    steady = None
    if steady_tol is not None:
        steady = SteadyStateTracker(eq, interval, tol=steady_tol)
        tracker_list.append(steady)
    if storage_path is not None:
        storage = run_storage(storage_path, scene, reduced=isinstance(eq, RingPDE))
        tracker_list.append(storage.tracker(interval))
    if progress:
        tracker_list.append("progress")
    tracker_list.extend(trackers or [])
    dt = solver_kwargs.pop("dt", 1e-6)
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
    t_final = float(info.get("controller", {}).get("t_final", t_end))
    return Run(scene, eq, result, t_final, energy, distance, steady, info)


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
        scene (:class:`~bundling_pde.scene.Scene`): the scene
        grid_points (int): number of points along the arclength
        t_max (float): give up (the run's `steady.reached` stays False) after this
        tol (float): residual max |dr/dt| of a steady state
        **kwargs: passed to :func:`solve_scene`
    """
    kwargs.setdefault("interval", 0.25)
    return solve_scene(scene, t_max, grid_points=grid_points, steady_tol=tol, **kwargs)


def summarize(eq, state) -> dict[str, Any]:
    """JSON-ready summary of a state.

    Keys: ``tip`` ([x, y] at s = 1 per filament, units of h0), ``bending_energy`` (per
    filament), ``min_distance`` (units of h0), ``regime``, ``winding`` (turn of each
    pair's separation from base to tip, in units of pi), ``residual`` (max |dr/dt|),
    ``grid_points``, ``hydrodynamics_model`` and ``local_model_error`` (see
    :func:`local_model_error`).
    """
    pos = eq.filament_positions(state)
    residual = float(np.abs(eq.evolution_rate(state, 0).data).max())
    tips = clamped_free_operators(pos.shape[-1]).tip_value(pos)  # at s = 1
    return {
        "tip": [[float(x), float(y)] for x, y in tips],
        "bending_energy": [float(e) for e in eq.bending_energy(state)],
        "min_distance": min_distance(pos),
        "regime": classify_regime(pos),
        "winding": [
            winding_angle(pos, i, j) / np.pi
            for i in range(len(pos))
            for j in range(i + 1, len(pos))
        ],
        "residual": residual,
        "grid_points": int(pos.shape[-1]),
        "hydrodynamics_model": eq.scene.hydrodynamics_model,
        "local_model_error": local_model_error(eq.scene, pos),
    }


NEWTON_ESTIMATE_LIMIT = 1024
"""int: largest number of unknowns for which :func:`local_model_error` takes a Newton
step of the nonlocal model (a dense solve)"""


def local_model_error(scene: Scene, positions: np.ndarray) -> dict[str, Any] | None:
    """An estimate of the error of the paper's local model at `positions` (N, 2, n).

    For a scene of the local model with two or more filaments: one evaluation of the
    nonlocal model (:meth:`~bundling_pde.nonlocal_model.NonlocalPDE.local_model_error`),
    ``rate_difference`` relative to the local hydrodynamic terms, and, up to
    :data:`NEWTON_ESTIMATE_LIMIT` unknowns, one Newton step of the nonlocal model
    (``state_shift``, ``tip_shift``: the first-order change of a steady state).
    `None` for one filament or a scene that is not local.
    """
    if scene.hydrodynamics_model != "local" or scene.num_filaments < 2:
        return None
    from .nonlocal_model import NonlocalPDE

    eq = NonlocalPDE(replace(scene, hydrodynamics_model="nonlocal"))
    data = np.asarray(positions, dtype=float).reshape(2 * scene.num_filaments, -1)
    newton = data.size <= NEWTON_ESTIMATE_LIMIT
    return eq.local_model_error(data, newton=newton)
