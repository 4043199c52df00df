r"""The tasks a study runs per case: steady, run, continue, reverse, sweep.

Each runner takes a :class:`~bundling_pde.model.scene.Scene`, the task's checked
options and the path of the case's run file, and returns the case's summary (JSON
ready). Every run is bounded by model time (``t_max``, ``t_end``) and by a step
budget (``max_steps``: step attempts of the time stepper, continuation steps),
never by wall time, so its result does not depend on the machine's load.

- ``steady``: time stepping from straight until :math:`\max|\partial_t \mathbf r|`
  < ``tol`` (the keys of ``bundling-pde steady``);
- ``run``: time stepping to ``t_end``, the trajectory stored in the run file;
- ``continue``: pseudo-arclength continuation in Bu from ``bu_start`` (folds, the
  crossing onset ``bu_c`` and the branch at the ``report_bu`` values);
- ``reverse`` (paper Figs. 11-12): the steady bundle of the scene, then the Bu of
  the ``reversed`` filaments changes sign and the run follows until steady or
  ``t_end``; the smallest distance between a reversed and a co-rotating filament
  over time goes to the run file (CSV), ``t_separate`` is when it first exceeds
  ``separated``;
- ``sweep`` (Fig. 7): steady states along ``bu_values``, each from the previous
  one; the table per Bu goes to the run file (CSV).

.. autosummary::
   :nosignatures:

   StepBudget
   run_task
   TASKS
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.diagnostics import pair_distances, winding_angle
from ..model.factory import make_pde
from ..model.operators import clamped_free_operators
from ..model.scene import Scene
from ..numerics.interrupt import StepMonitor
from ..solve.scene import solve_scene, steady_state
from .table import write_csv_atomic


class StepBudget(StepMonitor):
    """A step monitor that ends a run after `max_steps` step attempts.

    The run then ends cleanly with ``stop_reason = "max_steps"``, the same on any
    machine (a count of steps, not of seconds).

    Args:
        max_steps (int): largest number of step attempts
    """

    def __init__(self, max_steps: int):
        super().__init__()
        self.max_steps = int(max_steps)
        self.notice_after = math.inf  # a study reports its own progress

    def __call__(self, t: float, dt: float) -> str | None:
        reason = super().__call__(t, dt)
        if reason is None and self.steps >= self.max_steps:
            self.request_stop("max_steps")
        return self.reason


def _stepping(opts: dict) -> dict:
    """Keyword arguments shared by the time-stepping tasks."""
    return {
        "grid_points": opts["grid_points"],
        "monitor": StepBudget(opts["max_steps"]),
        "rtol": opts["rtol"],
        "atol": opts["rtol"] / 100,
    }


def steady_task(scene: Scene, opts: dict, run_file: Path | None) -> dict[str, Any]:
    """The steady state from straight (the summary of ``bundling-pde steady``)."""
    run = steady_state(
        scene,
        t_max=opts["t_max"],
        tol=opts["tol"],
        error=opts["error"],
        **_stepping(opts),
    )
    out = run.summary()
    out["steady"] = bool(run.steady.reached)
    out["steps"] = run_steps(run)
    return out


def run_steps(run) -> int:
    """Number of step attempts of a run (from its monitor, or py-pde's count)."""
    return int(run.info.get("solver", {}).get("steps", 0))


def run_task(scene: Scene, opts: dict, run_file: Path | None) -> dict[str, Any]:
    """Time stepping to ``t_end``; the trajectory goes to `run_file` (HDF5)."""
    run = solve_scene(
        scene,
        opts["t_end"],
        interval=opts["interval"],
        storage_path=run_file,
        error=opts["error"],
        **_stepping(opts),
    )
    out = run.summary()
    out["steps"] = run_steps(run)
    return out


def continue_task(scene: Scene, opts: dict, run_file: Path | None) -> dict[str, Any]:
    """Continuation in Bu: folds, the crossing onset and the branch at report_bu."""
    from ..analysis.continuation import continue_branch

    reduce = None if opts["reduce"] == "auto" else opts["reduce"]
    branch = continue_branch(
        scene,
        bu_start=opts["bu_start"],
        bu_max=opts["bu_max"],
        grid_points=opts["grid_points"],
        reduce=reduce,
        max_folds=opts["max_folds"] or None,
        step_max=opts["step_max"],
        max_steps=opts["max_steps"],
        num_eigenvalues=opts["num_eigenvalues"],
        error=opts["error"],
    )
    fam = branch.family
    pos = [fam.positions(u) for u in branch.states]
    wind = np.array([abs(winding_angle(p)) if len(p) > 1 else 0.0 for p in pos])
    energy = branch.bending_energy
    op = clamped_free_operators(fam.grid_points)
    tips = np.array([op.tip_value(p) for p in pos])  # (M, N, 2)
    at = [_branch_at(branch.bu, energy, tips, b) for b in opts["report_bu"]]
    last = branch.row(len(branch.bu) - 1)
    return {
        "folds": [
            {"bu": f.bu, "bending_energy": f.bending_energy} for f in branch.folds
        ],
        "num_folds": len(branch.folds),
        **crossing_onset(branch.bu, wind, [f.index for f in branch.folds], branch),
        "at_bu": at,
        "points": len(branch.bu),
        "bu_end": float(branch.bu[-1]),
        "regime_end": last["regime"],
        "validity_end": last["validity"],
        "stop_reason": branch.stop_reason,
        "grid_points": fam.grid_points,
        **({"error": branch.error} if branch.error is not None else {}),
    }


def crossing_onset(bu, wind, fold_indices, branch) -> dict[str, Any]:
    """``bu_c``: the first fold if it comes before the pair's winding reaches
    3 pi / 4, else the Bu where it does (interpolated); ``onset``: ``"fold"``,
    ``"winding"`` or ``"none"`` (as ``scripts/nonlocal_experiments.py`` defines it for Fig. 19)."""
    over = np.flatnonzero(wind >= 0.75 * np.pi)
    if fold_indices and (not len(over) or fold_indices[0] < over[0]):
        return {"bu_c": float(branch.folds[0].bu), "onset": "fold"}
    if len(over) and over[0] > 0:
        k = over[0]
        frac = (0.75 * np.pi - wind[k - 1]) / (wind[k] - wind[k - 1])
        return {
            "bu_c": float(bu[k - 1] + frac * (bu[k] - bu[k - 1])),
            "onset": "winding",
        }
    return {"bu_c": None, "onset": "none"}


def _branch_at(bu, energy, tips, target: float) -> dict[str, Any]:
    """E_b and tips where the branch first passes Bu = `target` (interpolated)."""
    bu = np.asarray(bu, dtype=float)
    for k in range(len(bu)):
        if bu[k] == target or (k and (bu[k - 1] - target) * (bu[k] - target) < 0):
            w = 0.0 if bu[k] == target else (target - bu[k - 1]) / (bu[k] - bu[k - 1])
            j = k if bu[k] == target else k - 1
            e = energy[j] + w * (energy[k] - energy[j])
            t = tips[j] + w * (tips[k] - tips[j])
            return {"bu": target, "bending_energy": e.tolist(), "tip": t.tolist()}
    return {"bu": target, "bending_energy": None, "tip": None}


def reverse_task(scene: Scene, opts: dict, run_file: Path | None) -> dict[str, Any]:
    """Bundle, reverse the ``reversed`` filaments, follow their separation."""
    n_fil = scene.num_filaments
    ids = [k - 1 for k in opts["reversed"]]
    if max(ids) >= n_fil:
        raise ValueError(
            f"reversed: filament {max(ids) + 1} does not exist (N = {n_fil})"
        )
    kw = dict(steady_tol=opts["tol"], interval=0.01)
    if opts["prepare_factor"] != 1.0:
        sc = scene.with_bundling_number(scene.bundling_number * opts["prepare_factor"])
        start = solve_scene(sc, opts["t_end"], **kw, **_stepping(opts))
        start = solve_scene(
            scene, opts["t_end"], state=start.state, **kw, **_stepping(opts)
        )
    else:
        start = solve_scene(scene, opts["t_end"], **kw, **_stepping(opts))
    start_regime = start.summary()["regime"]
    signs = np.ones(n_fil)
    signs[ids] = -1
    flipped = replace(scene, bundling_number=scene.bundling_number * signs)
    mixed = [
        (i, j)
        for i in range(n_fil)
        for j in range(i + 1, n_fil)
        if signs[i] != signs[j]
    ]
    eq = make_pde(flipped, reduce=False)
    record: list[tuple[float, float]] = []
    state = start.eq.expand(start.state) if start.eq.reduced else start.state
    run = solve_scene(
        flipped,
        opts["t_end"],
        state=state,
        reduce=False,
        trackers=[_distance_tracker(eq, mixed, record, opts["interval"])],
        **kw,
        **_stepping(opts),
    )
    rec = np.array(record)
    if run_file is not None:
        write_csv_atomic(run_file, ["t", "distance"], rec.tolist())
    apart = rec[:, 1] > opts["separated"]
    out = run.summary()
    out.update(
        start_regime=start_regime,
        t_separate=float(rec[np.argmax(apart), 0]) if apart.any() else None,
        distance_start=float(rec[0, 1]),
        distance_max=float(rec[:, 1].max()),
        distance_end=float(rec[-1, 1]),
        rejoins=bool(apart.any() and rec[-1, 1] <= opts["separated"]),
        steady=bool(run.steady.reached),
        steps=run_steps(run),
    )
    return out


def _distance_tracker(eq, pairs, record: list, interval: float):
    """A py-pde tracker appending (t, smallest distance of `pairs`) to `record`."""
    from pde import CallbackTracker

    def measure(state, t):
        dists = pair_distances(eq.filament_positions(state))
        record.append((float(t), float(min(dists[p].min() for p in pairs))))

    return CallbackTracker(measure, interval)


def sweep_task(scene: Scene, opts: dict, run_file: Path | None) -> dict[str, Any]:
    """Steady states along ``bu_values``, each started from the previous one."""
    from ..analysis.diagnostics import classify_regime

    values = list(opts["bu_values"])
    if not values:
        raise ValueError("bu_values: a sweep needs at least one Bundling number")
    if opts["direction"] == "down":
        values = values[::-1]
    rows, state, steps = [], None, 0
    for bu in values:
        run = steady_state(
            scene.with_bundling_number(bu),
            state=state,
            t_max=opts["t_max"],
            tol=opts["tol"],
            **_stepping(opts),
        )
        state = run.state
        pos = run.positions
        steps += run_steps(run)
        e_b = run.eq.bending_energy(state)
        rows.append(
            [bu, float(e_b[0]), classify_regime(pos), bool(run.steady.reached), run.t]
        )
    if run_file is not None:
        write_csv_atomic(
            run_file, ["bu", "bending_energy_1", "regime", "steady", "t"], rows
        )
    energy = np.array([r[1] for r in rows])
    jumps = [
        k
        for k in range(1, len(rows))
        if abs(math.log(energy[k] / energy[k - 1]))
        > 2 * abs(math.log(abs(values[k] / values[k - 1]))) + math.log(1.5)
    ]
    return {
        "transitions": [0.5 * (values[k - 1] + values[k]) for k in jumps],
        "num_transitions": len(jumps),
        "all_steady": all(r[3] for r in rows),
        "regime_end": rows[-1][2],
        "steps": steps,
    }


TASKS: dict[str, Callable[[Scene, dict, Path | None], dict[str, Any]]] = {
    "steady": steady_task,
    "run": run_task,
    "continue": continue_task,
    "reverse": reverse_task,
    "sweep": sweep_task,
}
"""dict: task name -> runner(scene, options, run_file) returning the summary"""

RUN_FILE_SUFFIX = {"run": ".h5", "reverse": ".csv", "sweep": ".csv"}
"""dict: the tasks that store a run file, and its suffix"""
