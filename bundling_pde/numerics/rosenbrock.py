r"""A linearly implicit, adaptive solver for stiff py-pde problems.

The solver knows nothing about filaments: it asks the PDE for its right-hand side and
for a Jacobian ``pde.jacobian(state_data, t)``, sparse or a dense array; a PDE without
one (any py-pde PDE) gets the automatic sparse Jacobian of
:mod:`bundling_pde.numerics.autojac`, coloured finite differences of its rate
(``jacobian="auto"``, the default; ``"fd"`` takes it for every PDE, ``"analytic"``
requires the PDE's). Each step is a Rosenbrock method of
:mod:`bundling_pde.numerics.tableaus`: the four-stage, third-order ROS34PW2, the
two-stage, second-order ROS2 or the eight-stage, fifth-order Rodas5P;
``scheme="auto"`` (the default) takes Rodas5P on the compiled engine at tight
tolerances and ROS34PW2 elsewhere. ROS34PW2 and ROS2 are W-methods: their order holds
for any approximation :math:`W` of the Jacobian. Rodas5P is not: it is given the
exact Jacobian and a factorisation for its own step at every step. All three are
L-stable for :math:`W = J`.
They are written in the transformed form of Hairer & Wanner (Solving ODEs II, IV.7),
which needs no products with the Jacobian,

.. math::
    (I - \gamma\tau W)\,U_i = \tau f\Big(y_n + \sum_{j<i} a_{ij} U_j\Big)
        + \sum_{j<i} s_{ij} U_j, \qquad
    y_{n+1} = y_n + \sum_i m_i U_i,

and the embedded solution :math:`y_n + \sum_i \hat m_i U_i` controls the step to
``atol + rtol |y|``.

Because a W-method may use a Jacobian that is not exact, the solver (for the
W-methods) keeps the Jacobian
and the LU factorisation of :math:`I - \gamma\tau_\text{LU} W` across steps
(:class:`_Integration`): a Jacobian is evaluated again after a rejected step or once it
has served `jacobian_reuse` steps, and the LU is redone for a new Jacobian or when the
ratio :math:`\tau/\tau_\text{LU}` of the step to the factorised one leaves the
scheme's window (:func:`~bundling_pde.numerics.tableaus.lu_window`, [0.5, 1.4] for ROS34PW2): in between, the stale
step size only rescales :math:`W` to :math:`cJ`, :math:`c = \tau_\text{LU}/\tau`,
which keeps the order of a W-method and, inside the window, its A-stability
(:func:`~bundling_pde.numerics.tableaus.w_stability`). The factorisation is banded (LAPACK) or
sparse (SuperLU) for a sparse Jacobian, dense LU (LAPACK) or through the Hessenberg
form for a dense one, see :mod:`bundling_pde.numerics.linsolve`. With the Hessenberg
form a new step size costs only :math:`O(m^2)`, so there every step is factorised
for its own step size (a window of 1). The integrator keeps its
step size and its factorisation across py-pde's tracker intervals (it overrides
``make_stepper``), so a run at steady state takes few steps.

On the numpy backend the right-hand side is the PDE's compiled rate when it offers one
(``make_evolution_rate(state, "numba")``, a module-level kernel compiled once and
cached on disk, called directly without py-pde's per-solve compilation), else its
numpy ``rate_array``, else py-pde's rate. A py-pde PDE without ``rate_array`` has its
compiled rate made by py-pde (``make_pde_rhs(state, backend="numba")``).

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

from .autojac import check_mode, make_jacobian
from .compiled_rosenbrock import compiled_integration
from .dense_output import Lookahead
from .interrupt import RunStopped
from .linsolve import ShiftedFactorizer, as_matrix
from .tableaus import SCHEMES, check_scheme, choose_scheme, lu_window
from .validate import positive

ENGINES = ("auto", "compiled", "python")
"""tuple: the choices of ``RosenbrockSolver(engine=...)``"""

PROBATION = 20
"""int: accepted steps with a fresh Jacobian at every step after a step with a kept
Jacobian was rejected"""


class SolverInstability(RuntimeError):
    """The integration could not continue: step size collapse or non-finite state."""


class RosenbrockSolver(SolverBase):
    """Adaptive Rosenbrock-W solver (ROS34PW2 by default) for any py-pde PDE.

    The Jacobian is the PDE's ``jacobian(state_data, t)`` (a sparse matrix or a
    dense :class:`numpy.ndarray` of the flattened state) when it has one, else the
    automatic sparse one of :mod:`bundling_pde.numerics.autojac` (see `jacobian`);
    ``info["jacobian"]`` says which was used. On the numpy backend the
    solver calls the PDE's compiled rate (``make_evolution_rate(state, "numba")``)
    directly when it has one and `compiled_rate` is set, else its numpy
    ``rate_array(state_data, t)`` when it has one (either spares py-pde's wrapping of
    fields). A step whose stages are not finite
    is rejected and retried with a smaller step; when the step falls below `dt_min`
    the run stops with :class:`SolverInstability`, naming the time and, if the PDE
    offers ``describe_instability``, where the state went wrong.
    """

    name = "rosenbrock"
    accepts_step_monitor = True
    """bool: the solver takes the option ``step_monitor`` (see :func:`~bundling_pde.solve.core.solve`)"""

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
        scheme: str = "auto",
        linear_solver: str = "auto",
        jacobian_reuse: int = 10,
        compiled_rate: bool = True,
        engine: str = "auto",
        step_monitor: Callable[[float, float], str | None] | None = None,
        jacobian: str = "auto",
        t_stop: float | None = None,
    ):
        r"""
        Args:
            pde (:class:`~pde.pdes.base.PDEBase`): the PDE
            backend (str): backend of the right-hand side (py-pde's choice by default)
            rtol (float): relative tolerance of the local error
            atol (float): absolute tolerance of the local error
            dt_min (float): smallest step before the run is declared unstable
            dt_max (float): largest step
            adaptive (bool): control the step by the error estimate; `False` takes
                fixed steps of the `dt` given to ``solve`` (for order studies)
            scheme (str): ``"rodas5p"``, ``"ros34pw2"``, ``"ros2"`` or ``"auto"``
                (default, :func:`~bundling_pde.numerics.tableaus.choose_scheme`)
            linear_solver (str): factorisation of :math:`I - \gamma\tau J`:
                ``"banded"`` (LAPACK banded LU), ``"splu"`` (SuperLU), ``"dense"``
                (LAPACK dense LU), ``"hessenberg"`` (the Hessenberg form of each
                Jacobian, refactorised in :math:`O(m^2)` at every step size) or
                ``"auto"``: for a sparse Jacobian banded when narrow, else SuperLU;
                for a dense one (the nonlocal model) the dense LU (see
                :mod:`bundling_pde.numerics.linsolve`)
            jacobian_reuse (int): most accepted steps one Jacobian serves (1: a fresh
                Jacobian and LU at every step, the classical Rosenbrock method); a
                scheme that is not a W-method (Rodas5P) always takes 1
            compiled_rate (bool): on the numpy backend, use the PDE's compiled rate
                kernel when it offers one
            engine (str): ``"auto"`` (default): the whole step loop in numba where
                it can run (:mod:`bundling_pde.numerics.compiled_rosenbrock`: the local
                models on numpy, banded), else ``"python"``, the loop of this module
                (any PDE); ``"compiled"`` or an error; ``info["engine"]`` says which
            step_monitor (callable): ``step_monitor(t, dt)``, called after every
                step attempt; when it returns a reason (not `None`) the run ends
                at that step with :class:`~bundling_pde.numerics.interrupt.RunStopped`
                (the state and ``info["t_stopped"]`` hold the last accepted step;
                see :class:`~bundling_pde.numerics.interrupt.StepMonitor`)
            jacobian (str): ``"analytic"`` (the PDE's), ``"fd"`` (automatic,
                :mod:`~bundling_pde.numerics.autojac`) or ``"auto"`` (analytic if any)
            t_stop (float): the run's final time, if known: adaptive steps then go
                past tracker times (see :mod:`~bundling_pde.numerics.dense_output`)
        """
        super().__init__(pde, backend=backend)
        rtol, atol = positive("rtol", rtol), positive("atol", atol)
        dt_min = positive("dt_min", dt_min)
        if not dt_min < dt_max:
            raise ValueError(f"need 0 < dt_min < dt_max, got {dt_min}, {dt_max}")
        self.jacobian = check_mode(pde, jacobian, who="RosenbrockSolver")
        _check_options(engine, step_monitor, jacobian_reuse)
        ShiftedFactorizer(method=linear_solver)  # ValueError for an unknown method
        self.rtol, self.atol = rtol, atol
        self.dt_min, self.dt_max = dt_min, dt_max
        self.adaptive = adaptive
        self.scheme = check_scheme(scheme)
        self._pick_scheme(compiled=False)
        self.linear_solver = linear_solver
        self.jacobian_reuse = jacobian_reuse
        self.compiled_rate = compiled_rate
        self.engine, self.step_monitor = engine, step_monitor
        self.t_stop = None if t_stop is None else float(t_stop)

    def make_stepper(self, state, dt: float | None = None):
        """Create the stepping function ``stepper(state, t_start, t_end) -> t``."""
        self._select_backend(state)
        if not self.adaptive and not dt:
            raise ValueError("fixed steps (adaptive=False) need a time step dt")
        self.info.update(
            dt=dt,
            steps=0,
            steps_rejected=0,
            jacobian_evaluations=0,
            lu_factorizations=0,
            dt_adaptive=self.adaptive,
            stochastic=False,
            dt_statistics=OnlineStatistics(),
        )
        hook = self._make_post_step_hook(state)
        if self.engine != "python" and self.jacobian != "fd":
            self._pick_scheme(compiled=True)
            control = (*lu_window(self.tableau), PROBATION, self._reuse())
            integration, why = compiled_integration(
                self, state, hook, dt, control=control, error=SolverInstability
            )
            if integration is not None:
                self.info["jacobian"] = "analytic"  # the model's compiled Jacobian
                return integration.advance
            if self.engine == "compiled":
                raise ValueError(f"engine='compiled' cannot run here: {why}")
        if self.engine == "compiled":
            raise ValueError("engine='compiled' needs the analytic Jacobian, not 'fd'")
        self.info["engine"] = "python"
        self._pick_scheme(compiled=False)
        rate = self._make_rate(state)
        jac, self.info["jacobian"] = make_jacobian(self.pde, rate, state, self.jacobian)
        integration = _Integration(self, state, rate, hook, dt)
        integration.jacobian = jac
        return integration.advance

    def _pick_scheme(self, *, compiled: bool) -> None:
        """The tableau of `scheme` for the engine (see
        :func:`~bundling_pde.numerics.tableaus.choose_scheme`)."""
        name = choose_scheme(self.scheme, self.rtol, compiled=compiled)
        self.tableau = SCHEMES[name]
        self.order = self.tableau.order
        self.info["scheme"] = name

    def _reuse(self) -> int:
        """Most accepted steps a Jacobian serves: 1 unless a W-method."""
        return self.jacobian_reuse if self.tableau.w_method else 1

    def _make_rate(self, state):
        """The right-hand side on raw arrays of the state's shape."""
        pde = self.pde
        if self.backend.name == "numpy":
            if self.compiled_rate:
                try:
                    if getattr(pde, "rate_array", None) is not None:  # a raw kernel
                        rate = pde.make_evolution_rate(state, "numba")
                    else:  # py-pde's own PDEs: compiled by py-pde's numba backend
                        rate = pde.make_pde_rhs(state, backend="numba")
                except (NotImplementedError, AttributeError, TypeError):
                    rate = None
                if rate is not None:
                    self.info["rate"] = "compiled"
                    return rate
            if getattr(pde, "rate_array", None) is not None:
                self.info["rate"] = "rate_array"
                return pde.rate_array  # the PDE's numpy rate: no field wrapping
        self.info["rate"] = "py-pde"
        return self.backend.make_pde_rhs(pde, state)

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


def _check_options(engine, step_monitor, jacobian_reuse) -> None:
    """ValueError / TypeError naming an option of :class:`RosenbrockSolver` out of
    its range."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if step_monitor is not None and not callable(step_monitor):
        raise TypeError("step_monitor must be callable(t, dt) or None")
    if not (isinstance(jacobian_reuse, int) and jacobian_reuse >= 1):
        raise ValueError(
            f"jacobian_reuse must be an integer >= 1, got {jacobian_reuse!r}"
        )


class _Integration:
    """One integration by :class:`RosenbrockSolver`: the step size, the Jacobian and
    its factorisation, kept from one tracker interval to the next.

    The work of one step is split into named parts: :meth:`factorization` (Jacobian
    and LU, reused when allowed), :meth:`attempt` (the stages and the error estimate),
    :meth:`accept` and :meth:`reject` (step-size control), and :meth:`advance` (the
    loop py-pde calls between tracker times).
    """

    def __init__(self, solver: RosenbrockSolver, state, rate, post_step_hook, dt):
        self.solver = solver
        self.tab = solver.tableau
        self.info: dict[str, Any] = solver.info
        self.shape = state.data.shape
        self.size = int(np.prod(self.shape))
        self._rate = rate
        self.post_step_hook = post_step_hook
        self.factorizer = ShiftedFactorizer(method=solver.linear_solver)
        self.window = lu_window(self.tab)
        self.jacobian = getattr(
            solver.pde, "jacobian", None
        )  # the caller may set another
        self.tau = float(dt) if dt else 1e-6  # the next step to try
        self.jac: sparse.csc_matrix | np.ndarray | None = None
        self.jac_age = 0  # accepted steps since the Jacobian was evaluated
        self.reuse = solver._reuse()  # steps a Jacobian may serve now
        self.probation = 0  # accepted steps left with fresh Jacobians after a miss
        self.solve = None
        self.tau_lu = math.nan  # the step the LU was made for
        self.stages = np.empty((self.tab.stages, self.size))
        self.ahead = Lookahead(lambda: self.rate, self.shape)
        self.exponent = -1.0 / self.tab.order  # the error estimate is O(tau^order)

    def rate(self, y: np.ndarray, t: float) -> np.ndarray:
        return np.asarray(self._rate(y.reshape(self.shape), t), dtype=float).ravel()

    def factorization(self, y: np.ndarray, t: float, tau: float):
        """``solve`` for :math:`I - \\gamma\\tau_{LU} W`: the kept one when the
        Jacobian may still serve and ``tau / tau_LU`` lies in the scheme's
        :func:`~bundling_pde.numerics.tableaus.lu_window` (equals 1 when a new shift is cheap, the Hessenberg
        form), else a new Jacobian and/or LU."""
        fresh = self.jac is None or self.jac_age >= self.reuse
        if fresh:
            self.jac = as_matrix(self.jacobian(y.reshape(self.shape), t))
            self.jac_age = 0
            self.info["jacobian_evaluations"] += 1
        ratio = tau / self.tau_lu if self.tau_lu > 0 else math.inf
        cheap = self.factorizer.cheap_shift  # a new step costs no new LU
        low, high = (1.0, 1.0) if cheap else self.window
        if fresh or not low <= ratio <= high:
            self.solve = self.factorizer(self.jac, self.tab.gamma * tau)
            self.tau_lu = tau
            self.info["lu_factorizations"] += 1
            self.info["linear_solver"] = self.factorizer.kind
        return self.solve

    def attempt(self, y: np.ndarray, t: float, tau: float) -> tuple[np.ndarray, float]:
        """One step of the W-method from (t, y): the new state and the error norm."""
        tab, u = self.tab, self.stages
        solve = self.factorization(y, t, tau)
        for i in range(tab.stages):
            arg = y + tab.a[i, :i] @ u[:i] if i else y
            rhs = tau * self.rate(arg, t + tab.c[i] * tau)
            if i:
                rhs += tab.s[i, :i] @ u[:i]
            u[i] = solve(rhs)
        y_new = y + tab.m @ u
        scale = self.solver.atol + self.solver.rtol * np.maximum(abs(y), abs(y_new))
        err = (tab.e @ u) / scale
        return y_new, math.sqrt(float(np.dot(err, err)) / self.size)

    def accept(self, tau: float, err: float) -> None:
        """Count the step and propose the next one (which keeps the LU while it
        stays in the scheme's :func:`~bundling_pde.numerics.tableaus.lu_window`)."""
        self.info["steps"] += 1
        self.info["dt_statistics"].add(tau)
        self.jac_age += 1
        if self.probation:
            self.probation -= 1
            if not self.probation:
                self.reuse = self.solver._reuse()
        if not self.solver.adaptive:
            return
        factor = 5.0 if err == 0 else min(5.0, 0.9 * err**self.exponent)
        if tau < self.tau and factor >= 1:  # a step cut short by the interval end
            return
        self.tau = min(self.solver.dt_max, tau * max(0.2, factor))

    def reject(self, y, t: float, tau: float, err: float) -> None:
        """Shrink the step; a Jacobian older than this step is evaluated anew."""
        self.info["steps_rejected"] += 1
        factor = max(0.2, 0.9 * err**self.exponent) if math.isfinite(err) else 0.2
        self.tau = tau * factor
        if self.jac_age > 0:  # the Jacobian is older than this step: renew it,
            self.jac_age = self.reuse  # and take fresh ones for a while
            self.reuse, self.probation = 1, PROBATION
        if self.tau < self.solver.dt_min:
            raise SolverInstability(self.solver._describe(y, t, tau, self.shape))

    def advance(self, field, t_start: float, t_end: float) -> float:
        """Integrate `field` in place from `t_start` to `t_end`; returns the time.
        With ``t_stop`` the steps go past `t_end` (cut only at ``t_stop``) and the
        state at `t_end` is interpolated (:mod:`~bundling_pde.numerics.dense_output`)."""
        if self.ahead.resumes(field, t_start):
            y, t = self.y_end, self.t_end  # the state of the last step
        else:
            y, t = np.array(field.data, dtype=float).ravel(), t_start
            self.last_step = (t, y)
        limit = self.limit(t_end)
        post_data = self.info["post_step_data"]
        adaptive = self.solver.adaptive
        monitor = self.solver.step_monitor
        try:
            while t < t_end - 1e-12 * max(1.0, abs(t_end)):
                tau = min(self.tau, limit - t)
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                    y_new, err = self.attempt(y, t, tau)
                if not (math.isfinite(err) and np.all(np.isfinite(y_new))):
                    if not adaptive:  # fixed steps: never shrink silently
                        raise SolverInstability(
                            f"fixed step dt={tau:.3g} gave a non-finite state at "
                            f"t={t:.6g}; use a smaller dt or adaptive steps"
                        )
                    err = math.inf
                elif not adaptive:
                    err = min(err, 1.0)  # fixed steps: accept every finite step
                if err <= 1:
                    self.last_step = (t, y)  # the start of the latest step
                    t += tau
                    data, post_data = self.post_step_hook(
                        y_new.reshape(self.shape), t, post_data
                    )
                    y = np.asarray(data, dtype=float).ravel()
                    self.accept(tau, err)
                else:
                    self.reject(y, t, tau, err)
                if monitor is not None and (reason := monitor(t, self.tau)):
                    self.info["post_step_data"] = post_data
                    self.info["t_stopped"] = t
                    self.info["dt"] = self.tau
                    raise RunStopped(f"stopped at t={t:.6g} ({reason})")
        finally:
            field.data[:] = y.reshape(self.shape)
            self.ahead.out = None
        self.info["post_step_data"] = post_data
        self.info["dt"] = self.tau
        self.y_end, self.t_end = y, t
        return self.ahead.write(field, t_end, *self.last_step, t, y)

    def limit(self, t_end: float) -> float:
        """Where steps are cut: `t_end`, or ``t_stop`` beyond it (adaptive steps)."""
        stop = self.solver.t_stop
        if stop is None or not self.solver.adaptive:
            return t_end
        return max(stop, t_end)
