"""Wall-time helpers shared by the scripts in benchmarks/: a budget, and best-of timing.

:func:`limit` wraps a PDE's numpy rate (``eq.rate_array``, which our solver with
``compiled_rate=False`` and the
SciPy routes call) so that it raises :class:`OutOfBudget` once the budget is spent,
recording the largest time reached. :class:`OutOfBudget` derives from
``BaseException`` so that solvers which treat any ``Exception`` in the rate as NaN
(py-pde's adaptive Euler) still stop. :func:`best_of` times a run as the best of a
few repeats. :func:`timed` measures one call's wall time and CPU time (this
process and its finished children), :func:`load` the load average, so a quoted
number says how busy the machine was.
"""

from __future__ import annotations

import os
import resource
import time


class OutOfBudget(BaseException):
    """The wall-time budget of a run is spent."""


class Budget:
    """The time reached by a budgeted run.

    Attributes:
        reached (float): the largest time at which the rate was evaluated
    """

    def __init__(self):
        self.reached = 0.0


def limit(eq, seconds: float) -> Budget:
    """Make ``eq.rate_array`` raise :class:`OutOfBudget` after `seconds` of wall time."""
    rate, start, budget = eq.rate_array, time.perf_counter(), Budget()

    def limited(data, t=0):
        if time.perf_counter() - start > seconds:
            raise OutOfBudget
        budget.reached = max(budget.reached, t)
        return rate(data, t)

    eq.rate_array = limited
    return budget


def best_of(run, repeats: int = 3, long: float = 2.0):
    """Best wall time of up to `repeats` calls of ``run()``, and the last result.

    A call that takes more than `long` seconds is not repeated.
    """
    wall, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        wall = min(wall, time.perf_counter() - start)
        if wall > long:
            break
    return wall, result


def cpu_seconds() -> float:
    """CPU time (user + system) of this process and of its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def timed(run):
    """Wall time, CPU time (:func:`cpu_seconds`) and result of one call of ``run()``."""
    wall, cpu = time.perf_counter(), cpu_seconds()
    result = run()
    return time.perf_counter() - wall, cpu_seconds() - cpu, result


def load() -> str:
    """The 1, 5 and 15 minute load averages, as ``uptime`` prints them."""
    return "load average: " + ", ".join(f"{v:.2f}" for v in os.getloadavg())
