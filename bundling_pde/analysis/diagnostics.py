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
   scene_validity
   validity
   continuous_min_distance

Validity of the model (:func:`validity`): the long-wavelength equations assume small
slopes, :math:`z \approx s` (paper, Sec. Model), i.e. the physical slope
:math:`\epsilon_h |\partial_s \mathbf{r}|` (r in h0, s in L) small against one, and
filaments that do not overlap (centre distance at least two radii). A slope of 0.3
(:data:`SLOPE_LIMIT`) stretches the arclength by :math:`\sqrt{1 + 0.3^2} - 1 = 4.4\%`
against z; beyond it a state is reported "outside small-slope assumption". The
paper drops the twist-bend term, whose size against bending is :math:`\tau =
|\mathrm{Bu}|\, \epsilon_h^2 \ln(1/\epsilon_a)` (:mod:`bundling_pde.model.terms`);
a state computed without it where :math:`\tau` exceeds :data:`TWIST_LIMIT` is
reported "twist-bend coupling neglected but not small" (``docs/twist.md``).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.interactions import pair_indices
from ..model.operators import cell_centres, clamped_free_operators
from ..numerics.validate import positive

REGIMES = ("bent", "crossing", "bundled")
"""tuple: the regimes in the order of increasing Bu"""
SLOPE_LIMIT = 0.3
r"""float: largest physical slope :math:`\epsilon_h |\partial_s \mathbf{r}|` within the
small-slope assumption"""
TWIST_LIMIT = 0.3
r"""float: largest :math:`\tau` of the twist-bend term at which neglecting it is
counted as small (``docs/twist.md`` measures what it changes)"""
CONTACT_RADII = 2.0
"""float: centre distance (in filament radii) below which two filaments overlap"""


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
    :func:`~bundling_pde.model.interactions.pair_indices`."""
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


def validity(
    positions: np.ndarray,
    eps_a: float,
    eps_h: float,
    *,
    slope_limit: float = SLOPE_LIMIT,
    bundling_number=None,
    twist: bool = False,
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
        bundling_number (float or array, optional): the Bundling numbers the state
            was computed at; gives ``tau`` (None without them)
        twist (bool): whether the state was computed with the twist-bend term

    Returns:
        dict: ``max_slope``, ``min_distance_radii`` (None for one filament),
        ``slope_limit``, ``tau`` (largest :math:`|\tau_i|`), ``twist``, ``within``
        (bool) and ``verdict``, ``"within assumptions"`` or the problems among
        ``"outside small-slope assumption"``, ``"filaments overlap"`` and ``"twist-bend
        coupling neglected but not small"`` joined by ``"; "``.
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
    positive("slope_limit", slope_limit)
    n = positions.shape[-1]
    deriv = np.gradient(positions, 1 / n, axis=-1, edge_order=2)
    slope = float(eps_h * np.hypot(deriv[:, 0], deriv[:, 1]).max())
    radii = min_distance(positions) * eps_h / eps_a
    problems = []
    if slope > slope_limit:
        problems.append("outside small-slope assumption")
    if radii < CONTACT_RADII:
        problems.append("filaments overlap")
    tau = None
    if bundling_number is not None:
        bu = float(np.abs(np.asarray(bundling_number, dtype=float)).max())
        tau = bu * eps_h**2 * float(np.log(1.0 / eps_a))
        if tau > TWIST_LIMIT and not twist:
            problems.append("twist-bend coupling neglected but not small")
    return {
        "max_slope": slope,
        "min_distance_radii": _finite_or_none(radii),
        "slope_limit": float(slope_limit),
        "tau": tau,
        "twist": bool(twist),
        "within": not problems,
        "verdict": "; ".join(problems) or "within assumptions",
    }


def scene_validity(positions: np.ndarray, scene, *, bundling_number=None) -> dict:
    """:func:`validity` of `positions` with the parameters of `scene` (its
    ``eps_a``, ``eps_h``, ``twist`` and, unless given, its ``bundling_number``)."""
    if bundling_number is None:
        bundling_number = scene.bundling_number
    return validity(
        positions,
        scene.eps_a,
        scene.eps_h,
        bundling_number=bundling_number,
        twist=scene.twist,
    )


def continuous_min_distance(
    positions: np.ndarray, bases: np.ndarray | None = None
) -> float | None:
    r"""Smallest distance between two filaments over the whole arclength [0, 1].

    The squared distance :math:`|\boldsymbol\Delta(s)|^2` is sampled at the base,
    the grid points and the tip (:math:`s = 1`), and the smallest sample refined by
    the parabola through it and its neighbours. `None` for one filament.

    Args:
        positions (:class:`numpy.ndarray`): every filament, (N, 2, n)
        bases (:class:`numpy.ndarray` or None): the clamped values (N, 2); default:
            extrapolated from the first two points with zero slope at s = 0
    """
    n = positions.shape[-1]
    if positions.shape[0] < 2:
        return None
    ops = clamped_free_operators(n)
    s = np.r_[0.0, cell_centres(n), 1.0]
    best = math.inf
    for (i, j), _ in pair_distances(positions).items():
        delta = positions[i] - positions[j]
        base = _base_value(delta) if bases is None else bases[i] - bases[j]
        d2 = np.r_[base @ base, (delta**2).sum(axis=0), _sq(ops.tip_value(delta))]
        k = int(np.argmin(d2))
        value = d2[k]
        if 0 < k < len(d2) - 1:
            value = min(value, _parabola_min(s[k - 1 : k + 2], d2[k - 1 : k + 2]))
        best = min(best, value)
    return float(math.sqrt(max(best, 0.0)))


def _sq(v: np.ndarray) -> float:
    return float(v @ v)


def _base_value(rows: np.ndarray) -> np.ndarray:
    """Value at s = 0 of the rows (grid along the last axis) of a clamped state:
    the even quadratic through the first two points (zero slope at s = 0)."""
    return (9 * rows[..., 0] - rows[..., 1]) / 8


def _parabola_min(s: np.ndarray, y: np.ndarray) -> float:
    """Minimum over [s0, s2] of the parabola through three points."""
    coef = np.polyfit(s, y, 2)
    if coef[0] <= 0:
        return float(y.min())
    vertex = -coef[1] / (2 * coef[0])
    if not s[0] <= vertex <= s[2]:
        return float(y.min())
    return float(np.polyval(coef, vertex))
