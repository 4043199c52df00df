r"""The paper's analytical ansatz (Eq. ``guess``) and its linear stability
(Eq. ``eq:linear``, Fig. 15), beside the exact spectrum of the numerical steady state.

**Ansatz.** The small-Bu solution at :math:`\mathrm{Bu}_o = 1`,
:math:`(x_o, y_o)` (:func:`~bundling_pde.analysis.asymptotics.small_bu_shape`), has its minimum
filament distance :math:`d = 2\sqrt{x^2+y^2}` at :math:`[s_{oc}, x_{oc}, y_{oc}]`.
The same critical point :math:`[s_c, x_c, y_c](\mathrm{Bu})` is tracked on the
numerical steady states of the symmetric pair (weakly bent branch, Newton from the
previous Bu), and the base state is

.. math::
    x_b = \frac{x_c}{x_{oc}}\, x_o\!\left(\frac{s_{oc}}{s_c} s\right), \qquad
    y_b = -\frac12 + \frac{y_c + 1/2}{y_{oc} + 1/2}
        \left[y_o\!\left(\frac{s_{oc}}{s_c} s\right) + \frac12\right].

No steady bent state exists past the fold (Bu = 2.108 at n = 128), so beyond the last
tracked Bu the critical point is extrapolated by a quadratic fit in Bu of the last
tracked points (:func:`critical_point_track`); the paper does not say how it went
past the fold.

**Linear problem.** Perturbations :math:`(\hat x, \hat y) e^{\sigma t}` obey

.. math::
    \sigma \hat{\mathbf r} = -K(s)\, \partial_s^4 \hat{\mathbf r} + \mathsf A(s)\,
    \hat{\mathbf r}, \qquad K = 1 - \frac{\ln(\epsilon_h d_b)}{\ln\epsilon_a},

with the matrix :math:`\mathsf A` of Eq. ``eq:linear`` (the derivative of the
coefficient times :math:`\partial_s^4 \mathbf r_b`, plus the derivative of the
rotlet): the Jacobians of the ring terms of :mod:`bundling_pde.model.terms` with the
centre as partner, the same functions the PDEs call. The paper prints :math:`K = 2/3 - \ln(2\sqrt{x_b^2+y_b^2})/\ln\epsilon_a`,
which is this general form at :math:`\epsilon_h = 0.1, \epsilon_a = 10^{-3}`. It is
discretised with **fourth-order** finite differences (:func:`fourth_order_d4`: the
seven-point central stencil on nodes :math:`s_i = i h`, ghost values from the degree-7
polynomial through six nodes and the two end conditions, by the ghost closure of
:mod:`bundling_pde.model.operators`), clamped at :math:`s = 0`,
free at :math:`s = 1`; the repulsion is left out, as in the paper (it is below
:math:`10^{-6}` at these distances). The same operator at a numerical steady state
is the Jacobian of :class:`~bundling_pde.model.ring.RingPDE` (second order,
cell-centred) up to discretisation, which the tests check.

The leading eigenvalue of the ansatz against Bu, its dependence on how the ansatz
is extrapolated past the fold, and the comparison with the paper's "slightly above
2.5" are measured by ``scripts/ansatz_stability.py`` and reported in the README.

.. autosummary::
   :nosignatures:

   fourth_order_d4
   critical_point
   reference_critical_point
   critical_point_track
   ansatz_base_state
   linear_operator
   ansatz_leading_eigenvalues
   zero_crossing
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import Polynomial
from scipy import sparse

from ..model.operators import cell_centres, fourth_difference_matrix
from ..model.ring import beta_n
from ..model.scene import DEFAULT_EPS_A, DEFAULT_EPS_H, Scene
from ..model.terms import RING_STOKESLET, ROTLET, chain
from .asymptotics import small_bu_x1_polynomial, small_bu_y2_polynomial
from .continuation import BundlingFamily, leading_eigenvalues


@lru_cache(maxsize=16)
def fourth_order_d4(n: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Fourth-order :math:`\partial_s^4` with clamped-free ends on n intervals.

    Unknowns at the nodes :math:`s_i = i/n`, :math:`i = 1..n` (:math:`u_0 = 0`
    clamped); stencil
    :math:`(-u_{i-3} + 12u_{i-2} - 39u_{i-1} + 56u_i - 39u_{i+1} + 12u_{i+2} -
    u_{i+3})/(6h^4)`, ghosts from the degree-7 polynomial through the six nearest
    nodes with :math:`u(0) = u'(0) = 0` or :math:`u''(1) = u'''(1) = 0`.

    Args:
        n (int): number of intervals, at least 12

    Returns:
        (s, D): the nodes (n,) and the dense matrix (n, n)
    """
    if int(n) != n or n < 12:
        raise ValueError(f"n must be an integer >= 12, got {n}")
    n = int(n)
    h = 1.0 / n
    s = np.arange(1, n + 1) * h
    stencil = np.array([-1.0, 12.0, -39.0, 56.0, -39.0, 12.0, -1.0]) / (6 * h**4)
    # the ghost closure of the cell-centred operator, on the nodes: the node s = 0
    # (u = 0) is the nearest clamped-end ghost
    return s, fourth_difference_matrix(s, stencil, 6)


