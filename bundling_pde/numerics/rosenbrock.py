r"""A linearly implicit, adaptive solver for stiff py-pde problems.

The solver knows nothing about filaments: it asks the PDE for its right-hand side and
for a Jacobian ``pde.jacobian(state_data, t)``, sparse or a dense array; a PDE without
one (any py-pde PDE) gets the automatic sparse Jacobian of
:mod:`bundling_pde.numerics.autojac`, coloured finite differences of its rate
(``jacobian="auto"``, the default; ``"fd"`` takes it for every PDE, ``"analytic"``
requires the PDE's). Each step is
a Rosenbrock-W method: by default the four-stage, third-order ROS34PW2 (:data:`ROS34PW2`), or the
two-stage, second-order ROS2 (:data:`ROS2`). Both are W-methods: their order holds for
any approximation :math:`W` of the Jacobian, and both are L-stable for :math:`W = J`.
They are written in the transformed form of Hairer & Wanner (Solving ODEs II, IV.7),
which needs no products with the Jacobian,

.. math::
    (I - \gamma\tau W)\,U_i = \tau f\Big(y_n + \sum_{j<i} a_{ij} U_j\Big)
        + \sum_{j<i} s_{ij} U_j, \qquad
    y_{n+1} = y_n + \sum_i m_i U_i,

and the embedded solution :math:`y_n + \sum_i \hat m_i U_i` controls the step to
``atol + rtol |y|``.

Because a W-method may use a Jacobian that is not exact, the solver keeps the Jacobian
and the LU factorisation of :math:`I - \gamma\tau_\text{LU} W` across steps
(:class:`_Integration`): a Jacobian is evaluated again after a rejected step or once it
has served `jacobian_reuse` steps, and the LU is redone for a new Jacobian or when the
step differs from the factorised one by more than 20 % (in between, the stale step
size only rescales :math:`W`, which the W-method allows; a small growth of the step is
not taken, so as to keep the factorisation). The factorisation is banded (LAPACK) or
sparse (SuperLU) for a sparse Jacobian, dense LU (LAPACK) or through the Hessenberg
form for a dense one, see :mod:`bundling_pde.numerics.linsolve`. With the Hessenberg
form a new step size costs only :math:`O(m^2)`, so there every step is factorised
for its own step size (no 20 % hold, no declined growth). The integrator keeps its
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
from .interrupt import RunStopped
from .linsolve import ShiftedFactorizer, as_matrix
from .validate import positive

ROS34PW2_COEFFICIENTS = {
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
r"""dict: ROS34PW2 (Rang & Angermann, BIT 45, 2005) in its original form: stage i
solves :math:`(I - \gamma\tau J) k_i = \tau f(y + \sum_j a_{ij} k_j) + \tau J \sum_j
g_{ij} k_j`; :math:`y_{n+1} = y_n + \sum_i b_i k_i`. A W-method of order three with
an embedded method of order two, four stages, L-stable and stiffly accurate."""


class Tableau:
    r"""A Rosenbrock-W method in the transformed form (see the module docstring).

    Attributes:
        gamma (float): the diagonal :math:`\gamma`
        a (:class:`numpy.ndarray`): stage arguments :math:`a_{ij}` (strictly lower)
        s (:class:`numpy.ndarray`): stage couplings :math:`s_{ij}` (strictly lower)
        c (:class:`numpy.ndarray`): stage times, as fractions of the step
        m (:class:`numpy.ndarray`): weights of the solution
        e (:class:`numpy.ndarray`): weights of the error estimate
            :math:`m - \hat m`
        order (int): order of the solution (the embedded one has ``order - 1``)
    """

    def __init__(self, gamma, a, s, c, m, e, order):
        self.gamma = float(gamma)
        self.a, self.s = np.asarray(a, float), np.asarray(s, float)
        self.c, self.m, self.e = (np.asarray(v, float) for v in (c, m, e))
        self.order = order
        self.stages = len(self.m)

    @classmethod
    def from_standard(cls, gamma, a, g, b, b_embedded, order) -> Tableau:
        r"""Transform the form :math:`(I - \gamma\tau J) k_i = \tau f(y + \sum a_{ij}
        k_j) + \tau J \sum g_{ij} k_j` with :math:`U = \Gamma k`, :math:`\Gamma =
        \gamma I + (g_{ij})`: :math:`a \Gamma^{-1}`, :math:`s = \gamma(\gamma^{-1} I -
        \Gamma^{-1})`, and weights :math:`\gamma\, b^T\Gamma^{-1}` for :math:`U/\gamma`."""
        stages = len(b)
        alpha, big_gamma = np.zeros((stages, stages)), gamma * np.eye(stages)
        for i in range(stages):
            alpha[i, : len(a[i])] = a[i]
            big_gamma[i, : len(g[i])] = g[i]
        inv = np.linalg.inv(big_gamma)
        return cls(
            gamma,
            gamma * alpha @ inv,
            gamma * (np.eye(stages) / gamma - inv),
            alpha.sum(axis=1),
            gamma * np.asarray(b) @ inv,
            gamma * (np.asarray(b) - np.asarray(b_embedded)) @ inv,
            order,
        )


ROS34PW2 = Tableau.from_standard(**ROS34PW2_COEFFICIENTS, order=3)
"""Tableau: ROS34PW2 in the transformed form (the default scheme)"""

ROS2 = Tableau(
    gamma=1 + 1 / math.sqrt(2),
    a=[[0, 0], [1, 0]],
    s=[[0, 0], [-2, 0]],
    c=[0, 1],
    m=[1.5, 0.5],
    e=[0.5, 0.5],
    order=2,
)
r"""Tableau: ROS2 of Verwer, Spee, Blom & Hundsdorfer (SIAM J. Sci. Comput. 20, 1999):
:math:`(I - \gamma\tau W) U_1 = \tau f(y_n)`, :math:`(I - \gamma\tau W) U_2 = \tau
f(y_n + U_1) - 2 U_1`, :math:`y_{n+1} = y_n + \tfrac32 U_1 + \tfrac12 U_2`, with
:math:`\gamma = 1 + 1/\sqrt2`; the embedded solution is the linearly implicit Euler
:math:`y_n + U_1`. Second order for any :math:`W`, L-stable."""

SCHEMES = {"ros2": ROS2, "ros34pw2": ROS34PW2}
"""dict: available schemes"""

ENGINES = ("auto", "compiled", "python")
"""tuple: the choices of ``RosenbrockSolver(engine=...)``"""

REFACTOR_RATIO = 1.2
"""float: a step more than this factor away from the factorised one is refactorised"""

HOLD_GROWTH = 1.2
"""float: a proposed growth of the step up to this factor is declined (the step and
its LU are kept)"""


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
        scheme: str = "ros34pw2",
        linear_solver: str = "auto",
        jacobian_reuse: int = 10,
        compiled_rate: bool = True,
        engine: str = "auto",
        step_monitor: Callable[[float, float], str | None] | None = None,
        jacobian: str = "auto",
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
            scheme (str): ``"ros34pw2"`` (third order, default) or ``"ros2"``
            linear_solver (str): factorisation of :math:`I - \gamma\tau J`:
                ``"banded"`` (LAPACK banded LU), ``"splu"`` (SuperLU), ``"dense"``
                (LAPACK dense LU), ``"hessenberg"`` (the Hessenberg form of each
                Jacobian, refactorised in :math:`O(m^2)` at every step size) or
                ``"auto"``: for a sparse Jacobian banded when narrow, else SuperLU;
                for a dense one (the nonlocal model) the dense LU (see
                :mod:`bundling_pde.numerics.linsolve`)
            jacobian_reuse (int): most accepted steps one Jacobian serves (1: a fresh
                Jacobian and LU at every step, the classical Rosenbrock method)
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
        """
        super().__init__(pde, backend=backend)
        rtol, atol = positive("rtol", rtol), positive("atol", atol)
        dt_min = positive("dt_min", dt_min)
        if not dt_min < dt_max:
            raise ValueError(f"need 0 < dt_min < dt_max, got {dt_min}, {dt_max}")
        self.jacobian = check_mode(pde, jacobian, who="RosenbrockSolver")
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {sorted(SCHEMES)}, got {scheme!r}")
        if not (isinstance(jacobian_reuse, int) and jacobian_reuse >= 1):
            raise ValueError(
                f"jacobian_reuse must be an integer >= 1, got {jacobian_reuse!r}"
            )
        ShiftedFactorizer(method=linear_solver)  # ValueError for an unknown method
        self.rtol, self.atol = rtol, atol
        self.dt_min, self.dt_max = dt_min, dt_max
        self.adaptive = adaptive
        self.scheme = scheme
        self.tableau = SCHEMES[scheme]
        self.order = self.tableau.order
        self.linear_solver = linear_solver
        self.jacobian_reuse = jacobian_reuse
        self.compiled_rate = compiled_rate
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        self.engine = engine
        if step_monitor is not None and not callable(step_monitor):
            raise TypeError("step_monitor must be callable(t, dt) or None")
        self.step_monitor = step_monitor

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
            control = (REFACTOR_RATIO, HOLD_GROWTH, PROBATION)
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
        rate = self._make_rate(state)
        jac, self.info["jacobian"] = make_jacobian(self.pde, rate, state, self.jacobian)
        integration = _Integration(self, state, rate, hook, dt)
        integration.jacobian = jac
        return integration.advance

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
        self.jacobian = getattr(
            solver.pde, "jacobian", None
        )  # the caller may set another
        self.tau = float(dt) if dt else 1e-6  # the next step to try
        self.jac: sparse.csc_matrix | np.ndarray | None = None
        self.jac_age = 0  # accepted steps since the Jacobian was evaluated
        self.reuse = solver.jacobian_reuse  # steps a Jacobian may serve now
        self.probation = 0  # accepted steps left with fresh Jacobians after a miss
        self.solve = None
        self.tau_lu = math.nan  # the step the LU was made for
        self.stages = np.empty((self.tab.stages, self.size))
        self.exponent = -1.0 / self.tab.order  # the error estimate is O(tau^order)

    def rate(self, y: np.ndarray, t: float) -> np.ndarray:
        return np.asarray(self._rate(y.reshape(self.shape), t), dtype=float).ravel()

    def factorization(self, y: np.ndarray, t: float, tau: float):
        """``solve`` for :math:`I - \\gamma\\tau_{LU} W`: the kept one when the
        Jacobian may still serve and `tau` is within :data:`REFACTOR_RATIO` of the
        factorised step (equal to it when a new shift is cheap, the Hessenberg
        form), else a new Jacobian and/or LU."""
        fresh = self.jac is None or self.jac_age >= self.reuse
        if fresh:
            self.jac = as_matrix(self.jacobian(y.reshape(self.shape), t))
            self.jac_age = 0
            self.info["jacobian_evaluations"] += 1
        ratio = tau / self.tau_lu if self.tau_lu > 0 else math.inf
        hold = 1.0 if self.factorizer.cheap_shift else REFACTOR_RATIO
        if fresh or not 1 / hold <= ratio <= hold:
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
        """Count the step and propose the next one; small growth keeps the LU."""
        self.info["steps"] += 1
        self.info["dt_statistics"].add(tau)
        self.jac_age += 1
        if self.probation:
            self.probation -= 1
            if not self.probation:
                self.reuse = self.solver.jacobian_reuse
        if not self.solver.adaptive:
            return
        factor = 5.0 if err == 0 else min(5.0, 0.9 * err**self.exponent)
        if tau < self.tau and factor >= 1:  # a step cut short by the interval end
            return
        factor = max(0.2, factor)
        if 1 <= factor <= HOLD_GROWTH and tau == self.tau_lu:
            if not self.factorizer.cheap_shift:
                return  # not worth a new factorisation
        self.tau = min(self.solver.dt_max, tau * factor)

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
        """Integrate `field` in place from `t_start` to `t_end`; returns the time."""
        y = np.array(field.data, dtype=float).ravel()
        t = t_start
        post_data = self.info["post_step_data"]
        adaptive = self.solver.adaptive
        monitor = self.solver.step_monitor
        try:
            while t < t_end - 1e-12 * max(1.0, abs(t_end)):
                tau = min(self.tau, t_end - t)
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
        self.info["post_step_data"] = post_data
        self.info["dt"] = self.tau
        return t
