r"""A linearly implicit, adaptive solver for stiff py-pde problems.

The solver knows nothing about filaments: it asks the PDE for its right-hand side
(through py-pde's backend, so the compiled rate is used when available) and for a
sparse Jacobian ``pde.jacobian(state_data, t)``. Each step is a Rosenbrock-W method:
by default the four-stage, third-order ROS34PW2 (:data:`ROS34PW2`), or the two-stage
ROS2 of Verwer, Spee, Blom & Hundsdorfer (SIAM J. Sci. Comput. 20, 1999), L-stable
and second order for any Jacobian approximation:

.. math::
    (I - \gamma \tau J)\,k_1 = f(y_n), \qquad
    (I - \gamma \tau J)\,k_2 = f(y_n + \tau k_1) - 2 k_1, \qquad
    y_{n+1} = y_n + \tfrac{3}{2}\tau k_1 + \tfrac{1}{2}\tau k_2,

with :math:`\gamma = 1 + 1/\sqrt{2}`. Either takes one LU factorisation of
:math:`I - \gamma\tau J` per step, banded (LAPACK) or sparse (SuperLU), see
:mod:`bundling_pde.numerics.linsolve`. The embedded solution (for ROS2 the linearly implicit
Euler :math:`y_n + \tau k_1`, error estimate :math:`\tfrac{1}{2}\tau(k_1 + k_2)`)
controls the step to ``atol + rtol |y|``. The integrator keeps its step size across
py-pde's tracker intervals (it overrides ``make_stepper``), so a run at steady state
takes few steps.

Registered with py-pde as ``solver="rosenbrock"``.

.. autosummary::
   :nosignatures:

   RosenbrockSolver
   SolverInstability
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from pde.solvers.base import SolverBase
from pde.tools.math import OnlineStatistics
from scipy import sparse

from .interrupt import RunStopped
from .linsolve import ShiftedFactorizer

GAMMA = 1 + 1 / math.sqrt(2)
"""float: the ROS2 parameter, which makes the method L-stable"""

ROS34PW2 = {
    "gamma": 4.3586652150845900e-01,
    "a": [
        [],
        [8.7173304301691801e-01],
        [8.4457060015369423e-01, -1.1299064236484185e-01],
        [0.0, 0.0, 1.0],
    ],
    "g": [
        [],
        [-8.7173304301691801e-01],
        [-9.0338057013044082e-01, 5.4180672388095326e-02],
        [2.4212380706095346e-01, -1.2232505839045147e00, 5.4526025533510214e-01],
    ],
    "b": [
        2.4212380706095346e-01,
        -1.2232505839045147e00,
        1.5452602553351020e00,
        4.3586652150845900e-01,
    ],
    "b_embedded": [
        3.7810903145819369e-01,
        -9.6042292212423178e-02,
        0.5,
        2.1793326075422950e-01,
    ],
}
r"""dict: ROS34PW2 (Rang & Angermann, BIT 45, 2005): a Rosenbrock-W method of order
three with an embedded method of order two, four stages, L-stable and stiffly
accurate. Stage i solves :math:`(I - \gamma\tau J) k_i = \tau f(y + \sum_j a_{ij}
k_j) + \tau J \sum_j g_{ij} k_j`; :math:`y_{n+1} = y_n + \sum_i b_i k_i`."""

SCHEMES = {"ros2": 2, "ros34pw2": 3}
"""dict: available schemes and their orders"""


class SolverInstability(RuntimeError):
    """The integration could not continue: step size collapse or non-finite state."""


class RosenbrockSolver(SolverBase):
    """Adaptive Rosenbrock-W solver (ROS2) using the PDE's sparse Jacobian.

    The PDE must provide ``jacobian(state_data, t)`` returning a sparse matrix of the
    flattened state. On the numpy backend a PDE may also offer ``rate_array(state_data,
    t)``, its rate on raw arrays, which spares py-pde's wrapping of fields. A step whose stages are not finite is rejected and retried with a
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
        scheme: str = "ros34pw2",
        linear_solver: str = "auto",
        step_monitor: Callable[[float, float], str | None] | None = None,
    ):
        r"""
        Args:
            pde (:class:`~pde.pdes.base.PDEBase`): the PDE, with a ``jacobian`` method
            backend (str): backend of the right-hand side (py-pde's choice by default)
            rtol (float): relative tolerance of the local error
            atol (float): absolute tolerance of the local error
            dt_min (float): smallest step before the run is declared unstable
            dt_max (float): largest step
            adaptive (bool): control the step by the error estimate; `False` takes
                fixed steps of the `dt` given to ``solve`` (for order studies)
            scheme (str): ``"ros34pw2"`` (third order, default) or ``"ros2"``
            linear_solver (str): factorisation of :math:`I - \gamma\tau J`:
                ``"banded"``, ``"splu"`` or ``"auto"`` (banded when narrow; see
                :mod:`bundling_pde.numerics.linsolve`)
            step_monitor (callable): ``step_monitor(t, dt)``, called after every
                step attempt; when it returns a reason (not `None`) the run ends
                at that step with :class:`~bundling_pde.numerics.interrupt.RunStopped`
                (the state and ``info["t_stopped"]`` hold the last accepted step;
                see :class:`~bundling_pde.numerics.interrupt.StepMonitor`)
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
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {sorted(SCHEMES)}, got {scheme!r}")
        self.scheme = scheme
        self.order = SCHEMES[scheme]
        ShiftedFactorizer(method=linear_solver)  # ValueError for an unknown method
        self.linear_solver = linear_solver
        if step_monitor is not None and not callable(step_monitor):
            raise TypeError("step_monitor must be callable(t, dt) or None")
        self.step_monitor = step_monitor

    def make_stepper(self, state, dt: float | None = None):
        """Create the stepping function ``stepper(state, t_start, t_end) -> t``."""
        self._select_backend(state)
        shape = state.data.shape
        rate_array = getattr(self.pde, "rate_array", None)
        if self.backend.name == "numpy" and rate_array is not None:
            rhs = rate_array  # the PDE's numpy rate on raw arrays: no field wrapping
        else:
            rhs = self.backend.make_pde_rhs(self.pde, state)
        factorizer = ShiftedFactorizer(method=self.linear_solver)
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
        monitor = self.step_monitor

        def rate(y: np.ndarray, t: float) -> np.ndarray:
            return np.asarray(rhs(y.reshape(shape), t), dtype=float).reshape(-1)

        def factorize(y: np.ndarray, t: float, tau: float, gamma: float):
            jac = sparse.csc_matrix(self.pde.jacobian(y.reshape(shape), t))
            info["lu_factorizations"] += 1
            solve = factorizer(jac, gamma * tau)
            info["linear_solver"] = "banded" if factorizer.banded else "splu"
            return jac, solve

        def error_norm(err, y, y_new):
            scale = self.atol + self.rtol * np.maximum(np.abs(y), np.abs(y_new))
            return float(np.sqrt(np.mean((err / scale) ** 2)))

        def step_ros2(y: np.ndarray, t: float, tau: float):
            _, solve = factorize(y, t, tau, GAMMA)
            k1 = solve(rate(y, t))
            k2 = solve(rate(y + tau * k1, t + tau) - 2 * k1)
            y_new = y + tau * (1.5 * k1 + 0.5 * k2)
            return y_new, error_norm(0.5 * tau * (k1 + k2), y, y_new)

        def step_ros34pw2(y: np.ndarray, t: float, tau: float):
            tab = ROS34PW2
            jac, solve = factorize(y, t, tau, tab["gamma"])
            ks: list[np.ndarray] = []
            for a_row, g_row in zip(tab["a"], tab["g"], strict=True):
                arg = y + sum((a * k for a, k in zip(a_row, ks, strict=False)), 0.0)
                c = sum(a_row)
                rhs = tau * rate(arg, t + c * tau)
                if ks:
                    rhs += tau * (
                        jac @ sum(g * k for g, k in zip(g_row, ks, strict=True))
                    )
                ks.append(solve(rhs))
            y_new = y + sum(b * k for b, k in zip(tab["b"], ks, strict=True))
            err = sum(
                (b - e) * k
                for b, e, k in zip(tab["b"], tab["b_embedded"], ks, strict=True)
            )
            return y_new, error_norm(err, y, y_new)

        step = step_ros2 if self.scheme == "ros2" else step_ros34pw2
        exponent = -1.0 / self.order  # error estimate is O(tau^order)

        def stepper(field, t_start: float, t_end: float) -> float:
            y = np.array(field.data, dtype=float).reshape(-1)
            t = t_start
            post_data = info["post_step_data"]
            while t < t_end - 1e-12 * max(1.0, abs(t_end)):
                tau = min(current["dt"], t_end - t)
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                    y_new, err = step(y, t, tau)
                if not (np.isfinite(err) and np.all(np.isfinite(y_new))):
                    if not self.adaptive:  # fixed steps: never shrink silently
                        field.data[:] = y.reshape(shape)
                        raise SolverInstability(
                            f"fixed step dt={tau:.3g} gave a non-finite state at "
                            f"t={t:.6g}; use a smaller dt or adaptive steps"
                        )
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
                    factor = 5.0 if err == 0 else min(5.0, 0.9 * err**exponent)
                    if self.adaptive and (tau == current["dt"] or factor < 1):
                        current["dt"] = min(self.dt_max, tau * max(0.2, factor))
                else:
                    info["steps_rejected"] += 1
                    factor = (
                        0.2 if not np.isfinite(err) else max(0.2, 0.9 * err**exponent)
                    )
                    current["dt"] = tau * factor
                    if current["dt"] < self.dt_min:
                        field.data[:] = y.reshape(shape)
                        raise SolverInstability(self._describe(y, t, tau, shape))
                if monitor is not None and (reason := monitor(t, current["dt"])):
                    field.data[:] = y.reshape(shape)
                    info["post_step_data"] = post_data
                    info["t_stopped"] = t
                    info["dt"] = current["dt"]
                    raise RunStopped(f"stopped at t={t:.6g} ({reason})")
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
