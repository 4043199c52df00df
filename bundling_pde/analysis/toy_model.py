r"""The two-dimensional toy model of two elastically tethered rotating cylinders.

Section "Conformation instabilities" of Man, Page, Poole & Lauga (Fig. 16): cylinder 1
at :math:`(x, y)` is tethered to :math:`(0, -1/2)`, cylinder 2 sits at :math:`(-x, -y)`,
and their rotlet flows push each other sideways with the coefficient
:math:`\mathrm{B}`. Steady states exist for :math:`|\mathrm{B}| \le 1/2` only.

.. autosummary::
   :nosignatures:

   toy_model_rate
   toy_model_steady_states
   toy_model_trajectory
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

TOY_MODEL_CRITICAL_B = 0.5
"""float: largest coefficient B of the toy model that admits a steady state"""
TOY_MODEL_CRITICAL_DISTANCE = 1 / math.sqrt(2)
"""float: cylinder distance d of the toy model at the critical point B = 1/2"""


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
