r"""Analytical models of the conformation instabilities of two rotating filaments.

This module collects the semi-analytical results of the section "Conformation
instabilities" of Man, Page, Poole & Lauga for the symmetric pair of filaments, whose
projected shape :math:`\tilde{\mathbf r} = (x, y)` obeys (Eq. `2filaments_components`)

.. math::
    \partial_t \begin{bmatrix} x \\ y \end{bmatrix}
    + \left[1 - \frac{\ln(\epsilon_h d)}{\ln \epsilon_a}\right]
    \partial_s^4 \begin{bmatrix} x \\ y \end{bmatrix}
    = \frac{2 \mathrm{Bu}}{d^2} \begin{bmatrix} -y \\ x \end{bmatrix},
    \qquad d^2 = 4 (x^2 + y^2),

with clamped base, :math:`x = 0`, :math:`y = -1/2`, :math:`\partial_s x =
\partial_s y = 0` at :math:`s = 0`, and free tip, :math:`\partial_s^2 = \partial_s^3 =
0` at :math:`s = 1`.

* Small-Bu asymptotics (Eqs. `x4stip` - `ytip`): :func:`small_bu_x1`,
  :func:`small_bu_y2`, :func:`small_bu_shape`, :func:`small_bu_tip_values`.
* Two-dimensional toy model of two elastically tethered rotating cylinders:
  :func:`toy_model_rate`, :func:`toy_model_steady_states`,
  :func:`toy_model_trajectory`, :data:`TOY_MODEL_CRITICAL_B`.
* Continuous tip model (Eqs. `linear` - `Bulimit`, Fig. 17):
  :func:`tip_stiffnesses`, :func:`tip_model_x`, :func:`tip_model_distance`,
  :func:`tip_model_bundling_number`, :func:`tip_model_critical`.
* Heuristic estimate of the crossing-to-bundling transition:
  :func:`bundling_instability_estimate`.

The module only depends on :mod:`numpy` and :mod:`scipy`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from ..model.interactions import bending_coefficient
from ..model.scene import DEFAULT_EPS_A, DEFAULT_EPS_H

__all__ = [
    "EPS_A_DEFAULT",
    "EPS_H_DEFAULT",
    "TOY_MODEL_CRITICAL_B",
    "TOY_MODEL_CRITICAL_DISTANCE",
    "log_factor",
    "small_bu_coefficient",
    "small_bu_x1_polynomial",
    "small_bu_y2_polynomial",
    "small_bu_x1",
    "small_bu_y2",
    "small_bu_shape",
    "small_bu_tip_values",
    "toy_model_rate",
    "toy_model_steady_states",
    "toy_model_trajectory",
    "tip_stiffnesses",
    "tip_model_x",
    "tip_model_distance",
    "tip_model_bundling_number",
    "tip_model_critical",
    "bundling_instability_estimate",
]

EPS_A_DEFAULT = DEFAULT_EPS_A
"""float: slenderness :math:`\\epsilon_a = a / L` used throughout the paper"""
EPS_H_DEFAULT = DEFAULT_EPS_H
"""float: relative spacing :math:`\\epsilon_h = h_0 / L` used throughout the paper"""

TOY_MODEL_CRITICAL_B = 0.5
"""float: largest coefficient B of the toy model that admits a steady state"""
TOY_MODEL_CRITICAL_DISTANCE = 1 / math.sqrt(2)
"""float: cylinder distance d of the toy model at the critical point B = 1/2"""


def log_factor(
    d: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Hydrodynamic mobility factor multiplying the elastic force.

    .. math::
        \Lambda(d) = 1 - \frac{\ln(\epsilon_h d)}{\ln \epsilon_a}

    Args:
        d: Dimensionless distance between the filaments (in units of :math:`h_0`)
        eps_a: Slenderness :math:`\epsilon_a = a / L`
        eps_h: Relative base spacing :math:`\epsilon_h = h_0 / L`

    Returns:
        :class:`numpy.ndarray`: The factor :math:`\Lambda(d)`
    """
    return bending_coefficient(d, eps_a, eps_h)