def critical_point(s: np.ndarray, x: np.ndarray, y: np.ndarray):
    """Arclength, x and y where :math:`d = 2\\sqrt{x^2 + y^2}` is smallest (refined by
    a parabola through the smallest sample and its neighbours)."""
    d2 = x**2 + y**2
    i = int(np.argmin(d2))
    i = min(max(i, 1), len(s) - 2)
    sl = slice(i - 1, i + 2)
    pd = np.polyfit(s[sl], d2[sl], 2)
    s_c = -pd[1] / (2 * pd[0]) if pd[0] > 0 else s[i]
    s_c = float(np.clip(s_c, s[i - 1], s[i + 1]))
    x_c = float(np.polyval(np.polyfit(s[sl], x[sl], 2), s_c))
    y_c = float(np.polyval(np.polyfit(s[sl], y[sl], 2), s_c))
    return s_c, x_c, y_c


def _reference_polynomials(bu_ref, eps_a, eps_h):
    x1 = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    y2 = small_bu_y2_polynomial(eps_a=eps_a, eps_h=eps_h)
    return bu_ref * x1, Polynomial([-0.5]) + bu_ref**2 * y2


def reference_critical_point(
    *, bu_ref: float = 1.0, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
) -> tuple[float, float, float]:
    """:math:`[s_{oc}, x_{oc}, y_{oc}]` of the small-Bu solution at `bu_ref`."""
    xo, yo = _reference_polynomials(bu_ref, eps_a, eps_h)
    s = np.linspace(0, 1, 20001)
    return critical_point(s, xo(s), yo(s))


@dataclass
class CriticalTrack:
    """Critical points tracked on the numerical steady states.

    Attributes:
        bu (:class:`numpy.ndarray`): Bundling numbers of the tracked states
        s_c, x_c, y_c (:class:`numpy.ndarray`): the critical point at each
        eigenvalue (:class:`numpy.ndarray`): leading eigenvalue of the RingPDE
            Jacobian at each state (real part)
        grid_points (int)
    """

    bu: np.ndarray
    s_c: np.ndarray
    x_c: np.ndarray
    y_c: np.ndarray
    eigenvalue: np.ndarray
    grid_points: int

    def at(
        self, bu: float, *, fit_range: tuple[float, float] = (0.5, 2.0), degree: int = 3
    ) -> tuple[float, float, float]:
        """Critical point at `bu`: interpolated up to ``fit_range[1]``, beyond it the
        polynomial of `degree` in Bu fitted to the tracked points in `fit_range`
        (which stays clear of the square-root behaviour at the fold)."""
        if bu <= fit_range[1]:
            return tuple(
                float(np.interp(bu, self.bu, a)) for a in (self.s_c, self.x_c, self.y_c)
            )
        sel = (self.bu >= fit_range[0]) & (self.bu <= fit_range[1])
        return tuple(
            float(np.polyval(np.polyfit(self.bu[sel], a[sel], degree), bu))
            for a in (self.s_c, self.x_c, self.y_c)
        )


def critical_point_track(
    bu_values,
    *,
    scene: Scene | None = None,
    grid_points: int = 128,
) -> CriticalTrack:
    """Track :math:`[s_c, x_c, y_c]` on the weakly bent branch of the symmetric pair.

    Newton's method at each value of `bu_values` (increasing), started from the
    previous steady state; stops quietly at the first value without a steady state
    (past the fold).

    Args:
        bu_values: increasing Bundling numbers
        scene (:class:`~bundling_pde.model.scene.Scene` or None): a symmetric pair
            (default: the paper's)
        grid_points (int): number of points along the arclength
    """
    from ..numerics.newton import SteadyStateNotFound

    scene = Scene.two_filaments(1.0) if scene is None else scene.with_bundling_number(1)
    fam = BundlingFamily(scene, grid_points=grid_points)
    if not fam.reduced or fam.eq1.num_filaments != 2:
        raise ValueError("scene must be a symmetric pair of filaments")
    n = grid_points
    s = cell_centres(n)
    u = fam.straight()
    rows = []
    for bu in np.asarray(bu_values, dtype=float):
        try:
            u, _ = fam.newton(u, bu)
        except SteadyStateNotFound:
            break
        r = u.reshape(2, n)
        s_c, x_c, y_c = critical_point(s, r[0], r[1])
        ev = leading_eigenvalues(fam.jacobian(u, bu), 1)[0].real
        rows.append((bu, s_c, x_c, y_c, ev))
    if len(rows) < 3:
        raise ValueError("fewer than three steady states tracked: lower bu_values")
    a = np.array(rows)
    return CriticalTrack(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], n)


