r"""Pair bookkeeping and the numpy forms of the pair coefficients.

The terms themselves (rotlet, stokeslet coupling, repulsion, each with its Jacobian)
are written once, in :mod:`bundling_pde.model.terms`; this module holds what the
guards, diagnostics and asymptotics need on plain arrays, each calling those
functions:

.. math::
    \mathcal{L}(d) = \frac{\ln(\epsilon_h d)}{\ln \epsilon_a}, \qquad
    1 - \mathcal{L}(d) \ \text{(the antisymmetric bending coefficient)}, \qquad
    A = k q c^q,\ c = \frac{2\epsilon_a}{\epsilon_h}
    \ \text{(the repulsion amplitude)}.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .terms import stokeslet_coefficient_ln


@functools.cache
def pair_indices(num_filaments: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (a, b), a < b, of `num_filaments` filaments as two index arrays, in
    the order a = 0, b = 1, 2, ...; a = 1, b = 2, ... (0-based; read-only, cached:
    the trackers ask at every tracker time)."""
    pairs = np.triu_indices(num_filaments, k=1)
    for index in pairs:
        index.flags.writeable = False
    return pairs


def stokeslet_coefficient(d2, eps_a: float, eps_h: float):
    r""":math:`\mathcal{L} = \ln(\epsilon_h d)/\ln\epsilon_a` for squared distances
    `d2` (units of :math:`h_0`); see
    :func:`~bundling_pde.model.terms.stokeslet_coefficient_ln`."""
    d2 = np.asarray(d2, dtype=float)
    with np.errstate(divide="ignore"):
        return stokeslet_coefficient_ln(d2, math.log(eps_a), math.log(eps_h))


def bending_coefficient(d, eps_a: float, eps_h: float):
    r"""The antisymmetric bending coefficient :math:`1 - \mathcal{L}(d)` of a pair at
    distance `d` (units of :math:`h_0`; negative below one filament radius)."""
    d = np.asarray(d, dtype=float)
    return 1 - stokeslet_coefficient(d * d, eps_a, eps_h)


def repulsion_amplitude(eps_a: float, eps_h: float, q: float, strength: float) -> float:
    r""":math:`A = k q c^q` with :math:`c = 2\epsilon_a/\epsilon_h`."""
    return strength * q * (2 * eps_a / eps_h) ** q
