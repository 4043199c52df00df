r"""One way to solve any PDE of the package: :func:`solve`.

:func:`solve` picks the solver, wires the step monitor (stop requests from signals,
the wall-time and step budgets, progress) and the trackers and storage, and returns
a :class:`Solution`. It asks nothing of the PDE beyond py-pde's ``solve``; scenes
are handled one level up (:func:`~bundling_pde.solve.scene.solve_scene`).

The monitor reaches every solver through one hook. A solver class that declares
``accepts_step_monitor = True`` (ours, :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver`)
takes it as the option ``step_monitor`` and calls it after every step attempt; every
solver is also watched by a :class:`~bundling_pde.numerics.interrupt.StopTracker` at
each tracker interval, which is all a solver without the hook gets.

Tracker intervals are bounded below: at most :data:`MAX_RECORDS` tracker times per
run, since an interval below what the time steps resolve would store (nearly) the same
state again and again; a smaller interval is raised to
:math:`(t_\mathrm{end} - t_0)/` :data:`MAX_RECORDS` with a warning.

.. autosummary::
   :nosignatures:

   Solution
   solve
   tracker_interval
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field
from typing import Any

from pde.solvers.base import SolverBase

from ..numerics import rosenbrock as _solver  # noqa: F401  (registers solver="rosenbrock")
from ..numerics.interrupt import StepMonitor, StopTracker
from ..numerics.validate import positive

_logger = logging.getLogger(__name__)

MAX_RECORDS = 10_000
"""int: most tracker times (stored states) of one run"""

BACKENDS = ("numpy", "numba", "auto")
"""tuple: backends of the right-hand side"""


@dataclass
class Solution:
    """Result of :func:`solve`.

    Attributes:
        state: the final state (the last accepted step when the run stopped early)
        t (float): the time reached
        info (dict): py-pde's diagnostics
        stop_reason (str or None): why the run ended early (``"SIGINT"``,
            ``"SIGTERM"``, ``"max_wall"``, ``"max_steps"``); `None` at its end
        interval (float): the tracker interval used (see :func:`tracker_interval`)
    """

    state: Any
    t: float
    info: dict = field(default_factory=dict)
    stop_reason: str | None = None
    interval: float = 0.0


def tracker_interval(interval, t_start: float, t_end: float) -> float:
    """The tracker interval: `interval`, raised so that a run has at most
    :data:`MAX_RECORDS` tracker times (with a warning when raised)."""
    interval = positive("interval", interval)
    floor = (t_end - t_start) / MAX_RECORDS
    if interval < floor:
        _logger.warning(
            "interval = %.3g would store %.3g states over t = %g..%g; raised to %.3g "
            "(at most %d)",
            interval,
            (t_end - t_start) / interval,
            t_start,
            t_end,
            floor,
            MAX_RECORDS,
        )
        return floor
    return interval


def accepts_step_monitor(solver) -> bool:
    """Whether the solver (a registered name or a class) takes ``step_monitor``."""
    cls = SolverBase._subclasses.get(solver) if isinstance(solver, str) else solver
    return bool(getattr(cls, "accepts_step_monitor", False))


def solve(
    eq,
    state,
    t_end: float,
    *,
    t_start: float = 0.0,
    solver: str = "rosenbrock",
    backend: str = "numpy",
    interval: float = 0.05,
    trackers: list | None = None,
    storage=None,
    monitor: StepMonitor | None = None,
    max_wall: float | None = None,
    max_steps: int | None = None,
    progress: bool = False,
    **solver_kwargs,
) -> Solution:
    """Solve `eq` from `state` at `t_start` to `t_end`, watched step by step.

    The run ends early, cleanly at a step, when the monitor asks it to (a signal, the
    budgets `max_wall` or `max_steps`); it then returns with ``stop_reason`` set, and
    `storage` holds the states reached.

    Args:
        eq: a py-pde PDE
        state: the initial state
        t_end (float): final time
        t_start (float): initial time
        solver (str): a registered py-pde solver name (``"rosenbrock"`` is ours)
        backend (str): ``"numpy"``, ``"numba"`` or ``"auto"``
        interval (float): simulation-time interval of the trackers and storage
        trackers (list): py-pde trackers
        storage: a context manager with ``tracker(interval)`` and ``finish(status,
            state, t, **extra)`` (a :class:`~bundling_pde.io.storage.RunWriter`)
        monitor (:class:`~bundling_pde.numerics.interrupt.StepMonitor`): watches
            the steps; made from `max_wall` and `max_steps` if omitted
        max_wall, max_steps: budgets of wall-clock seconds and of step attempts
        progress (bool): show a progress bar
        **solver_kwargs: options of the solver (``rtol``, ``atol``, ``dt``, ...)
    """
    t_end = _check_choice(solver, backend, t_start, t_end)
    monitor = _make_monitor(monitor, max_wall, max_steps)
    interval = tracker_interval(interval, t_start, t_end)
    monitor.t_end = t_end
    if progress:
        monitor.progress = _ProgressBar(t_start, t_end)
    check_every = interval  # the solver's own hook watches every step
    if accepts_step_monitor(solver):
        solver_kwargs["step_monitor"] = monitor
    else:
        check_every = min(interval, 0.01 * (t_end - t_start))
    tracker_list = [*(trackers or []), StopTracker(monitor, check_every)]
    with contextlib.ExitStack() as stack, monitor.running():
        if storage is not None:
            stack.enter_context(storage)
            tracker_list.append(storage.tracker(interval))
        if progress:
            stack.callback(monitor.progress.close)
        stack.enter_context(_quiet_stop(monitor))
        monitor.start(t_start)
        result, info = eq.solve(
            state,
            (t_start, t_end),
            dt=solver_kwargs.pop("dt", 1e-6),
            solver=solver,
            backend=backend,
            tracker=tracker_list,
            ret_info=True,
            **solver_kwargs,
        )
        t_final = info.get("controller", {}).get("t_final", t_end)
        t_final = float(info.get("solver", {}).get("t_stopped", t_final))
        if storage is not None:
            status = "complete" if monitor.reason is None else "interrupted"
            storage.finish(
                status, result, t_final, t_reached=t_final, stop_reason=monitor.reason
            )
    if monitor.reason is not None:
        _logger.info("run stopped at t = %g (%s)", t_final, monitor.reason)
    return Solution(result, t_final, info, monitor.reason, interval)


def _check_choice(solver, backend, t_start: float, t_end) -> float:
    """`t_end` as a float after `t_start`; a known solver and backend (else named)."""
    t_end = positive("t_end", t_end)
    if not t_end > t_start:
        raise ValueError(f"t_end must exceed t_start = {t_start}, got {t_end}")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if not isinstance(solver, str) or solver not in SolverBase._subclasses:
        raise ValueError(
            f"solver must be a registered py-pde solver name, got {solver!r}"
        )
    return t_end


def _make_monitor(monitor, max_wall, max_steps) -> StepMonitor:
    """The monitor of a run: the one given, or one made from the budgets."""
    if monitor is None:
        return StepMonitor(max_wall=max_wall, max_steps=max_steps)
    if not isinstance(monitor, StepMonitor):
        raise TypeError(f"monitor must be a StepMonitor, got {monitor!r}")
    if max_wall is not None or max_steps is not None:
        raise ValueError(
            "give max_wall / max_steps or a monitor (with its own), not both"
        )
    return monitor


@contextlib.contextmanager
def _quiet_stop(monitor: StepMonitor):
    """Drop py-pde's tracker-time warning after a stop inside a step (py-pde then
    counts the interrupted step's time as tracker time)."""

    def keep(record: logging.LogRecord) -> bool:
        stopped = monitor.reason is not None
        return not (stopped and record.getMessage().startswith("Spent more time"))

    logger = logging.getLogger("pde.solvers.controller")
    logger.addFilter(keep)
    try:
        yield
    finally:
        logger.removeFilter(keep)


class _ProgressBar:
    """A tqdm bar over simulation time, moved by the step monitor."""

    def __init__(self, t_start: float, t_end: float):
        from tqdm.auto import tqdm

        self.t_start = t_start
        self.bar = tqdm(
            total=t_end - t_start,
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| t = {n:.3g}/{total:g} [{elapsed}<{remaining}"
            "{postfix}]",
        )

    def __call__(self, t: float, dt: float, steps: int) -> None:
        self.bar.n = min(t - self.t_start, self.bar.total)
        self.bar.set_postfix_str(f"dt={dt:.2g} steps={steps}", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()
