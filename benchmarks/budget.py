"""A wall-time budget for benchmark runs, shared by the scripts in benchmarks/.

:func:`limit` wraps a PDE's numpy rate (``eq.rate_array``, which our solver and the
SciPy routes call) so that it raises :class:`OutOfBudget` once the budget is spent,
recording the largest time reached. :class:`OutOfBudget` derives from
``BaseException`` so that solvers which treat any ``Exception`` in the rate as NaN
(py-pde's adaptive Euler) still stop.
"""

from __future__ import annotations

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
