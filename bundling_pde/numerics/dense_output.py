r"""States between the steps of the Rosenbrock solver: stepping past tracker times.

py-pde asks a stepper for the state at every tracker time. A stepper that cut its
step at each of them would take one extra, short step per tracker interval (and, for
Rodas5P, one extra factorisation). Given the run's final time (the option ``t_stop`` of
:class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver`, off by default), both
engines instead step across tracker times and cut only at ``t_stop``; the state at a tracker time inside the last
step :math:`[t_0, t_1]` is the cubic Hermite interpolant of its ends,

.. math::
    y(t_0 + \theta h) = (1 - \theta)\,y_0 + \theta\,y_1 + \theta(\theta - 1)
        \big[(1 - 2\theta)(y_1 - y_0) + (\theta - 1)\,h f_0 + \theta\,h f_1\big],

:math:`h = t_1 - t_0`, :math:`f_k = f(t_k, y_k)`, accurate to :math:`O(h^4)`. The
integrator keeps its own state :math:`(t_1, y_1)` and resumes from it when py-pde
hands back the interpolated state unchanged (:meth:`Lookahead.resumes`); the final
state, at ``t_stop``, is always a step's own. The guard rails and the step monitor
see the steps, not the interpolated states. The price: the tracked states are less
accurate than the steps' own (docs/solvers.md measures by how much), so it is an
option for runs with many tracker times, not the default.

.. autosummary::
   :nosignatures:

   Lookahead
   hermite
"""

from __future__ import annotations

import math

import numpy as np


def hermite(t, t0, y0, f0, t1, y1, f1) -> np.ndarray:
    r"""The cubic Hermite interpolant of :math:`(t_0, y_0, f_0)` and
    :math:`(t_1, y_1, f_1)` at `t` (see the module docstring)."""
    h = t1 - t0
    theta = (t - t0) / h
    jump = y1 - y0
    bump = (1 - 2 * theta) * jump + (theta - 1) * h * f0 + theta * h * f1
    return y0 + theta * jump + theta * (theta - 1) * bump


class Lookahead:
    """The state at a tracker time inside a step, and whether a call resumes it.

    Args:
        make_rate (callable): ``make_rate()`` returns ``rate(y, t)`` on arrays of
            the state's shape; called when a state is first interpolated
        shape (tuple): the state's shape
    """

    def __init__(self, make_rate, shape):
        self.make_rate, self.shape = make_rate, shape
        self.rate = None
        self.out: np.ndarray | None = None  # the state written at t_out
        self.t_out = math.nan
        self._ends: tuple = ()  # (t0, t1, f0, f1) of the step last interpolated

    def resumes(self, field, t_start: float) -> bool:
        """Whether py-pde handed back the interpolated state unchanged: the
        integrator then goes on from its own state, past `t_start`."""
        return (
            self.out is not None
            and t_start == self.t_out
            and np.array_equal(field.data, self.out)
        )

    def write(self, field, t_end: float, t0, y0, t1, y1) -> float:
        """The time of the state in `field`: `t1` when the step ends at `t_end`
        (`field` already holds the step's own state `y1`), else `t_end`, with the
        interpolant on the step :math:`[t_0, t_1]` written into `field`."""
        if not t1 > t_end + 1e-12 * max(1.0, abs(t_end)):
            self.out = None
            return t1
        if self.rate is None:
            self.rate = self.make_rate()
        if self._ends[:2] != (t0, t1):
            f0 = np.asarray(self.rate(y0.reshape(self.shape), t0), dtype=float)
            f1 = np.asarray(self.rate(y1.reshape(self.shape), t1), dtype=float)
            self._ends = (t0, t1, f0.ravel(), f1.ravel())
        _, _, f0, f1 = self._ends
        field.data[:] = hermite(t_end, t0, y0, f0, t1, y1, f1).reshape(self.shape)
        self.out = np.array(field.data, copy=True)
        self.t_out = t_end
        return t_end
