r"""What a state looks like: distances, winding, bending energy and the regime.

All functions take filament positions as an array of shape (N, 2, n) (units of
:math:`h_0`, grid along the last axis), as returned by
``pde.filament_positions(state)``.

Regimes of the paper (Sec. Bundling of two filaments), decided per pair of filaments
by how far the in-plane separation :math:`\boldsymbol\Delta(s) = \mathbf{r}_i -
\mathbf{r}_j` turns from base to tip (the winding angle :math:`\Phi`):

- **bent** (weakly bent): :math:`|\Phi| < 3\pi/4`; the pair bends towards each other
  but does not pass around (measured: :math:`0.32\pi` at Bu = 2, the end of the
  weakly bent branch);
- **crossing**: :math:`3\pi/4 \le |\Phi| < 3\pi`; the separation passes through
  contact once and the filaments swap sides (measured: 1.16 to 1.35 :math:`\pi`);
- **bundled**: :math:`|\Phi| \ge 3\pi`; helical wrapping after the crossing
  (measured: 4.5 to 27 :math:`\pi`, depending on the repulsion).

The winding is used rather than a contact distance or length: a crossing held apart
by a strong repulsion at small Bu sits at 0.1 h0 (ten radii), and a bundle held wide
can stay above any fixed contact distance along most of its length. A scene's regime
is the most advanced over its pairs.

.. autosummary::
   :nosignatures:

   pair_distances
   min_distance
   winding_angle
   classify_regime
   validity

Validity of the model (:func:`validity`): the long-wavelength equations assume small
slopes, :math:`z \approx s` (paper, Sec. Model), i.e. the physical slope
:math:`\epsilon_h |\partial_s \mathbf{r}|` (r in h0, s in L) small against one, and
filaments that do not overlap (centre distance at least two radii). A slope of 0.3
(:data:`SLOPE_LIMIT`) stretches the arclength by :math:`\sqrt{1 + 0.3^2} - 1 = 4.4\%`
against z; beyond it a state is reported "outside small-slope assumption".
"""

from __future__ import annotations

import numpy as np

REGIMES = ("bent", "crossing", "bundled")
"""tuple: the regimes in the order of increasing Bu"""
SLOPE_LIMIT = 0.3
r"""float: largest physical slope :math:`\epsilon_h |\partial_s \mathbf{r}|` within the
small-slope assumption"""
CONTACT_RADII = 2.0
"""float: centre distance (in filament radii) below which two filaments overlap"""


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
    nf = positions.shape[0]
    for i in range(nf):
        for j in range(i + 1, nf):
            wind = abs(winding_angle(positions, i, j))
            if wind >= bundle_winding:
                regime = 2
            elif wind >= crossing_winding:
                regime = max(regime, 1)
    return REGIMES[regime]


def validity(
    positions: np.ndarray,
    eps_a: float,
    eps_h: float,
    *,
    slope_limit: float = SLOPE_LIMIT,
) -> dict:
    r"""Whether a state lies within the model's own assumptions.

    The largest physical slope and the closest approach in filament radii,

    .. math::
        \sigma = \epsilon_h \max_{j, s} |\partial_s \mathbf{r}_j|, \qquad
        d_\mathrm{min} / a = \frac{\epsilon_h}{\epsilon_a}
            \min_{i < j, s} |\mathbf{r}_i - \mathbf{r}_j|,

    with :math:`\partial_s` by second-order differences on the cell-centred grid.

    Args:
        positions (:class:`numpy.ndarray`): positions of shape (N, 2, n), units of h0
        eps_a (float): :math:`a/L`
        eps_h (float): :math:`h_0/L`
        slope_limit (float): largest slope counted as small (default
            :data:`SLOPE_LIMIT`)

    Returns:
        dict: ``max_slope``, ``min_distance_radii`` (inf for one filament),
        ``slope_limit``, ``within`` (bool) and ``verdict``, one of ``"within
        assumptions"``, ``"outside small-slope assumption"``, ``"filaments overlap"``
        or both of the last joined by ``"; "``.
    """
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 3 or positions.shape[1] != 2 or positions.shape[2] < 3:
        raise ValueError(
            f"positions must have shape (N, 2, n) with n >= 3, got {positions.shape}"
        )
    if not (0 < eps_a < eps_h < 1):
        raise ValueError(
            f"need 0 < eps_a < eps_h < 1, got eps_a={eps_a}, eps_h={eps_h}"
        )
    if not (np.isfinite(slope_limit) and slope_limit > 0):
        raise ValueError(f"slope_limit must be a positive number, got {slope_limit}")
    n = positions.shape[-1]
    deriv = np.gradient(positions, 1 / n, axis=-1, edge_order=2)
    slope = float(eps_h * np.hypot(deriv[:, 0], deriv[:, 1]).max())
    radii = min_distance(positions) * eps_h / eps_a
    problems = []
    if slope > slope_limit:
        problems.append("outside small-slope assumption")
    if radii < CONTACT_RADII:
        problems.append("filaments overlap")
    return {
        "max_slope": slope,
        "min_distance_radii": float(radii),
        "slope_limit": float(slope_limit),
        "within": not problems,
        "verdict": "; ".join(problems) or "within assumptions",
    }
