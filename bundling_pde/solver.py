r"""A linearly implicit, adaptive solver for stiff py-pde problems.

The solver knows nothing about filaments: it asks the PDE for its right-hand side
(through py-pde's backend, so the compiled rate is used when available) and for a
sparse Jacobian ``pde.jacobian(state_data, t)``. Each step is the two-stage
Rosenbrock-W method ROS2 of Verwer, Spee, Blom & Hundsdorfer (SIAM J. Sci. Comput. 20,
1999), L-stable and second order for any Jacobian approximation:

.. math::
    (I - \gamma \tau J)\,k_1 = f(y_n), \qquad
    (I - \gamma \tau J)\,k_2 = f(y_n + \tau k_1) - 2 k_1, \qquad
    y_{n+1} = y_n + \tfrac{3}{2}\tau k_1 + \tfrac{1}{2}\tau k_2,

with :math:`\gamma = 1 + 1/\sqrt{2}` and one sparse LU factorisation per step. The
embedded first-order solution :math:`y_n + \tau k_1` (linearly implicit Euler) gives
the error estimate :math:`\tfrac{1}{2}\tau(k_1 + k_2)`, which controls the step to
``atol + rtol |y|``. The integrator keeps its step size across py-pde's tracker
intervals (it overrides ``make_stepper``), so a run at steady state takes few steps.

Registered with py-pde as ``solver="rosenbrock"``.

.. autosummary::
   :nosignatures:

   RosenbrockSolver
   SolverInstability
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pde.solvers.base import SolverBase
from pde.tools.math import OnlineStatistics
from scipy import sparse
from scipy.sparse.linalg import splu

GAMMA = 1 + 1 / math.sqrt(2)
"""float: the ROS2 parameter, which makes the method L-stable"""


class SolverInstability(RuntimeError):
    """The integration could not continue: step size collapse or non-finite state."""


class RosenbrockSolver(SolverBase):
    """Adaptive Rosenbrock-W solver (ROS2) using the PDE's sparse Jacobian.

    The PDE must provide ``jacobian(state_data, t)`` returning a sparse matrix of the
    flattened state. A step whose stages are not finite is rejected and retried with a
    smaller step; when the step falls below `dt_min` the run stops with
    :class:`SolverInstability`, naming the time and, if the PDE offers
    ``describe_instability``, where the state went wrong.
    """

    name = "rosenbrock"

    def __init__(
        self,
        pde,
        *,
        backend: str = "auto",
        rtol: float = 1e-4,
        atol: float = 1e-6,
        dt_min: float = 1e-12,
        dt_max: float = math.inf,
        adaptive: bool = True,
    ):
        """
        Args:
            pde (:class:`~pde.pdes.base.PDEBase`): the PDE, with a ``jacobian`` method
            backend (str): backend of the right-hand side (py-pde's choice by default)
            rtol (float): relative tolerance of the local error
            atol (float): absolute tolerance of the local error
            dt_min (float): smallest step before the run is declared unstable
            dt_max (float): largest step
            adaptive (bool): control the step by the error estimate; `False` takes
                fixed steps of the `dt` given to ``solve`` (for order studies)
        """
        super().__init__(pde, backend=backend)
        for name, value in (("rtol", rtol), ("atol", atol)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if not 0 < dt_min < dt_max:
            raise ValueError(f"need 0 < dt_min < dt_max, got {dt_min}, {dt_max}")
        if not callable(getattr(pde, "jacobian", None)):
            raise TypeError(
                "RosenbrockSolver needs a PDE with a method jacobian(state_data, t)"
            )
        self.rtol = rtol
        self.atol = atol
        self.dt_min = dt_min
        self.dt_max = dt_max
        self.adaptive = adaptive

    def make_stepper(self, state, dt: float | None = None):
        """Create the stepping function ``stepper(state, t_start, t_end) -> t``."""
        self._select_backend(state)
        rhs = self.backend.make_pde_rhs(self.pde, state)
        shape = state.data.shape
        size = int(np.prod(shape))
        identity = sparse.identity(size, format="csc")
        info: dict[str, Any] = self.info
        info.update(
            dt=dt,
            steps=0,
            steps_rejected=0,
            lu_factorizations=0,
            dt_adaptive=True,
            stochastic=False,
            dt_statistics=OnlineStatistics(),
        )
        post_step_hook = self._make_post_step_hook(state)
        if not self.adaptive and not dt:
            raise ValueError("fixed steps (adaptive=False) need a time step dt")
        current = {"dt": float(dt) if dt else 1e-6}

        def rate(y: np.ndarray, t: float) -> np.ndarray:
            return np.asarray(rhs(y.reshape(shape), t), dtype=float).reshape(-1)

        def step(y: np.ndarray, t: float, tau: float):
            jac = sparse.csc_matrix(self.pde.jacobian(y.reshape(shape), t))
            lu = splu(sparse.csc_matrix(identity - (GAMMA * tau) * jac))
            info["lu_factorizations"] += 1
            f0 = rate(y, t)
            k1 = lu.solve(f0)
            f1 = rate(y + tau * k1, t + tau)
            k2 = lu.solve(f1 - 2 * k1)
            y_new = y + tau * (1.5 * k1 + 0.5 * k2)
            err = 0.5 * tau * (k1 + k2)
            scale = self.atol + self.rtol * np.maximum(np.abs(y), np.abs(y_new))
            err_norm = float(np.sqrt(np.mean((err / scale) ** 2)))
            return y_new, err_norm

        def stepper(field, t_start: float, t_end: float) -> float:
            y = np.array(field.data, dtype=float).reshape(-1)
            t = t_start
            post_data = info["post_step_data"]
            while t < t_end - 1e-12 * max(1.0, abs(t_end)):
                tau = min(current["dt"], t_end - t)
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                    y_new, err = step(y, t, tau)
                if not (np.isfinite(err) and np.all(np.isfinite(y_new))):
                    err = math.inf
                elif not self.adaptive:
                    err = min(err, 1.0)  # fixed steps: accept every finite step
                if err <= 1:
                    t += tau
                    y = y_new
                    data, post_data = post_step_hook(y.reshape(shape), t, post_data)
                    y = np.asarray(data, dtype=float).reshape(-1)
                    info["steps"] += 1
                    info["dt_statistics"].add(tau)
                    factor = 5.0 if err == 0 else min(5.0, 0.9 * err**-0.5)
                    if self.adaptive and (tau == current["dt"] or factor < 1):
                        current["dt"] = min(self.dt_max, tau * max(0.2, factor))
                else:
                    info["steps_rejected"] += 1
                    factor = 0.2 if not np.isfinite(err) else max(0.2, 0.9 * err**-0.5)
                    current["dt"] = tau * factor
                    if current["dt"] < self.dt_min:
                        field.data[:] = y.reshape(shape)
                        raise SolverInstability(self._describe(y, t, tau, shape))
            info["post_step_data"] = post_data
            info["dt"] = current["dt"]
            field.data[:] = y.reshape(shape)
            return t

        return stepper

    def _describe(self, y: np.ndarray, t: float, tau: float, shape) -> str:
        msg = (
            f"step size fell below dt_min={self.dt_min:g} at t={t:.6g} (last tried "
            f"{tau:.3g}): the integration is unstable or the problem is ill-posed"
        )
        describe = getattr(self.pde, "describe_instability", None)
        if describe is not None:
            detail = describe(y.reshape(shape), t)
            if detail:
                msg += f"; {detail}"
        return msg
