r"""What a state looks like: distances, winding, bending energy and the regime.

All functions take filament positions as an array of shape (N, 2, n) (units of
:math:`h_0`, grid along the last axis), as returned by
``pde.filament_positions(state)``.

Regimes of the paper (Sec. Bundling of two filaments), decided per pair of filaments
by how far the in-plane separation :math:`\boldsymbol\Delta(s) = \mathbf{r}_i -
\mathbf{r}_j` turns from base to tip (the winding angle :math:`\Phi`):

- **bent** (weakly bent): :math:`|\Phi| < 3\pi/4`; the pair bends towards each other
  but does not pass around;
- **crossing**: :math:`3\pi/4 \le |\Phi| < 3\pi`; the separation passes through
  contact once and the filaments swap sides;
- **bundled**: :math:`|\Phi| \ge 3\pi`; helical wrapping after the crossing.

The windings measured in each regime, which place these thresholds, are in the
README (section "Regimes").

The winding is used rather than a contact distance or length: a crossing held apart
by a strong repulsion at small Bu sits at 0.1 h0 (ten radii), and a bundle held wide
can stay above any fixed contact distance along most of its length. A scene's regime
is the most advanced over its pairs.

.. autosummary::
   :nosignatures:

   pair_distances
   windings
   describe_state
   min_distance
   winding_angle
   classify_regime
"""

from __future__ import annotations

import numpy as np

from .interactions import pair_indices
from .operators import clamped_free_operators

REGIMES = ("bent", "crossing", "bundled")
"""tuple: the regimes in the order of increasing Bu"""


def pair_distances(positions: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """In-plane distance d(s) of every pair (i, j), i < j (0-based)."""
    return {
        (int(i), int(j)): np.hypot(*(positions[i] - positions[j]))
        for i, j in zip(*pair_indices(len(positions)), strict=True)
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


def windings(positions: np.ndarray) -> list[float]:
    """:func:`winding_angle` (radians) of every pair i < j, in the order of
    :func:`~bundling_pde.interactions.pair_indices`."""
    return [
        winding_angle(positions, int(i), int(j))
        for i, j in zip(*pair_indices(len(positions)), strict=True)
    ]


def classify_regime(
    positions: np.ndarray,
    *,
    crossing_winding: float = 0.75 * np.pi,
    bundle_winding: float = 3 * np.pi,
) -> str:
    """Classify a state as ``"bent"``, ``"crossing"`` or ``"bundled"``.

    Args:
        positions (:class:`numpy.ndarray`): positions of shape (N, 2, n)
        crossing_winding (float): winding (radians) from which a pair has crossed
        bundle_winding (float): winding (radians) from which a pair is bundled
    """
    regime = 0
    for wind in map(abs, windings(positions)):
        if wind >= bundle_winding:
            regime = 2
        elif wind >= crossing_winding:
            regime = max(regime, 1)
    return REGIMES[regime]


def describe_state(positions: np.ndarray, bending_energy) -> dict:
    """The JSON-ready description of a state shared by every summary.

    Keys: ``tip`` ([x, y] at s = 1 per filament, units of h0), ``bending_energy``
    (per filament), ``min_distance`` (units of h0; None for one filament), ``regime`` (see
    :func:`classify_regime`), ``winding`` (turn of each pair's separation from base
    to tip, units of pi, pairs in the order of :func:`windings`), ``grid_points``.

    Args:
        positions (:class:`numpy.ndarray`): every filament, shape (N, 2, n)
        bending_energy: per filament
    """
    tips = clamped_free_operators(positions.shape[-1]).tip_value(positions)
    return {
        "tip": [[float(x), float(y)] for x, y in tips],
        "bending_energy": [float(e) for e in bending_energy],
        "min_distance": _finite_or_none(min_distance(positions)),
        "regime": classify_regime(positions),
        "winding": [w / np.pi for w in windings(positions)],
        "grid_points": int(positions.shape[-1]),
    }


def _finite_or_none(value: float) -> float | None:
    """`value`, or None where it is not finite (strict JSON has no Infinity)."""
    return float(value) if np.isfinite(value) else None
