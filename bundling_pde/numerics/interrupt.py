"""Ending a run cleanly at its next step: signals, a wall-time budget, progress.

A :class:`StepMonitor` is asked after every step attempt of a solver that takes the
option ``step_monitor`` (ours) and at every tracker interval of any solver
(:class:`StopTracker`). When a stop has been requested (by SIGINT or SIGTERM while
:meth:`StepMonitor.catch_signals` is active, or because the budget `max_wall` or
`max_steps` is used up), the run ends at that step through py-pde's
:class:`~pde.trackers.base.FinishedSimulation`: trackers and storage are finalised
as after a normal end, and the run's ``stop_reason`` says why it ended.

Outside a run (:meth:`StepMonitor.running` not active: reading a scene, writing a
summary) a signal caught by :meth:`StepMonitor.catch_signals`, or the end of the
wall-time budget, raises :class:`SignalReceived` at once, also inside a blocking
read (e.g. of a FIFO with no writer).

.. autosummary::
   :nosignatures:

   StepMonitor
   StopTracker
   SignalReceived
   watched
   EstimateStopped
"""

from __future__ import annotations

import logging
import math
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from pde.trackers.base import FinishedSimulation, TrackerBase

from .jit_cache import compile_count, compile_note
from .validate import integer, positive

_logger = logging.getLogger(__name__)

SIGNAL_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}
"""dict: the signals that end a run cleanly, by number (SIGALRM: the wall-time
budget, ``"max_wall"``)"""


class RunStopped(FinishedSimulation):
    """A run ended early on request (signal or budget), not by an error."""


