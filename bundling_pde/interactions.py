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

import numpy as np

ROTATION = np.array([[0.0, -1.0], [1.0, 0.0]])
r""":class:`numpy.ndarray`: the map :math:`\mathbf{v} \mapsto \mathbf{e}_z \times
\mathbf{v}` in the plane"""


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