def small_bu_coefficient(
    *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> float:
    r"""Coefficient of the leading-order small-Bu problem.

    At :math:`\mathrm{Bu} = 0` the filaments are straight with :math:`d = 1` and the
    steady equation reduces at :math:`O(\mathrm{Bu})` to
    :math:`\partial_s^4 x_1 = c` with

    .. math::
        c = \frac{1}{\Lambda(1)} = \frac{1}{1 - \ln\epsilon_h / \ln\epsilon_a},

    which equals :math:`3/2` for the paper's values :math:`\epsilon_a = 10^{-3}`,
    :math:`\epsilon_h = 0.1`.

    Args:
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        float: The coefficient :math:`c`
    """
    return 1 / float(bending_coefficient(1.0, eps_a, eps_h))


def _solve_clamped_free(rhs: Polynomial) -> Polynomial:
    r"""Solve :math:`u'''' = f(s)` with clamped-free boundary conditions.

    The boundary conditions are :math:`u(0) = u'(0) = 0` and
    :math:`u''(1) = u'''(1) = 0`. The particular solution is the fourfold integral of
    :math:`f` vanishing with its first three derivatives at :math:`s = 0`; the
    homogeneous part :math:`a s^2 + b s^3` enforces the free-end conditions.

    Args:
        rhs: The polynomial right-hand side :math:`f(s)`

    Returns:
        :class:`~numpy.polynomial.Polynomial`: The solution :math:`u(s)`
    """
    particular = rhs.integ(4, lbnd=0)  # all integration constants vanish at s = 0
    b = -particular.deriv(3)(1.0) / 6
    a = -(particular.deriv(2)(1.0) + 6 * b) / 2
    return particular + Polynomial([0, 0, a, b])


def small_bu_x1_polynomial(
    *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> Polynomial:
    r"""Leading-order deflection :math:`x_1(s)` as a polynomial.

    Solves :math:`\partial_s^4 x_1 = c` (Eq. `x4stip` for general :math:`c`, see
    :func:`small_bu_coefficient`) with clamped-free boundary conditions:

    .. math::
        x_1(s) = \frac{c}{24}\left(s^4 - 4 s^3 + 6 s^2\right),

    i.e. :math:`s^4/16 - s^3/4 + 3 s^2/8` at the paper's default values.

    Args:
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`~numpy.polynomial.Polynomial`: :math:`x_1(s)`
    """
    c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
    return _solve_clamped_free(Polynomial([c]))


def small_bu_y2_polynomial(
    *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> Polynomial:
    r"""Second-order deflection :math:`y_2(s)` as a polynomial.

    Solves :math:`\partial_s^4 y_2 = 2 c\, x_1(s)` with clamped-free boundary
    conditions (corrections to :math:`d` and to the log factor only enter at
    :math:`O(\mathrm{Bu}^3)`), which gives

    .. math::
        y_2(s) = c^2 \left(\frac{s^8}{20160} - \frac{s^7}{2520} + \frac{s^6}{720}
            - \frac{s^3}{60} + \frac{13 s^2}{360}\right),

    reducing to Eq. `ytip`,
    :math:`s^8/8960 - s^7/1120 + s^6/320 - 3 s^3/80 + 13 s^2/160`, for
    :math:`c = 3/2`.

    Args:
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`~numpy.polynomial.Polynomial`: :math:`y_2(s)`
    """
    c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
    x1 = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    return _solve_clamped_free(2 * c * x1)


def small_bu_x1(
    s: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Evaluate the leading-order deflection :math:`x_1(s)`.

    See :func:`small_bu_x1_polynomial`.

    Args:
        s: Arclength(s) in :math:`[0, 1]`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`numpy.ndarray`: :math:`x_1(s)`
    """
    poly = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    return poly(np.asarray(s, dtype=float))


def small_bu_y2(
    s: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Evaluate the second-order deflection :math:`y_2(s)`.

    See :func:`small_bu_y2_polynomial`.

    Args:
        s: Arclength(s) in :math:`[0, 1]`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`numpy.ndarray`: :math:`y_2(s)`
    """
    poly = small_bu_y2_polynomial(eps_a=eps_a, eps_h=eps_h)
    return poly(np.asarray(s, dtype=float))


def small_bu_shape(
    bundling_number: float,
    s: ArrayLike,
    *,
    eps_a: float = EPS_A_DEFAULT,
    eps_h: float = EPS_H_DEFAULT,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Small-Bu steady shape of filament 1 of the symmetric pair.

    .. math::
        x = \mathrm{Bu}\, x_1(s) + O(\mathrm{Bu}^3), \qquad
        y = -\frac12 + \mathrm{Bu}^2 y_2(s) + O(\mathrm{Bu}^4)

    The base of filament 1 is at :math:`(0, -1/2)`; filament 2 is at :math:`(-x, -y)`.

    Args:
        bundling_number: The Bundling number :math:`\mathrm{Bu}`
        s: Arclength(s) in :math:`[0, 1]`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        tuple: The components ``(x, y)`` of the projected shape
    """
    x = bundling_number * small_bu_x1(s, eps_a=eps_a, eps_h=eps_h)
    y = -0.5 + bundling_number**2 * small_bu_y2(s, eps_a=eps_a, eps_h=eps_h)
    return x, y


def small_bu_tip_values(
    bundling_number: float,
    *,
    eps_a: float = EPS_A_DEFAULT,
    eps_h: float = EPS_H_DEFAULT,
) -> tuple[float, float, float, float]:
    r"""Tip displacement and elastic force density of the small-Bu solution.

    At the paper's default values

    .. math::
        x(1) = \frac{3}{16}\mathrm{Bu}, \quad
        y(1) = -\frac12 + \frac{413}{8960}\mathrm{Bu}^2, \quad
        \partial_s^4 x(1) = \frac32 \mathrm{Bu}, \quad
        \partial_s^4 y(1) = \frac{9}{16}\mathrm{Bu}^2.

    Args:
        bundling_number: The Bundling number :math:`\mathrm{Bu}`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        tuple: ``(x, y, x_4s, y_4s)`` evaluated at the tip :math:`s = 1`
    """
    x1 = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    y2 = small_bu_y2_polynomial(eps_a=eps_a, eps_h=eps_h)
    bu = bundling_number
    return (
        float(bu * x1(1.0)),
        float(-0.5 + bu**2 * y2(1.0)),
        float(bu * x1.deriv(4)(1.0)),
        float(bu**2 * y2.deriv(4)(1.0)),
    )


def toy_model_rate(x: ArrayLike, y: ArrayLike, B: float) -> tuple[Any, Any]:
    r"""Velocity of cylinder 1 in the two-dimensional toy model.

    .. math::
        \partial_t \begin{bmatrix} x \\ y \end{bmatrix}
        = -\begin{bmatrix} x \\ y + \frac12 \end{bmatrix}
        + \frac{\mathrm{B}}{d^2} \begin{bmatrix} -y \\ x \end{bmatrix},
        \qquad d = 2\sqrt{x^2 + y^2}

    Cylinder 1 is tethered elastically to :math:`(0, -1/2)`; cylinder 2 sits at
    :math:`(-x, -y)` by symmetry.

    Args:
        x: :math:`x` position(s) of cylinder 1
        y: :math:`y` position(s) of cylinder 1
        B: The dimensionless interaction coefficient :math:`\mathrm{B}`

    Returns:
        tuple: ``(dx/dt, dy/dt)``
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    d2 = 4 * (x**2 + y**2)
    return -x - B * y / d2, -(y + 0.5) + B * x / d2


def toy_model_steady_states(B: float) -> list[tuple[float, float, float]]:
    r"""Steady states of the two-dimensional toy model.

    Elastic and hydrodynamic forces balance when

    .. math::
        \mathrm{B} = d \sqrt{1 - d^2}
        \quad\Leftrightarrow\quad
        d^2 = \frac{1 \pm \sqrt{1 - 4 \mathrm{B}^2}}{2},

    and then, with :math:`b = \mathrm{B}/d^2`, the position is
    :math:`(x, y) = (b, -1) / [2 (1 + b^2)]` (on the circle of diameter 1/2 through
    the origin and the reference point). Two branches exist for
    :math:`|\mathrm{B}| < 1/2`, they merge at :math:`d = 1/\sqrt2` for
    :math:`|\mathrm{B}| = 1/2`, and there is no steady state beyond.

    Args:
        B: The dimensionless interaction coefficient :math:`\mathrm{B}`

    Returns:
        list: Tuples ``(x, y, d)``, ordered by decreasing :math:`d`, so the first
        entry is the stable branch connected to the reference state at
        :math:`\mathrm{B} = 0`; empty if :math:`|\mathrm{B}| > 1/2`.
    """
    disc = 1 - 4 * B**2
    if disc < 0:
        return []
    if B == 0:
        return [(0.0, -0.5, 1.0)]  # the second branch degenerates to d = 0
    root = math.sqrt(disc)
    d2_values = [(1 + root) / 2] if root == 0 else [(1 + root) / 2, (1 - root) / 2]
    states = []
    for d2 in d2_values:
        b = B / d2
        states.append((b / (2 * (1 + b**2)), -1 / (2 * (1 + b**2)), math.sqrt(d2)))
    return states


def toy_model_trajectory(
    B: float,
    *,
    x0: float = 0.0,
    y0: float = -0.5,
    t_final: float = 200.0,
    d_min: float = 1e-2,
    method: str = "LSODA",
    rtol: float = 1e-10,
    atol: float = 1e-12,
):
    r"""Integrate the toy model in time with :func:`scipy.integrate.solve_ivp`.

    The integration stops early (``status == 1``) when the distance between the
    cylinders falls to ``d_min``, where the hydrodynamic term
    :math:`\propto 1/d` diverges.

    Args:
        B: The dimensionless interaction coefficient :math:`\mathrm{B}`
        x0: Initial :math:`x` position of cylinder 1
        y0: Initial :math:`y` position of cylinder 1
        t_final: Final time
        d_min: Distance at which the integration is stopped
        method: Integration method passed to :func:`~scipy.integrate.solve_ivp`
        rtol: Relative tolerance
        atol: Absolute tolerance

    Returns:
        The result object of :func:`~scipy.integrate.solve_ivp`; ``result.y`` holds
        the trajectory :math:`(x(t), y(t))`
    """

    def rhs(t: float, u: np.ndarray) -> list[float]:
        vx, vy = toy_model_rate(u[0], u[1], B)
        return [float(vx), float(vy)]

    def collapse(t: float, u: np.ndarray) -> float:
        return 2 * math.hypot(u[0], u[1]) - d_min

    collapse.terminal = True  # type: ignore[attr-defined]
    collapse.direction = -1  # type: ignore[attr-defined]

    return solve_ivp(
        rhs,
        (0.0, t_final),
        [x0, y0],
        method=method,
        events=collapse,
        rtol=rtol,
        atol=atol,
    )


def tip_stiffnesses(
    *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> tuple[float, float]:
    r"""Linear tip force-displacement coefficients inferred at small Bu (Eq. `linear`).

    From the small-Bu tip values (see :func:`small_bu_tip_values`)

    .. math::
        k_x = \frac{\partial_s^4 x(1)}{x(1)} = \frac{\partial_s^4 x_1(1)}{x_1(1)},
        \qquad
        k_y = \frac{\partial_s^4 y(1)}{y(1) + 1/2}
            = \frac{\partial_s^4 y_2(1)}{y_2(1)}.

    Both ratios are independent of :math:`c` and hence of :math:`\epsilon_a`,
    :math:`\epsilon_h`: :math:`k_x = 8` and :math:`k_y = 5040/413`.

    Args:
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        tuple: ``(k_x, k_y)``
    """
    x1 = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    y2 = small_bu_y2_polynomial(eps_a=eps_a, eps_h=eps_h)
    k_x = x1.deriv(4)(1.0) / x1(1.0)
    k_y = y2.deriv(4)(1.0) / y2(1.0)
    return float(k_x), float(k_y)


def tip_model_x(
    y: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Tip position :math:`x \ge 0` of the continuous tip model (Eq. `x`).

    Parallelism of the elastic and hydrodynamic force vectors (Eq. `vectors`) gives

    .. math::
        x^2 = -\frac{k_y}{k_x}\, y \left(y + \frac12\right)
            = -\frac{630}{413}\, y \left(y + \frac12\right).

    The positive root is the one for filament 1 rotating with :math:`\mathrm{Bu} > 0`.

    Args:
        y: Tip position(s) :math:`y \in [-1/2, 0]`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`numpy.ndarray`: The tip position :math:`x`
    """
    k_x, k_y = tip_stiffnesses(eps_a=eps_a, eps_h=eps_h)
    y = np.asarray(y, dtype=float)
    return np.sqrt(-(k_y / k_x) * y * (y + 0.5))


def tip_model_distance(
    y: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Tip-to-tip distance :math:`d` of the continuous tip model (Eq. `d`).

    .. math::
        \frac{d^2}{4} = x^2 + y^2 = -\frac{217}{413} y^2 - \frac{315}{413} y

    Args:
        y: Tip position(s) :math:`y \in [-1/2, 0]`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`numpy.ndarray`: The distance :math:`d`
    """
    x = tip_model_x(y, eps_a=eps_a, eps_h=eps_h)
    return 2 * np.hypot(x, np.asarray(y, dtype=float))


def tip_model_bundling_number(
    y: ArrayLike, *, eps_a: float = EPS_A_DEFAULT, eps_h: float = EPS_H_DEFAULT
) -> np.ndarray:
    r"""Bundling number of a steady tip position in the tip model (Eq. `Bulimit`).

    The first row of Eq. `vectors`, :math:`\Lambda(d)\, k_x x = 2\mathrm{Bu}(-y)/d^2`,
    gives

    .. math::
        \mathrm{Bu} = -\left(1 - \frac{\ln \epsilon_h d}{\ln\epsilon_a}\right)
            \frac{k_x}{2} \frac{x d^2}{y}
            = -\left(1 - \frac{\ln \epsilon_h d}{\ln\epsilon_a}\right)
            \frac{4 x d^2}{y},

    which is positive for :math:`-1/2 < y < 0` (as long as
    :math:`\epsilon_h d > \epsilon_a`) and reproduces :math:`x(1) = 3\mathrm{Bu}/16`
    at small Bu.

    Args:
        y: Tip position(s) :math:`y \in (-1/2, 0)`
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`

    Returns:
        :class:`numpy.ndarray`: The Bundling number :math:`\mathrm{Bu}(y)`
    """
    k_x, _ = tip_stiffnesses(eps_a=eps_a, eps_h=eps_h)
    y = np.asarray(y, dtype=float)
    x = tip_model_x(y, eps_a=eps_a, eps_h=eps_h)
    d = tip_model_distance(y, eps_a=eps_a, eps_h=eps_h)
    factor = log_factor(d, eps_a=eps_a, eps_h=eps_h)
    return -factor * (k_x / 2) * x * d**2 / y


def tip_model_critical(
    *,
    eps_a: float = EPS_A_DEFAULT,
    eps_h: float = EPS_H_DEFAULT,
    num_scan: int = 1001,
    xatol: float = 1e-12,
) -> tuple[float, float, float, float]:
    r"""Largest Bundling number with a steady state in the tip model (Fig. 17).

    :math:`\mathrm{Bu}(y)` of :func:`tip_model_bundling_number` is maximised over
    :math:`-1/2 < y < 0`: a coarse scan locates the maximum, which is then refined by
    a bounded scalar maximisation (:func:`scipy.optimize.minimize_scalar`) in the
    neighbouring interval. At the paper's values this gives
    :math:`\mathrm{Bu}_\mathrm{max} \approx 1.987` at :math:`(x, y) \approx
    (0.307, -0.225)` and :math:`d \approx 0.762`.

    Args:
        eps_a: Slenderness :math:`\epsilon_a`
        eps_h: Relative base spacing :math:`\epsilon_h`
        num_scan: Number of points of the initial scan
        xatol: Absolute tolerance in :math:`y` of the bounded maximisation

    Returns:
        tuple: ``(bu_max, x, y, d)`` at the maximum
    """
    ys = np.linspace(-0.5, 0.0, num_scan)[1:-1]
    bus = tip_model_bundling_number(ys, eps_a=eps_a, eps_h=eps_h)
    i = int(np.nanargmax(bus))
    lo = ys[i - 1] if i > 0 else -0.5
    hi = ys[i + 1] if i < len(ys) - 1 else 0.0

    def objective(y: float) -> float:
        return -float(tip_model_bundling_number(y, eps_a=eps_a, eps_h=eps_h))

    res = minimize_scalar(
        objective, bounds=(lo, hi), method="bounded", options={"xatol": xatol}
    )
    y_max = float(res.x)
    return (
        -float(res.fun),
        float(tip_model_x(y_max, eps_a=eps_a, eps_h=eps_h)),
        y_max,
        float(tip_model_distance(y_max, eps_a=eps_a, eps_h=eps_h)),
    )


def bundling_instability_estimate(
    bu_crossing: float = 2.1,
    *,
    length_ratio: float = 2 / 3,
    spacing_ratio: float = 2.0,
) -> float:
    r"""Heuristic estimate of the Bundling number of the crossing-bundling transition.

    The crossing shape is treated as a new pair of filaments of length
    :math:`\ell L` and base spacing :math:`\eta h_0` (:math:`\ell = 2/3`,
    :math:`\eta = 2`), which becomes unstable when its own Bundling number
    :math:`\mathrm{Bu}\, \ell^4/\eta^2` reaches the crossing value. Since
    :math:`\mathrm{Bu} \propto L^4 / h_0^2`,

    .. math::
        \mathrm{Bu}_\mathrm{bundle} \approx \mathrm{Bu}_\mathrm{cross}
            \frac{\eta^2}{\ell^4}
            = \mathrm{Bu}_\mathrm{cross} \left(\frac32\right)^4 2^2
            \approx 42.5 \quad\text{for}\quad \mathrm{Bu}_\mathrm{cross} = 2.1.

    Args:
        bu_crossing: Critical Bundling number of the crossing instability
        length_ratio: Length of the filament part beyond the crossing point relative
            to :math:`L`
        spacing_ratio: Tip separation of the crossing shape relative to :math:`h_0`

    Returns:
        float: The estimated critical Bundling number
    """
    return bu_crossing * spacing_ratio**2 / length_ratio**4
