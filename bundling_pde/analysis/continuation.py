r"""Pseudo-arclength continuation of steady states in the Bundling number.

The right-hand side of the model is affine in the Bundling numbers (only the rotlet
term carries them), so along the family :math:`\mathrm{Bu}_j = p\, b_j` (all
filaments scaled together, :math:`b_j = \mathrm{Bu}_j / \mathrm{Bu}_1` of the scene)
or :math:`\mathrm{Bu}_k = p` (one filament, the others fixed)

.. math::
    f(\mathbf{u}, p) = (1 - p)\, f_0(\mathbf{u}) + p\, f_1(\mathbf{u}), \qquad
    f_p = f_1 - f_0,

with :math:`f_0, f_1` the right-hand sides at :math:`p = 0` and :math:`p = 1`, and
the same for the sparse analytic Jacobian :math:`J = \partial_{\mathbf u} f`. A step
of length :math:`\Delta s` from :math:`(\mathbf u_k, p_k)` with unit tangent
:math:`\mathbf t_k` predicts :math:`\mathbf z = (\mathbf u_k, p_k) + \Delta s\,
\mathbf t_k` and corrects with Newton's method on the bordered system

.. math::
    \begin{bmatrix} J & f_p \\ \mathbf t_{k,u}^\top W & t_{k,p} \end{bmatrix}
    \begin{bmatrix} \delta \mathbf u \\ \delta p \end{bmatrix}
    = -\begin{bmatrix} f \\ \mathbf t_k^\top W (\mathbf z - \mathbf z_\mathrm{pred})
    \end{bmatrix},

where :math:`W = \mathrm{diag}(1/M, \dots, 1/M, 1)` weighs the :math:`M` grid
unknowns by their mean square, so :math:`\Delta s` is measured in units of Bu. The
new tangent solves the same bordered matrix with right-hand side :math:`(0, 1)`,
which keeps its orientation. A fold (saddle-node) is where :math:`t_p` changes sign;
it is refined by the Illinois variant of regula falsi on :math:`t_p` as a function of
the arclength :math:`\sigma \in (0, \Delta s)` of the step, each evaluation being one
corrected point. At the refined fold one eigenvalue of :math:`J` is zero (the tests
check it).

Stability: the leading eigenvalues (largest real part) of :math:`J` at every point,
dense :func:`numpy.linalg.eigvals` up to :data:`DENSE_EIGEN_LIMIT` unknowns,
otherwise shift-invert :func:`scipy.sparse.linalg.eigs` about zero. A symmetric ring
is continued with the reduced equation (:class:`~bundling_pde.model.ring.RingPDE`), so its
eigenvalues are those of ring-symmetric perturbations only; ``full_spectrum=True``
takes them from the full :class:`~bundling_pde.model.full.BundlingPDE` at the expanded
state instead. The folds of the symmetric pair, their convergence in n and the wall
times are in the README (section "Steady states, folds and hysteresis", with the
commands that measure them).

.. autosummary::
   :nosignatures:

   BundlingFamily
   Branch
   Fold
   ContinuationSettings
   continue_branch
   leading_eigenvalues
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import eigs, spsolve

from ..model.factory import DEFAULT_GRID_POINTS, make_pde
from ..model.full import BundlingPDE, make_grid
from ..model.scene import Scene
from ..numerics.newton import SteadyStateNotFound, newton_solve, residual_target
from ..numerics.validate import positive, real
from .diagnostics import describe_state, validity

_logger = logging.getLogger(__name__)

DENSE_EIGEN_LIMIT = 64
"""int: largest number of unknowns whose spectrum is computed densely"""


class BundlingFamily:
    r"""The steady problem :math:`f(\mathbf u, p) = 0` along a one-parameter family.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene; its Bundling numbers
            fix the direction of the family
        filament (int or None): `None` scales every filament's Bu together and `p` is
            the first filament's Bu; an index k (0-based) varies only
            :math:`\mathrm{Bu}_k = p`
        grid_points (int): number of points along the arclength
        reduce (bool or None): see :func:`~bundling_pde.model.factory.make_pde`; a single
            filament's Bu breaks ring symmetry, so then the full PDE is used
    """

    def __init__(
        self,
        scene: Scene,
        *,
        filament: int | None = None,
        grid_points: int = DEFAULT_GRID_POINTS,
        reduce: bool | None = None,
    ):
        bu = np.array(scene.bundling_number, dtype=float)
        if filament is None:
            if bu[0] == 0:
                raise ValueError(
                    "bundling_number of the first filament must be nonzero to scale "
                    "all filaments together (it fixes the ratios Bu_j / Bu_1)"
                )
            direction = bu / bu[0]
            offset = np.zeros_like(bu)
        else:
            if int(filament) != filament or not 0 <= filament < len(bu):
                raise ValueError(
                    f"filament must be an index in [0, {len(bu) - 1}], got {filament}"
                )
            direction = np.zeros_like(bu)
            direction[int(filament)] = 1.0
            offset = bu.copy()
            offset[int(filament)] = 0.0
            reduce = False
        self.scene = scene
        self.filament = filament
        self.direction = direction
        self.offset = offset
        scene1 = scene.with_bundling_number(offset + direction)
        self.eq1 = make_pde(scene1, reduce=reduce)
        reduced = self.eq1.reduced
        self.eq0 = make_pde(scene.with_bundling_number(offset), reduce=reduced)
        self.reduced = reduced
        self.grid = make_grid(grid_points)
        self.shape = self.eq1.get_initial_state(self.grid).data.shape
        self.size = int(np.prod(self.shape))
        self.grid_points = int(grid_points)

    # -- the problem -------------------------------------------------------------------
    def bundling_numbers(self, p: float) -> np.ndarray:
        """Every filament's Bu at parameter `p`."""
        return self.offset + p * self.direction

    def scene_at(self, p: float) -> Scene:
        """The scene at parameter `p`."""
        return self.scene.with_bundling_number(self.bundling_numbers(p))

    def straight(self) -> np.ndarray:
        """The flattened straight state."""
        return np.array(self.eq1.get_initial_state(self.grid).data).reshape(-1)

    def residual(self, u: np.ndarray, p: float) -> np.ndarray:
        """:math:`f(\\mathbf u, p)` of the flattened state."""
        data = u.reshape(self.shape)
        f0 = self.eq0.rate_array(data, 0.0)
        f1 = self.eq1.rate_array(data, 0.0)
        return ((1 - p) * f0 + p * f1).reshape(-1)

    def derivative_p(self, u: np.ndarray) -> np.ndarray:
        """:math:`f_p = f_1 - f_0` (exact: f is affine in p)."""
        data = u.reshape(self.shape)
        return (
            self.eq1.rate_array(data, 0.0) - self.eq0.rate_array(data, 0.0)
        ).reshape(-1)

    def jacobian(self, u: np.ndarray, p: float) -> sparse.csc_matrix:
        """Sparse :math:`J(\\mathbf u, p)`."""
        data = u.reshape(self.shape)
        j0 = self.eq0.jacobian(data)
        j1 = self.eq1.jacobian(data)
        return sparse.csc_matrix((1 - p) * j0 + p * j1)

    def tolerance(self, u: np.ndarray, tol: float) -> float:
        """Residual target: `tol`, raised to the round-off floor of the fourth
        difference (as in :func:`~bundling_pde.numerics.newton.newton_steady_state`)."""
        return residual_target(tol, self.grid_points, float(np.abs(u).max()))

    def state(self, u: np.ndarray):
        """The flattened `u` as a state of the PDE solved (``eq1``'s layout)."""
        st = self.eq1.get_initial_state(self.grid)
        st.data[:] = u.reshape(self.shape)
        return st

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Positions of every filament, shape (N, 2, n)."""
        return self.eq1.filament_positions(self.state(u))

    # -- Newton ------------------------------------------------------------------------
    def newton(
        self, u: np.ndarray, p: float, *, tol: float = 1e-8, max_iter: int = 30
    ) -> tuple[np.ndarray, int]:
        """Steady state at fixed `p` from `u` (backtracking Newton).

        Raises:
            SteadyStateNotFound: if it does not converge
        """
        u, _, iterations = newton_solve(
            lambda v: self.residual(v, p),
            lambda v: self.jacobian(v, p),
            u,
            target=self.tolerance(u, tol),
            max_iter=max_iter,
            context=f" at Bu = {p:g}",
        )
        return u, iterations

    def _bordered(self, u, p, t):
        m = self.size
        w = np.r_[t[:m] / m, t[m]]
        jac = self.jacobian(u, p)
        fp = self.derivative_p(u)
        mat = sparse.bmat([[jac, fp[:, None]], [w[None, :m], w[m:][None, :]]])
        return sparse.csc_matrix(mat), w

    def tangent(self, u, p, t_prev) -> np.ndarray:
        """Unit tangent at a point, oriented along `t_prev`."""
        mat, _ = self._bordered(u, p, t_prev)
        rhs = np.zeros(self.size + 1)
        rhs[-1] = 1.0
        t = spsolve(mat, rhs)
        return t / self.norm(t)

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """Weighted inner product :math:`a_u \\cdot b_u / M + a_p b_p`."""
        return float(np.dot(a[:-1], b[:-1]) / self.size + a[-1] * b[-1])

    def norm(self, z: np.ndarray) -> float:
        """Weighted norm :math:`\\sqrt{|z_u|^2/M + z_p^2}`."""
        return math.sqrt(self.dot(z, z))

    def correct(
        self,
        z_pred: np.ndarray,
        t: np.ndarray,
        *,
        tol: float = 1e-8,
        xtol: float = 1e-7,
        max_iter: int = 10,
    ) -> tuple[np.ndarray, int]:
        """Newton on the bordered system in the hyperplane through `z_pred` normal to
        `t`, until the residual is below `tol` or the update below `xtol` (relative)
        with the residual below the round-off floor (see :meth:`tolerance`).

        Raises:
            SteadyStateNotFound: if it does not converge
        """
        m = self.size
        z = z_pred.copy()
        w = np.r_[t[:m] / m, t[m]]
        for it in range(1, max_iter + 1):
            u, p = z[:m], z[m]
            f = self.residual(u, p)
            if not np.all(np.isfinite(f)):
                break
            g = float(np.dot(w, z - z_pred))
            if np.abs(f).max() < tol and abs(g) < 1e-12:
                return z, it - 1
            mat, _ = self._bordered(u, p, t)
            delta = spsolve(mat, -np.r_[f, g])
            if not np.all(np.isfinite(delta)):
                break
            z = z + delta
            step = self.norm(delta)
            if step < xtol * (1 + self.norm(z)):
                f = self.residual(z[:m], z[m])
                if np.abs(f).max() < self.tolerance(z[:m], tol):
                    return z, it
            if step > 0.5 * max(self.norm(z_pred - z), 1e-3) + 1.0:
                break  # diverging
        raise SteadyStateNotFound("corrector did not converge")


def leading_eigenvalues(jac, k: int = 4) -> np.ndarray:
    """The `k` eigenvalues of largest real part of a (sparse) Jacobian.

    Dense up to :data:`DENSE_EIGEN_LIMIT` unknowns; beyond, the ``max(2k, 8)``
    eigenvalues nearest zero by shift-invert Arnoldi (those are the leading ones for
    this stiff, dissipative operator, whose spectrum reaches :math:`-O(n^4)`), sorted
    by real part.
    """
    size = jac.shape[0]
    vals = None
    if size > DENSE_EIGEN_LIMIT:
        try:
            vals = eigs(
                sparse.csc_matrix(jac),
                k=min(max(2 * k, 8), size - 2),
                sigma=0,
                which="LM",
                return_eigenvectors=False,
            )
        except Exception:  # ArpackNoConvergence, singular shift: fall back to dense
            vals = None
    if vals is None:
        vals = np.linalg.eigvals(jac.toarray() if sparse.issparse(jac) else jac)
    order = np.argsort(-vals.real)
    return vals[order[:k]]


@dataclass
class Fold:
    """A refined fold (saddle-node) of a branch.

    Attributes:
        bu (float): the continuation parameter (first filament's Bu, or the varied
            filament's) at the fold
        bundling_numbers (list): every filament's Bu
        bending_energy (list): per filament
        state (:class:`numpy.ndarray`): the flattened steady state
        eigenvalue (complex): eigenvalue of J nearest zero (zero at an exact fold)
        index (int): branch point after which it was found
    """

    bu: float
    bundling_numbers: list
    bending_energy: list
    state: np.ndarray
    eigenvalue: complex
    index: int

    def to_dict(self) -> dict[str, Any]:
        """JSON summary (without the state)."""
        return {
            "bu": self.bu,
            "bundling_numbers": self.bundling_numbers,
            "bending_energy": self.bending_energy,
            "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
            "index": self.index,
        }


@dataclass
class Branch:
    """A continued branch of steady states.

    Attributes:
        family (:class:`BundlingFamily`): the problem
        bu (:class:`numpy.ndarray`): parameter along the branch
        states (list of :class:`numpy.ndarray`): flattened steady states
        eigenvalues (:class:`numpy.ndarray`): leading eigenvalues, (M, k)
        folds (list of :class:`Fold`): in the order found
        stop_reason (str): why the continuation ended
    """

    family: BundlingFamily
    bu: list = field(default_factory=list)
    states: list = field(default_factory=list)
    eigenvalues: list = field(default_factory=list)
    folds: list = field(default_factory=list)
    stop_reason: str = ""

    @property
    def stable(self) -> np.ndarray:
        """Whether every eigenvalue has a negative real part, per point."""
        return np.array([ev[0].real < 0 for ev in self.eigenvalues])

    @property
    def bending_energy(self) -> np.ndarray:
        """Bending energy per point and filament, (M, N)."""
        fam = self.family
        return np.array([fam.eq1.bending_energy(fam.state(u)) for u in self.states])

    def row(self, i: int) -> dict[str, Any]:
        """Branch table row `i` (JSON-ready): ``bu``, ``bundling_numbers``, the keys
        of :func:`~bundling_pde.analysis.diagnostics.describe_state`, ``eigenvalues``,
        ``stable`` and ``validity``."""
        fam = self.family
        state = fam.state(self.states[i])
        ev = self.eigenvalues[i]
        return {
            "bu": float(self.bu[i]),
            "bundling_numbers": [float(b) for b in fam.bundling_numbers(self.bu[i])],
            **describe_state(
                fam.positions(self.states[i]), fam.eq1.bending_energy(state)
            ),
            "eigenvalues": [[float(v.real), float(v.imag)] for v in ev],
            "stable": bool(ev[0].real < 0),
            "validity": validity(
                fam.positions(self.states[i]), fam.scene.eps_a, fam.scene.eps_h
            ),
        }

    def table(self) -> list[dict[str, Any]]:
        """The branch table: one :meth:`row` per point."""
        return [self.row(i) for i in range(len(self.bu))]


def _eigen(fam: BundlingFamily, u, p, k, full_spectrum):
    if full_spectrum and fam.reduced:
        st = fam.eq1.expand(fam.state(u))
        eq = BundlingPDE(fam.scene_at(p))
        return leading_eigenvalues(eq.jacobian(np.asarray(st.data)), k)
    return leading_eigenvalues(fam.jacobian(u, p), k)


@dataclass(frozen=True)
class ContinuationSettings:
    """Step control and stopping rules of :func:`continue_branch`.

    Attributes:
        step, step_min, step_max (float): arclength steps (units of Bu)
        max_steps (int): largest number of continuation steps
        max_turn (float): a step is halved when the tangent turns by more than this
            angle (radians) or the corrector moves farther than `max_turn` times the
            step from the prediction; this keeps the branch from jumping to another
        max_folds (int or None): stop after this many folds
        tol (float): residual target max |f| (raised to the round-off floor)
        num_eigenvalues (int): leading eigenvalues stored per point
        full_spectrum (bool): eigenvalues of the full PDE for a reduced ring
    """

    step: float = 0.05
    step_min: float = 1e-5
    step_max: float = 1.0
    max_steps: int = 2000
    max_turn: float = 0.3
    max_folds: int | None = None
    tol: float = 1e-8
    num_eigenvalues: int = 4
    full_spectrum: bool = False

    def __post_init__(self):
        for name in ("step", "step_min", "step_max"):
            positive(name, getattr(self, name))
        if not 0 < self.step_min <= self.step <= self.step_max:
            raise ValueError("steps must satisfy 0 < step_min <= step <= step_max")


_FAMILY_OPTIONS = ("filament", "grid_points", "reduce")


def continue_branch(
    scene: Scene,
    *,
    bu_start: float = 0.05,
    bu_max: float = 60.0,
    bu_min: float | None = None,
    state: np.ndarray | None = None,
    settings: ContinuationSettings | None = None,
    stop: Callable[[], str | None] | None = None,
    **options,
) -> Branch:
    """Continue steady states from `bu_start` until the parameter leaves
    [`bu_min`, `bu_max`].

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene (its Bu values give the
            direction of the family, see :class:`BundlingFamily`)
        bu_start (float): first parameter value (started by Newton from `state`, or
            from the straight state)
        bu_max (float): stop once the parameter exceeds this (the last point is put at
            exactly `bu_max`)
        bu_min (float or None): stop below this (default `bu_start / 2`)
        state: flattened starting guess (default straight)
        settings (:class:`ContinuationSettings`): step control and stopping rules
        stop (callable or None): asked before every step; a reason it returns
            (e.g. ``"SIGTERM"``) ends the branch there, as its ``stop_reason``
        **options: ``filament``, ``grid_points``, ``reduce`` of
            :class:`BundlingFamily`, or fields of :class:`ContinuationSettings`
            (e.g. ``max_folds=1``) overriding `settings`

    Returns:
        :class:`Branch`
    """
    bu_start, bu_max = real("bu_start", bu_start), real("bu_max", bu_max)
    if bu_max <= bu_start:
        raise ValueError(f"bu_max must exceed bu_start = {bu_start}, got {bu_max}")
    family_options = {k: options.pop(k) for k in _FAMILY_OPTIONS if k in options}
    settings = replace(settings or ContinuationSettings(), **options)
    if bu_min is None:
        bu_min = bu_start / 2 if bu_start > 0 else bu_start - 1.0
    fam = BundlingFamily(scene, **family_options)
    return _Continuation(fam, settings, (bu_min, bu_max), stop).run(bu_start, state)


class _Continuation:
    """The predictor-corrector loop of :func:`continue_branch`, step by step."""

    def __init__(
        self, fam: BundlingFamily, settings: ContinuationSettings, bounds, stop
    ):
        self.stop = stop
        self.fam = fam
        self.settings = settings
        self.bu_min, self.bu_max = bounds
        self.branch = Branch(fam)
        self.m = fam.size

    def record(self, z: np.ndarray) -> None:
        """Add the point `z` = (u, p) and its leading eigenvalues to the branch."""
        m, cfg = self.m, self.settings
        self.branch.bu.append(float(z[m]))
        self.branch.states.append(z[:m].copy())
        self.branch.eigenvalues.append(
            _eigen(self.fam, z[:m], z[m], cfg.num_eigenvalues, cfg.full_spectrum)
        )

    def run(self, bu_start: float, state) -> Branch:
        """Newton at `bu_start`, then steps until a stopping rule ends the branch."""
        fam, m, cfg = self.fam, self.m, self.settings
        u0 = fam.straight() if state is None else np.asarray(state, float).reshape(-1)
        u, _ = fam.newton(u0, bu_start, tol=cfg.tol)
        _logger.info("continuing from Bu = %g on %d unknowns", bu_start, m)
        z = np.r_[u, bu_start]
        t = fam.tangent(u, bu_start, np.r_[np.zeros(m), 1.0])
        self.record(z)
        ds = cfg.step
        for _ in range(cfg.max_steps):
            if self.stop is not None and (reason := self.stop()):
                self.branch.stop_reason = reason
                return self.branch
            step = self.step(z, t, ds)
            if step is None:  # no acceptable point: halve the step
                ds /= 2
                if ds < cfg.step_min:
                    self.branch.stop_reason = f"step below step_min at Bu = {z[m]:.6g}"
                    return self.branch
                continue
            z_new, t_new, iters = step
            if not self.bu_min <= z_new[m] <= self.bu_max:
                self.finish(z, z_new)
                return self.branch
            self.check_fold(z, t, ds, t_new)
            z, t = z_new, t_new
            self.record(z)
            if cfg.max_folds is not None and len(self.branch.folds) >= cfg.max_folds:
                self.branch.stop_reason = f"{cfg.max_folds} fold(s) found"
                return self.branch
            ds = self.next_step(ds, iters)
        self.branch.stop_reason = f"max_steps = {cfg.max_steps} reached"
        return self.branch

    def step(self, z, t, ds):
        """Predict along `t` by `ds` and correct: (z_new, t_new, iterations), or None
        when the corrector fails or the step turned too much (a possible jump to
        another branch)."""
        fam, m, cfg = self.fam, self.m, self.settings
        try:
            z_new, iters = fam.correct(z + ds * t, t, tol=cfg.tol)
            t_new = fam.tangent(z_new[:m], z_new[m], t)
        except SteadyStateNotFound:
            return None
        jumped = (
            fam.dot(t, t_new) < math.cos(cfg.max_turn)
            or fam.norm(z_new - z - ds * t) > cfg.max_turn * ds
        )
        if ds > cfg.step_min and jumped:
            return None
        return z_new, t_new, iters

    def finish(self, z, z_new) -> None:
        """The step left [bu_min, bu_max]: end with a point exactly on the bound."""
        fam, m = self.fam, self.m
        target = self.bu_max if z_new[m] > self.bu_max else self.bu_min
        frac = (target - z[m]) / (z_new[m] - z[m])
        try:
            u_end, _ = fam.newton(z[:m] + frac * (z_new[:m] - z[:m]), target)
            self.record(np.r_[u_end, target])
        except SteadyStateNotFound:
            pass
        self.branch.stop_reason = f"reached Bu = {target:g}"

    def check_fold(self, z, t, ds, t_new) -> None:
        """A sign change of the tangent's p-component within the step is a fold."""
        m = self.m
        if t[m] == 0 or np.sign(t_new[m]) == np.sign(t[m]):
            return
        fold = _refine_fold(self.fam, z, t, ds, t_new[m], tol=self.settings.tol)
        if fold is not None:
            fold.index = len(self.branch.bu) - 1
            self.branch.folds.append(fold)
            _logger.info("fold at Bu = %.6g", fold.bu)

    def next_step(self, ds: float, iters: int) -> float:
        """Grow the step after an easy correction, shrink it after a hard one."""
        factor = 1.5 if iters <= 3 else 1.0 if iters <= 5 else 0.5
        return min(self.settings.step_max, ds * factor)


def _refine_fold(fam, z, t, ds, tp_end, *, tol, max_iter: int = 40):
    """Illinois regula falsi on the tangent's p-component over the step arclength."""
    m = fam.size
    a, fa = 0.0, float(t[m])
    b, fb = ds, float(tp_end)
    side = 0
    best = None
    for _ in range(max_iter):
        c = (a * fb - b * fa) / (fb - fa)
        try:
            zc, _ = fam.correct(z + c * t, t, tol=tol)
            fc = float(fam.tangent(zc[:m], zc[m], t)[m])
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
    if best is None:
        return None
    u, p = best[:m], float(best[m])
    vals = leading_eigenvalues(fam.jacobian(u, p), 8)
    ev = complex(vals[np.argmin(np.abs(vals))])
    return Fold(
        bu=p,
        bundling_numbers=[float(b) for b in fam.bundling_numbers(p)],
        bending_energy=[float(e) for e in fam.eq1.bending_energy(fam.state(u))],
        state=u.copy(),
        eigenvalue=ev,
        index=-1,
    )
