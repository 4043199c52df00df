r"""The tableaux of the Rosenbrock solver (:mod:`bundling_pde.numerics.rosenbrock`),
in the transformed form of Hairer & Wanner (Solving ODEs II, IV.7),

.. math::
    (I - \gamma\tau W)\,U_i = \tau f\Big(y_n + \sum_{j<i} a_{ij} U_j\Big)
        + \sum_{j<i} s_{ij} U_j, \qquad
    y_{n+1} = y_n + \sum_i m_i U_i,

with the error estimate :math:`\sum_i e_i U_i`, and the choice of ``scheme="auto"``.

.. autosummary::
   :nosignatures:

   Tableau
   ROS2
   ROS34PW2
   RODAS5P
   check_scheme
   lu_window
   w_stability
   choose_scheme
"""

from __future__ import annotations

import math

import numpy as np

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


ROS34PW2_LU_WINDOW = (0.5, 1.4)
r"""(float, float): the ratios :math:`\tau/\tau_\text{LU}` for which ROS34PW2 keeps
the LU of :math:`I - \gamma\tau_\text{LU} J` (it then sees :math:`W = cJ`,
:math:`c = \tau_\text{LU}/\tau \in [0.71, 2]`): A-stable there, with
:math:`|R(-\infty)| \le 0.72` (A-stable for :math:`c` in about [0.62, 2.55] only,
see :func:`w_stability`)"""

ROS2_LU_WINDOW = (0.5, 2.0)
r"""(float, float): the window of ROS2 (:math:`c \in [0.5, 2]`; A-stable for
:math:`c` from about 0.15 up)"""

