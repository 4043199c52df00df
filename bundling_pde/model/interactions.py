r"""Pointwise interaction terms between two filaments and their derivatives.

For a pair with in-plane separation :math:`\boldsymbol\Delta = \mathbf{r}_i -
\mathbf{r}_j` (units of :math:`h_0`) and :math:`d^2 = |\boldsymbol\Delta|^2`:

.. math::
    \text{rotlet:}\quad \frac{\mathrm{Bu}_j}{d^2}\, \mathbf{e}_z \times
        \boldsymbol\Delta, \qquad
    \text{repulsion:}\quad g(d)\,\boldsymbol\Delta,\ g = k q c^q d^{-q-2},\
        c = \frac{2\epsilon_a}{\epsilon_h}, \qquad
    \text{stokeslet coefficient:}\quad
        \mathcal{L} = \frac{\ln(\epsilon_h d)}{\ln \epsilon_a}.

Separations have shape (..., 2, n): any leading axes (e.g. one per pair), then the
two in-plane components, then the grid; squared distances and coefficients have shape
(..., n) and scalars multiply pair by pair. Every derivative is with respect to
:math:`\boldsymbol\Delta` and has shape (..., 2, 2, n).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

ROTATION = np.array([[0.0, -1.0], [1.0, 0.0]])
r""":class:`numpy.ndarray`: the map :math:`\mathbf{v} \mapsto \mathbf{e}_z \times
\mathbf{v}` in the plane"""


def pair_indices(num_filaments: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (a, b), a < b, of `num_filaments` filaments as two index arrays, in
    the order a = 0, b = 1, 2, ...; a = 1, b = 2, ... (0-based)."""
    return np.triu_indices(num_filaments, k=1)


@nb.njit(cache=True)
def stokeslet_coefficient_ln(d2, ln_eps_a, ln_eps_h):  # pragma: no cover - compiled
    r"""The stokeslet coefficient :math:`\mathcal{L} = \ln(\epsilon_h d) /
    \ln\epsilon_a` from the squared distance `d2` (units of :math:`h_0`) and the
    logarithms of :math:`\epsilon_a, \epsilon_h`; scalars or arrays, also inside
    compiled kernels. This is the one place the formula is written."""
    return (ln_eps_h + 0.5 * np.log(d2)) / ln_eps_a


def stokeslet_coefficient(d2, eps_a: float, eps_h: float):
    r""":math:`\mathcal{L} = \ln(\epsilon_h d)/\ln\epsilon_a` for squared distances
    `d2` (units of :math:`h_0`); see :func:`stokeslet_coefficient_ln`."""
    d2 = np.asarray(d2, dtype=float)
    with np.errstate(divide="ignore"):
        return stokeslet_coefficient_ln(d2, math.log(eps_a), math.log(eps_h))


def stokeslet_coefficient_derivative(d2, eps_a: float):
    r""":math:`\partial\mathcal{L}/\partial (d^2) = 1 / (2 d^2 \ln\epsilon_a)`."""
    return 0.5 / (np.asarray(d2, dtype=float) * math.log(eps_a))


def bending_coefficient(d, eps_a: float, eps_h: float):
    r"""The antisymmetric bending coefficient :math:`1 - \mathcal{L}(d)` of a pair at
    distance `d` (units of :math:`h_0`; negative below one filament radius)."""
    d = np.asarray(d, dtype=float)
    return 1 - stokeslet_coefficient(d * d, eps_a, eps_h)


def cross_z(delta: np.ndarray) -> np.ndarray:
    r""":math:`\mathbf{e}_z \times \boldsymbol\Delta` for an array of shape (..., 2, n)."""
    out = np.empty_like(delta)
    out[..., 0, :] = -delta[..., 1, :]
    out[..., 1, :] = delta[..., 0, :]
    return out


def rotlet(delta: np.ndarray, d2: np.ndarray, bu=1.0) -> np.ndarray:
    r""":math:`\mathrm{Bu}\, \mathbf{e}_z \times \boldsymbol\Delta / d^2`."""
    return bu * (cross_z(delta) / d2[..., None, :])


def rotlet_derivative(delta: np.ndarray, d2: np.ndarray, bu=1.0) -> np.ndarray:
    r""":math:`\mathrm{Bu}\,[\mathsf{J}/d^2 - 2 (\mathsf{J}\boldsymbol\Delta)
    \boldsymbol\Delta^\top / d^4]`, with :math:`\mathsf{J}` the rotation by 90°."""
    jd = cross_z(delta)
    inv = 1 / d2[..., None, None, :]
    out = -2 * jd[..., :, None, :] * delta[..., None, :, :] * inv**2
    out += ROTATION[:, :, None] * inv
    return bu * out


def repulsion_factor(d2: np.ndarray, amplitude: float, q: float) -> np.ndarray:
    r""":math:`g = A\, d^{-q-2}` with :math:`A = k q c^q`."""
    return amplitude * d2 ** (-(q + 2) / 2)


def repulsion_derivative(
    delta: np.ndarray, d2: np.ndarray, amplitude: float, q: float
) -> np.ndarray:
    r"""Derivative of :math:`g \boldsymbol\Delta`: :math:`g\,[\mathsf{I} - (q+2)
    \boldsymbol\Delta\boldsymbol\Delta^\top/d^2]`."""
    g = repulsion_factor(d2, amplitude, q)[..., None, None, :]
    out = -(q + 2) * delta[..., :, None, :] * delta[..., None, :, :]
    out /= d2[..., None, None, :]
    out += np.eye(2)[:, :, None]
    return g * out


def repulsion_amplitude(eps_a: float, eps_h: float, q: float, strength: float) -> float:
    r""":math:`A = k q c^q` with :math:`c = 2\epsilon_a/\epsilon_h`."""
    return strength * q * (2 * eps_a / eps_h) ** q