def ansatz_base_state(
    bu: float,
    s: np.ndarray,
    critical: tuple[float, float, float],
    *,
    bu_ref: float = 1.0,
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
):
    r"""Base state of Eq. ``guess`` and its fourth derivatives.

    Args:
        bu (float): the Bundling number (not used by the shape itself, which is fixed
            by `critical`; kept for the signature of the paper's
            :math:`x(\mathrm{Bu}; s)`)
        s: arclengths
        critical: :math:`(s_c, x_c, y_c)` at `bu`

    Returns:
        tuple: ``(x_b, y_b, x_b'''', y_b'''')`` at `s`
    """
    s_oc, x_oc, y_oc = reference_critical_point(bu_ref=bu_ref, eps_a=eps_a, eps_h=eps_h)
    s_c, x_c, y_c = critical
    xo, yo = _reference_polynomials(bu_ref, eps_a, eps_h)
    k = s_oc / s_c
    ax = x_c / x_oc
    ay = (y_c + 0.5) / (y_oc + 0.5)
    arg = k * np.asarray(s, dtype=float)
    x_b = ax * xo(arg)
    y_b = -0.5 + ay * (yo(arg) + 0.5)
    return x_b, y_b, ax * k**4 * xo.deriv(4)(arg), ay * k**4 * yo.deriv(4)(arg)


def linear_operator(
    bu: float,
    x_b: np.ndarray,
    y_b: np.ndarray,
    x_b4: np.ndarray,
    y_b4: np.ndarray,
    d4: np.ndarray,
    *,
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
) -> np.ndarray:
    r"""The matrix of Eq. ``eq:linear``, :math:`\sigma \hat{\mathbf r} = L
    \hat{\mathbf r}`, on the unknowns :math:`(\hat x_1..\hat x_n, \hat y_1..\hat y_n)`.

    Args:
        bu (float): the Bundling number
        x_b, y_b, x_b4, y_b4: base state and its fourth derivatives at the nodes
        d4 (:class:`numpy.ndarray`): the discrete :math:`\partial_s^4`
    """
    # the Jacobian of the ring terms of the pair (model.terms), the partner being
    # the centre: rotlet (N - 1) Bu / 2 = Bu / 2, stokeslet with beta_2 = -ln 2
    ln_a = math.log(eps_a)
    p = (ln_a, math.log(eps_h), beta_n(2) / ln_a)
    rho2 = x_b**2 + y_b**2
    args = (x_b, y_b, rho2, bu / 2, bu / 2, x_b4, y_b4, x_b4, y_b4)
    terms = chain((ROTLET.jacobian, RING_STOKESLET.jacobian), jacobian=True)
    a11, a12, a21, a22 = np.broadcast_arrays(*terms(*args, ((), p))[:4])
    coeff = 1 - RING_STOKESLET.bending_weight(rho2, p)
    bend = -coeff[:, None] * d4
    return np.block(
        [
            [bend + np.diag(a11), np.diag(a12)],
            [np.diag(a21), bend + np.diag(a22)],
        ]
    )


def ansatz_leading_eigenvalues(
    bu_values,
    track: CriticalTrack,
    *,
    intervals: int = 200,
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
) -> np.ndarray:
    """Leading eigenvalue (largest real part) of Eq. ``eq:linear`` at the ansatz.

    Args:
        bu_values: Bundling numbers
        track (:class:`CriticalTrack`): the tracked critical points
        intervals (int): intervals of the fourth-order grid

    Returns:
        :class:`numpy.ndarray`: complex leading eigenvalues
    """
    s, d4 = fourth_order_d4(intervals)
    out = []
    for bu in np.asarray(bu_values, dtype=float):
        base = ansatz_base_state(bu, s, track.at(bu), eps_a=eps_a, eps_h=eps_h)
        mat = sparse.csc_matrix(
            linear_operator(bu, *base, d4, eps_a=eps_a, eps_h=eps_h)
        )
        out.append(leading_eigenvalues(mat, 1)[0])
    return np.array(out)


def zero_crossing(bu: np.ndarray, sigma: np.ndarray) -> float:
    """First Bu where the real part of `sigma` changes sign from negative to
    positive, by linear interpolation (NaN if it does not)."""
    re = np.real(sigma)
    idx = np.nonzero((re[:-1] < 0) & (re[1:] >= 0))[0]
    if len(idx) == 0:
        return math.nan
    i = idx[0]
    return float(bu[i] - re[i] * (bu[i + 1] - bu[i]) / (re[i + 1] - re[i]))