DEFAULT_LU_WINDOW = (1 / 1.2, 1.2)
"""(float, float): the window of a W-method that is given none"""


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
        w_method (bool): whether the order holds for any :math:`W` (else it needs
            :math:`W = J`)
        lu_window (tuple): ratios :math:`\tau/\tau_\text{LU}` for which a W-method
            keeps its LU (see :func:`lu_window`)
    """

    def __init__(
        self, gamma, a, s, c, m, e, order, *, w_method=True, lu_window=DEFAULT_LU_WINDOW
    ):
        self.gamma = float(gamma)
        self.a, self.s = np.asarray(a, float), np.asarray(s, float)
        self.c, self.m, self.e = (np.asarray(v, float) for v in (c, m, e))
        self.order = order
        self.stages = len(self.m)
        self.w_method = w_method
        self.lu_window = tuple(float(v) for v in lu_window)

    @classmethod
    def from_scaled(cls, gamma, a, c_couple, c, b, b_embedded, order, **kwargs):
        r"""Transform the form of Hairer & Wanner's RODAS code (and of Julia's
        OrdinaryDiffEq), :math:`(I/(\gamma\tau) - J) k_i = f(y + \sum a_{ij} k_j) +
        \sum C_{ij} k_j/\tau`, :math:`y_{n+1} = y_n + \sum b_i k_i`: with :math:`k =
        \gamma U` every coefficient is multiplied by :math:`\gamma`."""
        gamma = float(gamma)
        scaled = (gamma * np.asarray(v, float) for v in (a, c_couple))
        weights = (
            gamma * np.asarray(v, float) for v in (b, np.subtract(b, b_embedded))
        )
        return cls(gamma, *scaled, c, *weights, order, **kwargs)

    @classmethod
    def from_standard(cls, gamma, a, g, b, b_embedded, order, **kwargs) -> Tableau:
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
            **kwargs,
        )


ROS34PW2 = Tableau.from_standard(
    **ROS34PW2_COEFFICIENTS, order=3, lu_window=ROS34PW2_LU_WINDOW
)
"""Tableau: ROS34PW2 in the transformed form (the default scheme)"""

ROS2 = Tableau(
    gamma=1 + 1 / math.sqrt(2),
    a=[[0, 0], [1, 0]],
    s=[[0, 0], [-2, 0]],
    c=[0, 1],
    m=[1.5, 0.5],
    e=[0.5, 0.5],
    order=2,
    lu_window=ROS2_LU_WINDOW,
)
r"""Tableau: ROS2 of Verwer, Spee, Blom & Hundsdorfer (SIAM J. Sci. Comput. 20, 1999):
:math:`(I - \gamma\tau W) U_1 = \tau f(y_n)`, :math:`(I - \gamma\tau W) U_2 = \tau
f(y_n + U_1) - 2 U_1`, :math:`y_{n+1} = y_n + \tfrac32 U_1 + \tfrac12 U_2`, with
:math:`\gamma = 1 + 1/\sqrt2`; the embedded solution is the linearly implicit Euler
:math:`y_n + U_1`. Second order for any :math:`W`, L-stable."""

_RODAS5P_A = [
    [],
    [3.0],
    [2.849394379747939, 0.45842242204463923],
    [-6.954028509809101, 2.489845061869568, -10.358996098473584],
    [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641],
    [
        -7.502846399306121,
        2.561846144803919,
        -11.627539656261098,
        -0.18268767659942256,
        0.030198172008377946,
    ],
]
_RODAS5P_C = [
    [],
    [-14.155112264123755],
    [-17.97296035885952, -2.859693295451294],
    [147.12150275711716, -1.41221402718213, 71.68940251302358],
    [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306],
    [
        24.854864614690072,
        -3.0009227002832186,
        47.4931110020768,
        5.5814197821558125,
        -0.6610691825249471,
    ],
    [
        30.91273214028599,
        -3.1208243349937974,
        77.79954646070892,
        34.28646028294783,
        -19.097331116725623,
        -28.087943162872662,
    ],
    [
        37.80277123390563,
        -3.2571969029072276,
        112.26918849496327,
        66.9347231244047,
        -40.06618937091002,
        -54.66780262877968,
        -9.48861652309627,
    ],
]


def _rodas5p() -> Tableau:
    """Rodas5P in the transformed form: stages 7 and 8 are the solution of the
    stage before plus its increment (stiffly accurate), the solution is stage 8's,
    the error estimate its last increment."""
    stages = 8
    a = np.zeros((stages, stages))
    for i, row in enumerate(_RODAS5P_A):
        a[i, : len(row)] = row
    a[6, :5], a[6, 5] = a[5, :5], 1.0
    a[7, :6], a[7, 6] = a[6, :6], 1.0
    c_couple = np.zeros((stages, stages))
    for i, row in enumerate(_RODAS5P_C):
        c_couple[i, : len(row)] = row
    b = np.append(a[7, :7], 1.0)
    b_embedded = np.append(a[7, :7], 0.0)
    nodes = [0.0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716]
    nodes += [0.4288403609558664, 1.0, 1.0, 1.0]
    return Tableau.from_scaled(
        0.21193756319429014, a, c_couple, nodes, b, b_embedded, 5, w_method=False
    )


RODAS5P = _rodas5p()
r"""Tableau: Rodas5P of Steinebach (BIT 63, 2023; the coefficients of Julia's
OrdinaryDiffEq): eight stages, order five with an embedded method of order four,
L-stable and stiffly accurate. Not a W-method: its order needs the exact Jacobian
at every step, so the solver evaluates the Jacobian at every step and factorises
for every new step size (no reuse)."""

SCHEMES = {"ros2": ROS2, "ros34pw2": ROS34PW2, "rodas5p": RODAS5P}
"""dict: available schemes (``scheme="auto"`` chooses by tolerance, see
:func:`choose_scheme`)"""

RODAS5P_RTOL = 1e-4
"""float: ``scheme="auto"`` takes Rodas5P at this `rtol` and below on the compiled
engine, ROS34PW2 otherwise (see :func:`choose_scheme`)"""


def check_scheme(scheme) -> str:
    """`scheme` if it names a scheme or is ``"auto"``, else ValueError naming them."""
    if scheme != "auto" and scheme not in SCHEMES:
        raise ValueError(
            f"scheme must be one of {['auto', *sorted(SCHEMES)]}, got {scheme!r}"
        )
    return scheme


def choose_scheme(scheme: str, rtol: float, *, compiled: bool) -> str:
    """The scheme `scheme` names: itself, or for ``"auto"`` the fifth-order Rodas5P
    where its Jacobian and LU at every step are cheap (the compiled engine: banded,
    compiled Jacobians) and the tolerance is tight (`rtol` <= :data:`RODAS5P_RTOL`),
    else the third-order W-method ROS34PW2, which keeps its Jacobian and LU across
    steps (the nonlocal models' dense Jacobians, automatic ones)."""
    if scheme == "auto":
        return "rodas5p" if compiled and rtol <= RODAS5P_RTOL else "ros34pw2"
    return scheme


def lu_window(tableau) -> tuple[float, float]:
    r"""The lowest and highest ratio :math:`\tau/\tau_\text{LU}` of a step to the
    factorised one for which a scheme keeps its LU: the tableau's ``lu_window``,
    exactly 1 for a method that is not a W-method (``tableau.w_method`` false: its
    order needs :math:`W = J`)."""
    if not tableau.w_method:
        return (1.0, 1.0)
    low, high = tableau.lu_window
    return (float(low), float(high))


def w_stability(tableau, c: float, z) -> np.ndarray:
    r"""The stability function :math:`R(z)` of a scheme that factorises
    :math:`I - \gamma\tau_\text{LU} J` for the step :math:`\tau`, on
    :math:`y' = \lambda y` (:math:`z = \tau\lambda`, :math:`W = c J`,
    :math:`c = \tau_\text{LU}/\tau`):

    .. math::
        (1 - \gamma c z)\,U_i = z\Big(1 + \sum_{j<i} a_{ij} U_j\Big)
            + \sum_{j<i} s_{ij} U_j, \qquad R = 1 + \sum_i m_i U_i.

    Args:
        tableau (:class:`Tableau`): the scheme
        c (float): the ratio of the factorised step to the step
        z (array): points of the complex plane

    Returns:
        :class:`numpy.ndarray`: :math:`R(z)`"""
    z = np.asarray(z, dtype=complex)
    stages: list[np.ndarray] = []
    for i in range(tableau.stages):
        rhs = z * (1 + sum(tableau.a[i, j] * stages[j] for j in range(i)))
        rhs = rhs + sum(tableau.s[i, j] * stages[j] for j in range(i))
        stages.append(rhs / (1 - tableau.gamma * c * z))
    return 1 + sum(m * u for m, u in zip(tableau.m, stages, strict=True))
