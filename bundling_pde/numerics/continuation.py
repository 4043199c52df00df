r"""Pseudo-arclength continuation of :math:`F(\mathbf u, p) = 0` over callables.

A problem is a residual :math:`F(\mathbf u, p)` with its Jacobians
:math:`F_{\mathbf u}` (sparse or dense) and :math:`F_p`. A step of length
:math:`\Delta s` from :math:`\mathbf z_k = (\mathbf u_k, p_k)` with unit tangent
:math:`\mathbf t_k` predicts :math:`\mathbf z_\mathrm{pred} = \mathbf z_k + \Delta s\,
\mathbf t_k` and corrects with Newton's method
(:func:`~bundling_pde.numerics.newton.newton_solve`) on the bordered system

.. math::
    \begin{bmatrix} F_{\mathbf u} & F_p \\ \mathbf t_{k,u}^\top W & t_{k,p}
    \end{bmatrix}
    \begin{bmatrix} \delta \mathbf u \\ \delta p \end{bmatrix}
    = -\begin{bmatrix} F \\ \mathbf t_k^\top W (\mathbf z - \mathbf z_\mathrm{pred})
    \end{bmatrix},

with :math:`W = \mathrm{diag}(w, \dots, w, 1)` (the problem's ``weight`` :math:`w`,
e.g. :math:`1/M` for :math:`M` unknowns, so that :math:`\Delta s` is measured in
units of :math:`p`). The new tangent solves the same bordered matrix with right-hand
side :math:`(0, 1)`, which keeps its orientation. A fold (saddle-node) is where
:math:`t_p` changes sign; it is refined by the Illinois variant of regula falsi on
:math:`t_p` as a function of the arclength :math:`\sigma \in (0, \Delta s)` of the
step, each evaluation being one corrected point.

For a problem whose Jacobian is only approximate (``exact_jacobian=False``, e.g.
the nonlocal model near contact) the tangent is refined by central differences of
:math:`F` along it; with the approximate one the sign of :math:`t_p`, and so the
fold, can be wrong where the curve turns.

Step control: a step is accepted when the corrector converges, the tangent turns by
less than ``max_turn`` and the corrected point lies within ``max_turn`` times the step
of the prediction; otherwise the step is halved. After an accepted step it grows by
1.5 (at most three corrector iterations), stays (up to five) or halves.

.. autosummary::
   :nosignatures:

   ContinuationProblem
   StepControl
   Curve
   continue_curve
   correct
   tangent
   refine_fold
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import sparse

from .linsolve import as_sparse, factorize, is_dense, solve_linear
from .newton import SteadyStateNotFound, newton_solve
from .validate import positive

_logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ContinuationProblem:
    """The equation :math:`F(\\mathbf u, p) = 0` of a one-parameter family.

    Attributes:
        residual: :math:`F(\\mathbf u, p)` of a flat array `u` and a float `p`
        jacobian: :math:`F_{\\mathbf u}(\\mathbf u, p)`, sparse or dense
        derivative_p: :math:`F_p(\\mathbf u, p)`
        weight (float): weight :math:`w` of each unknown of `u` in the arclength
            (the parameter has weight 1)
        target: residual :math:`\\max|F|` accepted at `u` for a tolerance `tol`,
            ``target(u, tol)``; `None` accepts `tol` itself (give one that raises
            `tol` to the round-off floor of a stiff `F`)
        exact_jacobian (bool): False if `jacobian` only approximates
            :math:`F_{\\mathbf u}`: the tangents are then refined by differences of
            the residual (:func:`tangent`), which the predictor, the fold detection
            and the fold refinement need (the corrector converges with the
            approximation)
    """

    residual: Callable[[np.ndarray, float], np.ndarray]
    jacobian: Callable[[np.ndarray, float], Any]
    derivative_p: Callable[[np.ndarray, float], np.ndarray]
    weight: float = 1.0
    target: Callable[[np.ndarray, float], float] | None = None
    exact_jacobian: bool = True

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """Weighted inner product :math:`w\\, a_u \\cdot b_u + a_p b_p`."""
        return float(self.weight * np.dot(a[:-1], b[:-1]) + a[-1] * b[-1])

    def norm(self, z: np.ndarray) -> float:
        """Weighted norm :math:`\\sqrt{w |z_u|^2 + z_p^2}`."""
        return math.sqrt(self.dot(z, z))

    def tolerance(self, u: np.ndarray, tol: float) -> float:
        """The residual accepted at `u` (see `target`)."""
        return float(tol) if self.target is None else self.target(u, tol)

    def bordered(self, z: np.ndarray, t: np.ndarray):
        """The bordered matrix at `z` = (u, p) for the tangent `t`: sparse, or a
        dense array when the Jacobian is one."""
        u, p = z[:-1], float(z[-1])
        jac = self.jacobian(u, p)
        fp = np.asarray(self.derivative_p(u, p), dtype=float)
        w = np.r_[self.weight * t[:-1], t[-1]]
        if is_dense(jac):
            return np.block([[np.asarray(jac), fp[:, None]], [w[None, :]]])
        mat = sparse.bmat(
            [[as_sparse(jac), fp[:, None]], [w[None, :-1], w[-1:][None, :]]]
        )
        return sparse.csc_matrix(mat)


def tangent(
    problem: ContinuationProblem, z: np.ndarray, t_prev: np.ndarray
) -> np.ndarray:
    """Unit tangent of the curve at `z`, oriented along `t_prev`.

    .. math::
        \\begin{bmatrix} F_{\\mathbf u} & F_p \\\\ \\mathbf t_\\mathrm{prev}^\\top W
        \\end{bmatrix} \\mathbf t = \\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix},
        \\qquad \\mathbf t \\leftarrow \\mathbf t / \\|\\mathbf t\\|_W
    """
    rhs = np.zeros(len(z))
    rhs[-1] = 1.0
    mat = problem.bordered(z, t_prev)
    if problem.exact_jacobian:
        t = solve_linear(mat, rhs)
    else:
        t = _refined_tangent(problem, z, t_prev, factorize(mat), rhs)
    if not np.all(np.isfinite(t)):
        raise SteadyStateNotFound("singular bordered matrix: no tangent")
    return t / problem.norm(t)


TANGENT_STEP = 1e-5
"""float: difference step of the refined tangent, relative to max(1, max|z|)"""


def _refined_tangent(problem, z, t_prev, solve, rhs, *, max_iter=12, rtol=1e-6):
    r"""The tangent for an approximate Jacobian: iterative refinement

    .. math::
        \mathbf t \leftarrow \mathbf t - B^{-1} (A \mathbf t - \mathbf e), \qquad
        A \mathbf t = \begin{bmatrix} [F(\mathbf z + h \mathbf t)
        - F(\mathbf z - h \mathbf t)] / 2h \\ \mathbf t_\mathrm{prev}^\top W
        \mathbf t \end{bmatrix},

    with `solve` that of the factorised approximate bordered matrix B, until the update is
    below `rtol` (weighted norm) or `max_iter` iterations; each costs two residuals.
    """
    w = np.r_[problem.weight * t_prev[:-1], t_prev[-1]]
    h = TANGENT_STEP * max(1.0, float(np.abs(z).max()))

    def apply(v):
        scale = problem.norm(v)
        zp, zm = z + (h / scale) * v, z - (h / scale) * v
        diff = problem.residual(zp[:-1], float(zp[-1])) - problem.residual(
            zm[:-1], float(zm[-1])
        )
        return np.r_[diff * (scale / (2 * h)), np.dot(w, v)]

    t = solve(rhs)
    for _ in range(max_iter):
        if not np.all(np.isfinite(t)):
            break
        delta = solve(apply(t) - rhs)
        t = t - delta
        if problem.norm(delta) < rtol * problem.norm(t):
            break
    return t


def correct(
    problem: ContinuationProblem,
    z_pred: np.ndarray,
    t: np.ndarray,
    *,
    tol: float = 1e-8,
    xtol: float = 1e-7,
    max_iter: int = 10,
) -> tuple[np.ndarray, int]:
    """Newton on the bordered system in the hyperplane through `z_pred` normal to `t`.

    Args:
        problem (:class:`ContinuationProblem`): the equation
        z_pred: the predicted point (u, p)
        t: the tangent that fixes the hyperplane
        tol (float): residual target
        xtol (float): an update below `xtol` times the size of the point ends the
            iteration if the residual is below the problem's ``target`` (its
            round-off floor)
        max_iter (int): Newton iterations before giving up

    Returns:
        (z, iterations)

    Raises:
        SteadyStateNotFound: if it does not converge
    """
    w = np.r_[problem.weight * t[:-1], t[-1]]

    def augmented(z):
        return np.r_[problem.residual(z[:-1], float(z[-1])), np.dot(w, z - z_pred)]

    def at_round_off(z, delta, res):
        small = problem.norm(delta) < xtol * (1 + problem.norm(z))
        return small and res < problem.tolerance(z[:-1], tol)

    z, _, iterations = newton_solve(
        augmented,
        lambda z: problem.bordered(z, t),
        z_pred,
        target=tol,
        max_iter=max_iter,
        max_halvings=0,
        accept=at_round_off,
        context=f" (corrector at p = {z_pred[-1]:g})",
    )
    return z, iterations


def refine_fold(
    problem: ContinuationProblem,
    z: np.ndarray,
    t: np.ndarray,
    ds: float,
    tp_end: float,
    *,
    tol: float = 1e-8,
    max_iter: int = 40,
) -> np.ndarray | None:
    """The fold within a step: the point where the tangent's p-component vanishes.

    Illinois regula falsi on :math:`t_p(\\sigma)` over the arclength
    :math:`\\sigma \\in (0, \\Delta s)` of the step from `z` along `t`, whose ends have
    :math:`t_p = t_p(0)` and `tp_end` of opposite signs.

    Returns:
        the refined point (u, p), or None if no corrected point was found
    """
    a, fa = 0.0, float(t[-1])
    b, fb = float(ds), float(tp_end)
    side = 0
    best = None
    for _ in range(max_iter):
        c = (a * fb - b * fa) / (fb - fa)
        try:
            zc, _ = correct(problem, z + c * t, t, tol=tol)
            fc = float(tangent(problem, zc, t)[-1])
        except SteadyStateNotFound:
            break
        best = zc
        if abs(fc) < 1e-10 or abs(b - a) < 1e-12 * ds:
            break
        if np.sign(fc) == np.sign(fb):
            b, fb = c, fc
            if side == -1:
                fa /= 2
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb /= 2
            side = 1
    return best


@dataclass(frozen=True)
class StepControl:
    """Step control and stopping rules of :func:`continue_curve`.

    Attributes:
        step, step_min, step_max (float): arclength steps (units of p)
        max_steps (int): largest number of continuation steps
        max_turn (float): a step is halved when the tangent turns by more than this
            angle (radians) or the corrector moves farther than `max_turn` times the
            step from the prediction; this keeps the curve from jumping to another
        max_folds (int or None): stop after this many folds
        tol (float): residual target max |F| (raised by the problem's ``target``)
    """

    step: float = 0.05
    step_min: float = 1e-5
    step_max: float = 1.0
    max_steps: int = 2000
    max_turn: float = 0.3
    max_folds: int | None = None
    tol: float = 1e-8

    def __post_init__(self):
        for name in ("step", "step_min", "step_max"):
            positive(name, getattr(self, name))
        if not 0 < self.step_min <= self.step <= self.step_max:
            raise ValueError("steps must satisfy 0 < step_min <= step <= step_max")


@dataclass
class Curve:
    """A continued solution curve.

    Attributes:
        points (list of :class:`numpy.ndarray`): the points (u, p) in order
        folds (list): (index, point) of each refined fold, `index` the point after
            which it was found
        stop_reason (str): why the continuation ended
    """

    points: list = field(default_factory=list)
    folds: list = field(default_factory=list)
    stop_reason: str = ""


def continue_curve(
    problem: ContinuationProblem,
    u0: np.ndarray,
    p0: float,
    bounds: tuple[float, float],
    *,
    settings: StepControl | None = None,
    direction: float = 1.0,
    name: str = "p",
    stop: Callable[[], str | None] | None = None,
) -> Curve:
    """Continue the solutions of :math:`F(\\mathbf u, p) = 0` from `p0` until `p`
    leaves `bounds`.

    Args:
        problem (:class:`ContinuationProblem`): the equation
        u0: starting guess at `p0`, corrected by Newton's method
        p0 (float): the first parameter value
        bounds (tuple): (p_min, p_max); the last point is put exactly on the bound
        settings (:class:`StepControl`): step control and stopping rules
        direction (float): sign of :math:`dp/ds` at the start
        name (str): the parameter's name in messages and the stop reason
        stop (callable or None): asked before every step; a reason it returns
            (e.g. ``"SIGTERM"``) ends the curve there, as its ``stop_reason``

    Returns:
        :class:`Curve`

    Raises:
        SteadyStateNotFound: if Newton's method fails at `p0`
    """
    return _Stepper(problem, settings or StepControl(), bounds, name, stop).run(
        np.asarray(u0, dtype=float).reshape(-1), float(p0), direction
    )


class _Stepper:
    """The predictor-corrector loop of :func:`continue_curve`, step by step."""

    def __init__(
        self, problem: ContinuationProblem, settings: StepControl, bounds, name, stop
    ):
        self.problem = problem
        self.stop = stop
        self.name = name
        self.settings = settings
        self.p_min, self.p_max = (float(b) for b in bounds)
        self.curve = Curve()

    def newton(self, u: np.ndarray, p: float) -> np.ndarray:
        """The solution at fixed `p` from `u`."""
        problem = self.problem
        u, _, _ = newton_solve(
            lambda v: problem.residual(v, p),
            lambda v: problem.jacobian(v, p),
            u,
            target=problem.tolerance(u, self.settings.tol),
            max_iter=30,
            context=f" at {self.name} = {p:g}",
        )
        return u

    def run(self, u0: np.ndarray, p0: float, direction: float) -> Curve:
        """Newton at `p0`, then steps until a stopping rule ends the curve."""
        cfg, curve = self.settings, self.curve
        z = np.r_[self.newton(u0, p0), p0]
        start = np.zeros(len(z))
        start[-1] = math.copysign(1.0, direction)
        t = tangent(self.problem, z, start)
        curve.points.append(z)
        ds = cfg.step
        for _ in range(cfg.max_steps):
            if self.stop is not None and (reason := self.stop()):
                curve.stop_reason = reason
                return curve
            step = self.step(z, t, ds)
            if step is None:  # no acceptable point: halve the step
                ds /= 2
                if ds < cfg.step_min:
                    curve.stop_reason = (
                        f"step below step_min at {self.name} = {z[-1]:.6g}"
                    )
                    return curve
                continue
            z_new, t_new, iters = step
            if not self.p_min <= z_new[-1] <= self.p_max:
                self.finish(z, z_new)
                return curve
            self.check_fold(z, t, ds, t_new)
            z, t = z_new, t_new
            curve.points.append(z)
            if cfg.max_folds is not None and len(curve.folds) >= cfg.max_folds:
                curve.stop_reason = f"{cfg.max_folds} fold(s) found"
                return curve
            ds = self.next_step(ds, iters)
        curve.stop_reason = f"max_steps = {cfg.max_steps} reached"
        return curve

    def step(self, z, t, ds):
        """Predict along `t` by `ds` and correct: (z_new, t_new, iterations), or None
        when the corrector fails or the step turned too much (a possible jump to
        another curve)."""
        problem, cfg = self.problem, self.settings
        try:
            z_new, iters = correct(problem, z + ds * t, t, tol=cfg.tol)
            t_new = tangent(problem, z_new, t)
        except SteadyStateNotFound:
            return None
        jumped = (
            problem.dot(t, t_new) < math.cos(cfg.max_turn)
            or problem.norm(z_new - z - ds * t) > cfg.max_turn * ds
        )
        if ds > cfg.step_min and jumped:
            return None
        return z_new, t_new, iters

    def finish(self, z, z_new) -> None:
        """The step left the bounds: end with a point exactly on the bound."""
        target = self.p_max if z_new[-1] > self.p_max else self.p_min
        frac = (target - z[-1]) / (z_new[-1] - z[-1])
        try:
            u_end = self.newton(z[:-1] + frac * (z_new[:-1] - z[:-1]), target)
            self.curve.points.append(np.r_[u_end, target])
        except SteadyStateNotFound:
            pass
        self.curve.stop_reason = f"reached {self.name} = {target:g}"

    def check_fold(self, z, t, ds, t_new) -> None:
        """A sign change of the tangent's p-component within the step is a fold."""
        if t[-1] == 0 or np.sign(t_new[-1]) == np.sign(t[-1]):
            return
        fold = refine_fold(self.problem, z, t, ds, t_new[-1], tol=self.settings.tol)
        if fold is not None:
            self.curve.folds.append((len(self.curve.points) - 1, fold))
            _logger.info("fold at %s = %.6g", self.name, fold[-1])

    def next_step(self, ds: float, iters: int) -> float:
        """Grow the step after an easy correction, shrink it after a hard one."""
        factor = 1.5 if iters <= 3 else 1.0 if iters <= 5 else 0.5
        return min(self.settings.step_max, ds * factor)
