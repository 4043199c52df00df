r"""What a state looks like: distances, winding, bending energy and the regime.

All functions take filament positions as an array of shape (N, 2, n) (units of
:math:`h_0`, grid along the last axis), as returned by
``pde.filament_positions(state)``.

Regimes of the paper (Sec. Bundling of two filaments), decided per pair of filaments
from the in-plane separation :math:`\boldsymbol\Delta(s) = \mathbf{r}_i - \mathbf{r}_j`:

- **bent** (weakly bent): the pair never comes within `contact_distance`;
- **crossing**: the pair comes within `contact_distance` (touches) but the contact is
  a point: it extends over less than `bundle_length` of arclength;
- **bundled**: the pair stays within `contact_distance` over at least `bundle_length`
  of arclength (helical wrapping after the crossing).

The default `contact_distance` is ten filament radii, :math:`10\,\epsilon_a/
\epsilon_h` (0.1 h0 at the paper's values), far below the separations of weakly bent
states (above 0.7 h0 up to the crossing instability) and far above the repulsion-held
contact distance (about three radii); `bundle_length` = 0.2. A scene's regime is the
most advanced regime over its pairs. The winding angle of :math:`\boldsymbol\Delta`
between the ends is reported as well: about :math:`\pi` for a crossing, growing with
each helical turn of a bundle.

.. autosummary::
   :nosignatures:

   pair_distances
   min_distance
   winding_angle
   classify_regime
"""

from __future__ import annotations

import numpy as np

REGIMES = ("bent", "crossing", "bundled")
"""tuple: the regimes in the order of increasing Bu"""


def pair_distances(positions: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """In-plane distance d(s) of every pair (i, j), i < j (0-based)."""
    nf = positions.shape[0]
    return {
        (i, j): np.hypot(*(positions[i] - positions[j]))
        for i in range(nf)
        for j in range(i + 1, nf)
    }


def min_distance(positions: np.ndarray) -> float:
    """Smallest in-plane distance between any two filaments (inf for one filament)."""
    dists = pair_distances(positions)
    return float(min((d.min() for d in dists.values()), default=np.inf))


def winding_angle(positions: np.ndarray, i: int = 0, j: int = 1) -> float:
    r"""Angle (radians) by which :math:`\mathbf{r}_i - \mathbf{r}_j` turns from s = 0
    to s = 1."""
    delta = positions[i] - positions[j]
    angle = np.unwrap(np.arctan2(delta[1], delta[0]))
    return float(angle[-1] - angle[0])


def classify_regime(
    positions: np.ndarray,
    *,
    filament_radius: float = 0.01,
    contact_distance: float | None = None,
    bundle_length: float = 0.2,
) -> str:
    """Classify a state as ``"bent"``, ``"crossing"`` or ``"bundled"``.

    Args:
        positions (:class:`numpy.ndarray`): positions of shape (N, 2, n)
        filament_radius (float): :math:`\\epsilon_a/\\epsilon_h`, units of h0
        contact_distance (float): separation counted as contact (default: ten radii)
        bundle_length (float): arclength in contact that makes a bundle
    """
    if contact_distance is None:
        contact_distance = 10 * filament_radius
    regime = 0
    for d in pair_distances(positions).values():
        in_contact = d < contact_distance
        if not in_contact.any():
            continue
        length = in_contact.mean()  # arclength fraction of [0, 1]
        regime = max(regime, 2 if length >= bundle_length else 1)
    return REGIMES[regime]
