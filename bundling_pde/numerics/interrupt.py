"""Ending a run cleanly at its next step: signals, a wall-time budget, progress.

A :class:`StepMonitor` is asked after every step attempt of the Rosenbrock solver
(``solver="rosenbrock"``, option ``step_monitor``) and at every tracker interval of
any other py-pde solver (:class:`StopTracker`). When a stop has been requested (by
SIGINT or SIGTERM while :meth:`StepMonitor.catch_signals` is active, or because the
wall-time budget `max_wall` is used up), the run ends at that step through py-pde's
:class:`~pde.trackers.base.FinishedSimulation`: trackers and storage are finalised
as after a normal end, and the run's ``stop_reason`` says why it ended.

.. autosummary::
   :nosignatures:

   StepMonitor
   StopTracker
"""

from __future__ import annotations

import logging
import math
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from pde.trackers.base import FinishedSimulation, TrackerBase

_logger = logging.getLogger(__name__)

SIGNAL_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}
"""dict: the signals that end a run cleanly, by number"""


class RunStopped(FinishedSimulation):
    """A run ended early on request (signal or wall-time budget), not by an error."""


class StepMonitor:
    """Watch a run step by step: stop requests, wall-time budget and progress.

    Args:
        max_wall (float or None): wall-clock budget in seconds from :meth:`start`
            (called by :func:`~bundling_pde.io.run.solve_scene` as the solve begins);
            the run ends cleanly at the first step attempt after it is used up
        progress (callable or None): ``progress(t, dt, steps)``, called at most
            every `progress_every` seconds of wall time (e.g. to move a progress bar)
        progress_every (float): wall-time interval of the `progress` calls

    Attributes:
        reason (str or None): why the run was asked to stop (``"SIGINT"``,
            ``"SIGTERM"``, ``"max_wall"``), `None` while it runs on
        t (float): the last time reported by the solver
        steps (int): the number of step attempts seen
    """

    def __init__(
        self,
        *,
        max_wall: float | None = None,
        progress: Callable[[float, float, int], None] | None = None,
        progress_every: float = 0.5,
    ):
        if max_wall is not None and not (
            isinstance(max_wall, int | float)
            and not isinstance(max_wall, bool)
            and math.isfinite(max_wall)
            and max_wall > 0
        ):
            raise ValueError(
                f"max_wall must be a positive number of seconds, got {max_wall!r}"
            )
        self.max_wall = max_wall
        self.progress = progress
        self.progress_every = progress_every
        self.reason: str | None = None
        self.t = math.nan
        self.steps = 0
        self.t_end = math.nan
        self.notice_after = 10.0
        self._start: float | None = None
        self._t_start = math.nan
        self._last_progress = -math.inf
        self._noticed = False

    @property
    def wall_time(self) -> float:
        """float: seconds since the first step (0 before it)"""
        return 0.0 if self._start is None else time.monotonic() - self._start

    def start(self, t: float = 0.0) -> None:
        """Start the wall clock (the first step attempt does it otherwise)."""
        self._start, self._t_start = time.monotonic(), float(t)

    def request_stop(self, reason: str) -> None:
        """Ask the run to end at its next step (safe to call from a signal handler)."""
        if self.reason is None:
            self.reason = reason

    def __call__(self, t: float, dt: float) -> str | None:
        """Report a step attempt at time `t` with step `dt`; returns a stop reason."""
        now = time.monotonic()
        if self._start is None:
            self._start, self._t_start = now, float(t)
        self.t = float(t)
        self.steps += 1
        wall = now - self._start
        if not self._noticed and self.progress is None and wall >= self.notice_after:
            self._noticed = True
            self._notice_if_slow(wall, dt)
        if self.max_wall is not None and wall >= self.max_wall:
            self.request_stop("max_wall")
        if (
            self.progress is not None
            and now - self._last_progress >= self.progress_every
        ):
            self._last_progress = now
            self.progress(self.t, float(dt), self.steps)
        return self.reason

    def _notice_if_slow(self, wall: float, dt: float) -> None:
        """Log one warning when the run, at its current pace, will take long."""
        done = self.t - self._t_start
        left = self.t_end - self.t
        if not math.isfinite(left) or left <= 0:
            return
        eta = math.inf if done <= 0 else wall * left / done
        if eta > max(60.0, 5 * wall):
            pace = "no progress" if eta == math.inf else f"about {_duration(eta)} more"
            _logger.warning(
                "t = %.3g of %.3g after %.0f s (step %.2g): at this pace %s; SIGINT "
                "or SIGTERM ends the run and keeps what it stored, --max-wall / "
                "max_wall= sets a budget",
                self.t,
                self.t_end,
                wall,
                dt,
                pace,
            )

    def check(self, t: float, dt: float = math.nan) -> None:
        """Raise :class:`RunStopped` if a stop is due (see :meth:`__call__`)."""
        reason = self(t, dt)
        if reason is not None:
            raise RunStopped(f"stopped at t={t:.6g} ({reason})")

    @contextmanager
    def catch_signals(self, signals=(signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
        """While active, SIGINT and SIGTERM request a stop instead of killing.

        A second signal of the same kind while the run is stopping restores the
        default behaviour (a second Ctrl-C ends the process at once).
        """
        previous = {}

        def handler(signum, frame):
            name = SIGNAL_NAMES.get(signum, f"signal {signum}")
            if self.reason == name:  # asked twice: give up waiting
                signal.signal(signum, previous.get(signum, signal.SIG_DFL))
                signal.raise_signal(signum)
                return
            _logger.info("%s received: ending the run at its next step", name)
            self.request_stop(name)

        try:
            for sig in signals:
                previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not in the main thread: signals stay as they are
            pass
        try:
            yield
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)


class StopTracker(TrackerBase):
    """py-pde tracker that ends a run once its :class:`StepMonitor` asks to stop.

    For solvers without a per-step hook; checks at every tracker interval only.
    """

    name = "bundling_stop"

    def __init__(self, monitor: StepMonitor, interrupts=0.01):
        super().__init__(interrupts=interrupts)
        self.monitor = monitor

    def handle(self, field, t: float) -> None:
        """Raise :class:`RunStopped` when a stop was requested."""
        self.monitor.check(t)


def _duration(seconds: float) -> str:
    """`seconds` in the largest sensible unit (s, min, h, days)."""
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"