class SignalReceived(KeyboardInterrupt):
    """A stop request outside a run (no step to end at): the process should exit.

    Attributes:
        reason (str): ``"SIGINT"``, ``"SIGTERM"`` or ``"max_wall"``
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class StepMonitor:
    """Watch a run step by step: stop requests, wall-time budget and progress.

    Args:
        max_wall (float or None): wall-clock budget in seconds from the first
            :meth:`start` (the command line calls it as the process starts); the run
            ends cleanly at the first step attempt after it is used up
        max_steps (int or None): budget of step attempts (reason ``"max_steps"``)
        progress (callable or None): ``progress(t, dt, steps)``, called at most
            every `progress_every` seconds of wall time (e.g. to move a progress bar)
        progress_every (float): wall-time interval of the `progress` calls

    Attributes:
        reason (str or None): why the run was asked to stop (``"SIGINT"``,
            ``"SIGTERM"``, ``"max_wall"``), `None` while it runs on
        part (str or None): the further run being watched (:meth:`stage`), `None`
            during the first
        stopped_in (str or None): the part during which the stop was requested
        stage_stop (str or None): why the last :meth:`stage` was cut short
        t (float): the last time reported by the solver
        steps (int): the number of step attempts seen
    """

    def __init__(
        self,
        *,
        max_wall: float | None = None,
        max_steps: int | None = None,
        progress: Callable[[float, float, int], None] | None = None,
        progress_every: float = 0.5,
    ):
        self.max_wall = positive("max_wall", max_wall, allow_none=True)
        self.max_steps = (
            None if max_steps is None else integer("max_steps", max_steps, minimum=1)
        )
        self.progress = progress
        self.progress_every = progress_every
        self.reason: str | None = None
        self.part: str | None = None
        self.stopped_in: str | None = None
        self.stage_stop: str | None = None
        self.t = math.nan
        self.steps = 0
        self.t_end = math.nan
        self.notice_after = 10.0
        self._start: float | None = None
        self._t_start = math.nan
        self._pace_from: tuple[float, float, int] | None = None  # after step one
        self._compile_noted = False
        self._compiled_before = compile_count()  # a compile of this run is noted
        self._last_progress = -math.inf
        self._noticed = False
        self._active = 0
        self._timer = False

    @property
    def wall_time(self) -> float:
        """float: seconds since :meth:`start` or the first step (0 before)"""
        return 0.0 if self._start is None else time.monotonic() - self._start

    def start(self, t: float = 0.0) -> None:
        """Start the wall clock unless it runs already (the first step attempt
        starts it otherwise); `t` is the model time the run starts at."""
        if self._start is None:
            self._start = time.monotonic()
        self._t_start = float(t)

    @contextmanager
    def running(self) -> Iterator[None]:
        """While active, a stop request ends the run at its next step; outside,
        a signal raises :class:`SignalReceived` at once. The wall-time timer of
        :meth:`catch_signals` ends with the run (what follows is its summary)."""
        self._active += 1
        try:
            yield
        finally:
            self._active -= 1
            if self._timer and not self._active:  # the run is over: its summary
                signal.setitimer(signal.ITIMER_REAL, 0)  # is printed in any case

    @contextmanager
    def stage(self, part: str) -> Iterator[None]:
        """Watch a further run of the same command (e.g. a re-run of an error
        estimate) as the first: signals and the wall-time budget (still counted
        from :meth:`start`) end it at its next step; the step budget `max_steps`
        counts its steps afresh. Afterwards :attr:`stage_stop` says why it was cut
        short (`None`: it ran to its end); a used-up step budget ends the stage
        only, any other reason the command (:attr:`reason` stays set).

        Args:
            part (str): what the stage is, for messages (``"the re-run on n = 32"``)
        """
        saved = (self.part, self.steps, self.progress)
        self.part, self.steps, self.progress = part, 0, None
        self.stage_stop = self.reason
        try:
            with self.running():
                if self._timer and self.max_wall is not None:
                    self.set_max_wall(self.max_wall)  # re-armed: the first run's
                yield  # end disarmed it
        finally:
            self.stage_stop = self.reason
            if self.reason == "max_steps" and self.stopped_in == part:
                self.reason = self.stopped_in = (
                    None  # its own budget, not the command's
                )
            self.part, self.steps, self.progress = saved

    def request_stop(self, reason: str) -> None:
        """Ask the run to end at its next step (safe to call from a signal handler)."""
        if self.reason is None:
            self.reason = reason
            self.stopped_in = self.part

    def __call__(self, t: float, dt: float) -> str | None:
        """Report a step attempt at time `t` with step `dt`; returns a stop reason."""
        now = time.monotonic()
        if self._start is None:
            self._start, self._t_start = now, float(t)
        self.t = float(t)
        self.steps += 1
        wall = now - self._start
        if self._pace_from is None:  # the first step (and any compiling) is done
            self._pace_from = (now, self.t, self.steps)
        if not self._noticed and self.progress is None and wall >= self.notice_after:
            self._notice_if_slow(now, dt)
        if self.max_wall is not None and wall >= self.max_wall:
            self.request_stop("max_wall")
        if self.max_steps is not None and self.steps >= self.max_steps:
            self.request_stop("max_steps")
        if (
            self.progress is not None
            and now - self._last_progress >= self.progress_every
        ):
            self._last_progress = now
            self.progress(self.t, float(dt), self.steps)
        return self.reason

    def _notice_if_slow(self, now: float, dt: float) -> None:
        """Log one warning when the run, at its current pace, will take long.

        The pace is measured from the end of the first step (which includes
        compiling any kernel not in the disk cache) and only once two more steps
        are done over a tenth of `notice_after` of wall time at least (the compiled
        engine reports its attempts in chunks, at once after each): before that, a
        run that compiled says so once and none predicts.
        """
        since, t_from, steps_from = self._pace_from
        steps = self.steps - steps_from
        if steps < 2 or now - since < 0.1 * self.notice_after:
            note = compile_note(self._compiled_before)
            if note is not None and not self._compile_noted:
                self._compile_noted = True
                _logger.warning(note)
            return
        self._noticed = True
        done, wall = self.t - t_from, now - since
        left = self.t_end - self.t
        if not math.isfinite(left) or left <= 0:
            return
        eta = math.inf if done <= 0 else wall * left / done
        if self.max_steps is not None:  # a step budget ends it sooner
            eta = min(eta, wall * (self.max_steps - self.steps) / steps)
        if eta > max(60.0, 5 * (now - self._start)):
            pace = "no progress" if eta == math.inf else f"about {_duration(eta)} more"
            _logger.warning(
                "t = %.3g of %.3g after %.0f s (step %.2g): at this pace %s (the pace "
                "of the %d steps after the first, %.3g of model time in %.1f s); "
                "SIGINT or SIGTERM ends the run and keeps what it stored, a wall-time "
                "budget (max_wall) bounds it",
                self.t,
                self.t_end,
                now - self._start,
                dt,
                pace,
                steps,
                done,
                wall,
            )

    def poll(self, t: float) -> str | None:
        """The stop reason at time `t` (wall-time budget included), without counting
        a step; moves the progress as :meth:`__call__` does."""
        now = time.monotonic()
        if self._start is None:
            self._start, self._t_start = now, float(t)
        self.t = float(t)
        if self.max_wall is not None and now - self._start >= self.max_wall:
            self.request_stop("max_wall")
        if (
            self.progress is not None
            and now - self._last_progress >= self.progress_every
        ):
            self._last_progress = now
            self.progress(self.t, math.nan, self.steps)
        return self.reason

    def check(self, t: float) -> None:
        """Raise :class:`RunStopped` if a stop is due (see :meth:`poll`)."""
        reason = self.poll(t)
        if reason is not None:
            raise RunStopped(f"stopped at t={t:.6g} ({reason})")

    @contextmanager
    def catch_signals(self, signals=(signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
        """While active, SIGINT and SIGTERM request a stop instead of killing.

        Inside :meth:`running` the run ends at its next step; outside it the
        handler raises :class:`SignalReceived`. A wall-time budget (`max_wall`, or
        one set later by :meth:`set_max_wall`) is also enforced by a timer
        (SIGALRM), counted from :meth:`start`, so that it ends a blocking read as
        well. A second signal of the same kind while the run is stopping restores
        the default behaviour (a second Ctrl-C ends the process at once).
        """
        previous = {}

        def handler(signum, frame):
            name = SIGNAL_NAMES.get(signum, "max_wall")
            if self._active and self.reason == name and signum in previous:
                if signum != getattr(signal, "SIGALRM", None):
                    signal.signal(signum, previous[signum])
                    signal.raise_signal(signum)  # asked twice: give up waiting
                    return
            _logger.info("%s received: ending the run at its next step", name)
            self.request_stop(name)
            if not self._active:
                raise SignalReceived(name)

        timer = (
            getattr(signal, "SIGALRM", None) if hasattr(signal, "setitimer") else None
        )
        try:
            for sig in (*signals, *([timer] if timer is not None else [])):
                previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not in the main thread: signals stay as they are
            timer = None
        self._timer = timer is not None
        self.set_max_wall(self.max_wall)
        try:
            yield
        finally:
            if self._timer:
                signal.setitimer(signal.ITIMER_REAL, 0)
            self._timer = False
            for sig, old in previous.items():
                signal.signal(sig, old)

    def set_max_wall(self, max_wall: float | None) -> None:
        """Set the wall-time budget (seconds from :meth:`start`); inside
        :meth:`catch_signals` its timer is armed at once."""
        self.max_wall = positive("max_wall", max_wall, allow_none=True)
        if self._timer and self.max_wall is not None:
            self.start()
            left = max(self.max_wall - self.wall_time, 1e-3)
            signal.setitimer(signal.ITIMER_REAL, left)


class EstimateStopped(Exception):
    """A further part of a command (e.g. a re-run of an error estimate, a Newton
    solve) was cut short by a stop request (:func:`watched`).

    Attributes:
        part (str): what was cut (``"the error estimate's re-run on n = 32 (grid)"``)
        reason (str): why (``"SIGTERM"``, ``"SIGINT"``, ``"max_wall"``, ...)
    """

    def __init__(self, part: str, reason: str):
        super().__init__(f"{part} was stopped ({reason})")
        self.part = part
        self.reason = reason


@contextmanager
def watched(monitor: StepMonitor | None, part: str) -> Iterator[Callable[[], None]]:
    """Run one `part` of a command under `monitor` (:meth:`StepMonitor.stage`).

    Yields a check to call inside long loops (e.g. Newton's residual), which raises
    :class:`EstimateStopped` once a stop is requested; the same is raised on leaving
    when the part was cut short, or on entering when a stop is pending. Without a
    monitor nothing is watched.
    """

    def check() -> None:
        if monitor is not None and monitor.reason is not None:
            raise EstimateStopped(part, monitor.reason)

    if monitor is None:
        yield check
        return
    check()
    with monitor.stage(part):
        yield check
    if monitor.stage_stop is not None:
        raise EstimateStopped(part, monitor.stage_stop)


class StopTracker(TrackerBase):
    """py-pde tracker that ends a run once its :class:`StepMonitor` asks to stop.

    Watches every solver at each tracker interval; a solver without a per-step
    hook is watched by it alone.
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
