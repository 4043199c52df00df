r"""Dimensional form of the Bundling number and the paper's experimental parameters.

Filaments of radius :math:`a`, length :math:`L` and Young's modulus :math:`E`, clamped
a distance :math:`h_0` apart and rotated at rate :math:`\omega_0` in a fluid of
viscosity :math:`\mu`, have bending modulus and perpendicular drag coefficient

.. math::
    A = \frac{\pi E a^4}{4}, \qquad \xi_\perp = \frac{4 \pi \mu}{\ln(L/a)} .

With :math:`\epsilon_a = a/L` and :math:`\epsilon_h = h_0/L`, the Sperm number
(Eq. ``Sp``) and the Bundling number (Eqs. ``eq:Bu`` and ``Bu-dimensional``) are

.. math::
    \mathrm{Sp}^4 = \frac{\xi_\perp \omega_0 L^4}{A}, \qquad
    \mathrm{Bu} = \frac{\epsilon_a^2 \mathrm{Sp}^4}{\epsilon_h^2}
        = \frac{\xi_\perp \omega_0 a^2 L^4}{h_0^2 A} .

All quantities are in SI units: lengths in m, :math:`E` in Pa, :math:`\mu` in Pa s,
:math:`\omega_0` in rad/s and :math:`A` in N m². Bu is signed: a negative
:math:`\omega_0` denotes counter-rotation. The functions accept numpy arrays, which are
broadcast against each other, and return a float when all inputs are scalars.

The module also records the parameters of the experiments (Figs. 19 and 20 of the
paper): polystyrene filaments rotated in silicone oil.

.. autosummary::
   :nosignatures:

   bending_modulus
   perpendicular_drag
   eps_a
   eps_h
   sperm_number
   bundling_number
   critical_rotation_rate
   reynolds_number
   FilamentSet
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_LENGTH = "a positive length in metres"


def _check(name: str, value, allowed: str, *, positive: bool = True, below=None):
    """Return `value` as a float array, or raise :class:`ValueError` naming `name`.

    Args:
        name (str):
            Name of the parameter used in the error message
        value (float or :class:`~numpy.ndarray`):
            The value(s) to check; each must be finite
        allowed (str):
            Description of the allowed range used in the error message
        positive (bool):
            Whether the values must be strictly positive
        below (float or :class:`~numpy.ndarray`, optional):
            Values must be strictly smaller than this (broadcast against `value`)
    """
    arr = np.asarray(value, dtype=float)
    ok = np.isfinite(arr)
    if positive:
        ok &= arr > 0
    if below is not None:
        ok = ok & (arr < below)
    if not np.all(ok):
        bad = np.broadcast_to(arr, ok.shape)[~ok].flat[0]
        raise ValueError(f"{name} must be {allowed}, got {bad:g}")
    return arr


def _result(x):
    """Return a 0-d result as a python float and arrays unchanged."""
    return float(x) if np.ndim(x) == 0 else x


def bending_modulus(E, a):
    r"""Bending modulus of a filament with circular cross section.

    .. math::
        A = \frac{\pi E a^4}{4}

    Args:
        E (float or :class:`~numpy.ndarray`): Young's modulus in Pa
        a (float or :class:`~numpy.ndarray`): Filament radius in m

    Returns:
        The bending modulus :math:`A` in N m²
    """
    E = _check("E", E, "a positive Young's modulus in pascals")
    a = _check("a", a, _LENGTH)
    return _result(math.pi * E * a**4 / 4)


def perpendicular_drag(mu, a, L):
    r"""Resistive-force coefficient for motion perpendicular to a slender filament.

    .. math::
        \xi_\perp = \frac{4 \pi \mu}{\ln(L/a)}

    Args:
        mu (float or :class:`~numpy.ndarray`): Dynamic viscosity in Pa s
        a (float or :class:`~numpy.ndarray`): Filament radius in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m

    Returns:
        The drag per unit length and velocity :math:`\xi_\perp` in Pa s
    """
    mu = _check("mu", mu, "a positive viscosity in pascal seconds")
    L = _check("L", L, _LENGTH)
    a = _check("a", a, f"{_LENGTH} smaller than L", below=L)
    return _result(4 * math.pi * mu / np.log(L / a))


def eps_a(a, L):
    r"""Slenderness of the filament, :math:`\epsilon_a = a / L`.

    Args:
        a (float or :class:`~numpy.ndarray`): Filament radius in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m

    Returns:
        The dimensionless ratio :math:`\epsilon_a`
    """
    L = _check("L", L, _LENGTH)
    a = _check("a", a, f"{_LENGTH} smaller than L", below=L)
    return _result(a / L)


def eps_h(h0, L):
    r"""Relative filament separation, :math:`\epsilon_h = h_0 / L`.

    Args:
        h0 (float or :class:`~numpy.ndarray`): Separation in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m

    Returns:
        The dimensionless ratio :math:`\epsilon_h`
    """
    L = _check("L", L, _LENGTH)
    h0 = _check("h0", h0, f"{_LENGTH} smaller than L", below=L)
    return _result(h0 / L)


def _sp4(E, a, L, mu, omega_0):
    """Return :math:`\\mathrm{Sp}^4` after validating all inputs."""
    omega_0 = _check(
        "omega_0", omega_0, "a finite rotation rate in rad/s", positive=False
    )
    A = bending_modulus(E, a)
    return perpendicular_drag(mu, a, L) * omega_0 * np.asarray(L, dtype=float) ** 4 / A


def sperm_number(*, E, a, L, mu, omega_0):
    r"""Sperm number comparing viscous drag and elasticity (Eq. ``Sp``).

    .. math::
        \mathrm{Sp}^4 = \frac{\xi_\perp \omega_0 L^4}{A}

    A negative :math:`\omega_0` gives a negative Sp, i.e. :math:`\mathrm{Sp}` is the
    signed fourth root so that :math:`\operatorname{sign}(\mathrm{Sp})\,\mathrm{Sp}^4
    = \xi_\perp \omega_0 L^4 / A`.

    Args:
        E (float or :class:`~numpy.ndarray`): Young's modulus in Pa
        a (float or :class:`~numpy.ndarray`): Filament radius in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m
        mu (float or :class:`~numpy.ndarray`): Dynamic viscosity in Pa s
        omega_0 (float or :class:`~numpy.ndarray`): Rotation rate in rad/s

    Returns:
        The dimensionless Sperm number Sp
    """
    sp4 = _sp4(E, a, L, mu, omega_0)
    return _result(np.sign(sp4) * np.abs(sp4) ** 0.25)


def bundling_number(*, E, a, L, h0, mu, omega_0):
    r"""Bundling number of two co-rotating filaments (Eq. ``Bu-dimensional``).

    .. math::
        \mathrm{Bu} = \frac{\xi_\perp \omega_0 a^2 L^4}{h_0^2 A}
            = \frac{\epsilon_a^2 \omega_0 T_b}{\epsilon_h^2}

    Args:
        E (float or :class:`~numpy.ndarray`): Young's modulus in Pa
        a (float or :class:`~numpy.ndarray`): Filament radius in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m
        h0 (float or :class:`~numpy.ndarray`): Separation in m, smaller than `L`
        mu (float or :class:`~numpy.ndarray`): Dynamic viscosity in Pa s
        omega_0 (float or :class:`~numpy.ndarray`):
            Rotation rate in rad/s; negative values denote counter-rotation

    Returns:
        The dimensionless (signed) Bundling number Bu
    """
    ratio = (eps_a(a, L) / eps_h(h0, L)) ** 2
    return _result(ratio * _sp4(E, a, L, mu, omega_0))


def critical_rotation_rate(bu, *, E, a, L, h0, mu):
    r"""Rotation rate at which the filaments reach a given Bundling number.

    Inverse of :func:`bundling_number`:

    .. math::
        \omega_0 = \frac{\mathrm{Bu}\, h_0^2 A}{\xi_\perp a^2 L^4}

    Args:
        bu (float or :class:`~numpy.ndarray`): The (signed) Bundling number
        E (float or :class:`~numpy.ndarray`): Young's modulus in Pa
        a (float or :class:`~numpy.ndarray`): Filament radius in m, smaller than `L`
        L (float or :class:`~numpy.ndarray`): Filament length in m
        h0 (float or :class:`~numpy.ndarray`): Separation in m, smaller than `L`
        mu (float or :class:`~numpy.ndarray`): Dynamic viscosity in Pa s

    Returns:
        The rotation rate :math:`\omega_0` in rad/s
    """
    bu = _check("bu", bu, "a finite Bundling number", positive=False)
    bu_per_omega = bundling_number(E=E, a=a, L=L, h0=h0, mu=mu, omega_0=1.0)
    return _result(bu / bu_per_omega)


def reynolds_number(*, rho, a, omega_0, mu):
    r"""Reynolds number of the filament rotation, based on its radius.

    .. math::
        \mathrm{Re} = \frac{\rho a^2 |\omega_0|}{\mu}

    Args:
        rho (float or :class:`~numpy.ndarray`): Fluid density in kg/m³
        a (float or :class:`~numpy.ndarray`): Filament radius in m
        omega_0 (float or :class:`~numpy.ndarray`): Rotation rate in rad/s
        mu (float or :class:`~numpy.ndarray`): Dynamic viscosity in Pa s

    Returns:
        The (non-negative) Reynolds number Re
    """
    rho = _check("rho", rho, "a positive density in kg/m^3")
    a = _check("a", a, _LENGTH)
    omega_0 = _check(
        "omega_0", omega_0, "a finite rotation rate in rad/s", positive=False
    )
    mu = _check("mu", mu, "a positive viscosity in pascal seconds")
    return _result(rho * a**2 * np.abs(omega_0) / mu)


@dataclass(frozen=True)
class FilamentSet:
    """Length and radius of one experimental filament (Fig. 19 of the paper).

    Args:
        L (float): Filament length in m
        a (float): Filament radius in m
    """

    L: float
    a: float

    @property
    def label(self) -> str:
        """str: short description in millimetres, e.g. ``L=180 mm, a=0.44 mm``"""
        return f"L={self.L * 1e3:g} mm, a={self.a * 1e3:g} mm"


PAPER_FILAMENT_SETS = (
    FilamentSet(L=180e-3, a=0.44e-3),
    FilamentSet(L=140e-3, a=0.41e-3),
    FilamentSet(L=160e-3, a=0.35e-3),
    FilamentSet(L=170e-3, a=0.49e-3),
)
"""tuple of :class:`FilamentSet`: the filaments of Fig. 19"""

E_POLYSTYRENE = 1e9
"""float: Young's modulus of the polystyrene filaments in Pa"""

MU_SILICONE_OIL = 12.8
"""float: viscosity of the silicone oil at 20 °C in Pa s"""

RHO_SILICONE_OIL = 970.0
"""float: density of the silicone oil in kg/m³ (assumed; not given in the paper)"""

H0_RANGE = (10e-3, 20e-3)
"""tuple: smallest and largest filament separation of the rig in m (1 mm steps)"""

EPS_H_VALIDITY = 0.09
"""float: the theory agrees with the experiments for :math:`h_0/L` below this value"""

FIG20_A = 0.42e-3
"""float: filament radius in m of the experiment of Fig. 20"""

FIG20_H0 = 10e-3
"""float: filament separation in m of the experiment of Fig. 20"""

FIG20_L_RANGE = (140e-3, 180e-3)
"""tuple: range of filament lengths in m of Fig. 20 (:math:`0.056 < h_0/L < 0.071`)"""

BU_CRITICAL_EXPERIMENT = 2.15
"""float: critical Bundling number measured in the experiments (± 0.2)"""
