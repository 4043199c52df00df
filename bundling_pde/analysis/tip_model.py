r"""The continuous tip model of the symmetric pair (Eqs. `linear` - `Bulimit`, Fig. 17).

The tips are held by linear springs whose stiffnesses :math:`k_x, k_y` are read off
the small-Bu asymptotics (:mod:`bundling_pde.analysis.asymptotics`); a steady tip
position balances them against the rotlet force, and the largest Bundling number
with such a balance estimates the crossing instability.

.. autosummary::
   :nosignatures:

   tip_stiffnesses
   tip_model_x
   tip_model_distance
   tip_model_bundling_number
   tip_model_critical
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from ..model.scene import DEFAULT_EPS_A, DEFAULT_EPS_H
from .asymptotics import log_factor, small_bu_x1_polynomial, small_bu_y2_polynomial


def tip_stiffnesses(
    *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
) -> tuple[float, float]:
    r"""Linear tip force-displacement coefficients inferred at small Bu (Eq. `linear`).

    From the small-Bu tip values (see :func:`~bundling_pde.analysis.asymptotics.small_bu_tip_values`)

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
    y: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    y: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    y: ArrayLike, *, eps_a: float = DEFAULT_EPS_A, eps_h: float = DEFAULT_EPS_H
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
    eps_a: float = DEFAULT_EPS_A,
    eps_h: float = DEFAULT_EPS_H,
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
