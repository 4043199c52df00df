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
* The two-dimensional toy model of two tethered rotating cylinders is in
  :mod:`bundling_pde.analysis.toy_model`, the continuous tip model (Eqs. `linear` -
  `Bulimit`, Fig. 17) in :mod:`bundling_pde.analysis.tip_model`.
* Heuristic estimate of the crossing-to-bundling transition:
  :func:`bundling_instability_estimate`.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike

from ..model.interactions import bending_coefficient
from ..model.scene import DEFAULT_EPS_A, DEFAULT_EPS_H


def log_factor(
    d: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    s: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    s: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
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
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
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
