r"""Guard rails: stop a run whose state has left the model's range of validity.

The hydrodynamic bending coefficient of a pair at distance :math:`d` (units of
:math:`h_0`) enters the pair's bending operator as :math:`1 \pm \ln(\epsilon_h
d)/\ln\epsilon_a`; the antisymmetric mode

.. math::
    1 - \frac{\ln(\epsilon_h d)}{\ln \epsilon_a}

changes sign when :math:`\epsilon_h d < \epsilon_a`, i.e. when two filaments come
closer than one filament radius :math:`\epsilon_a/\epsilon_h`. There the equation is
backward-parabolic (ill-posed): the run is stopped, not regularised. Three checks run
after every accepted step (py-pde's post-step hook, also called by our
:class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver`):

* finiteness: a NaN or Inf anywhere in the state (:class:`NonFiniteStateError`);
* contact: a pair closer than one radius at some arclength (:class:`ContactError`),
  in practice where the coefficient falls below :data:`MIN_COEFFICIENT` (1.007
  radii), since the dynamics stall just above one radius;
* passing through: between two consecutive accepted states the separation
  :math:`\Delta(s) = \mathbf{r}_i(s) - \mathbf{r}_j(s)` reversed at some
  :math:`s` (:math:`\Delta_\text{old} \cdot \Delta_\text{new} < 0`, the filaments
  swapped sides) and the straight path between the two passes closer than one radius
  to zero, although both end states are farther apart (:class:`CrossingError`). A
  separation that merely turns by less than 90 degrees per step is never flagged;
  contact is then caught at the end of a step.

Each error names the filament pair (1-based), the arclength :math:`s` of the
offending grid point (cell centres :math:`s = (i + 1/2)/n`) and the time. They are
:class:`RuntimeError` subclasses, so the command line prints them as one line and
exits with status 1.

.. autosummary::
   :nosignatures:

   IllPosedError
   ContactError
   CrossingError
   NonFiniteStateError
   check_positions
   describe_positions
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .interactions import bending_coefficient, pair_indices
from .operators import cell_centres


class IllPosedError(RuntimeError):
    """The state left the range where the model is well-posed."""


class ContactError(IllPosedError):
    """Two filaments closer than one radius: the bending coefficient is negative."""


class CrossingError(IllPosedError):
    """Two filaments passed through each other between two accepted states."""


class NonFiniteStateError(IllPosedError):
    """The state holds NaN or Inf."""


MIN_COEFFICIENT = 1e-3
r"""float: smallest bending coefficient :math:`1 - \ln(\epsilon_h d)/\ln\epsilon_a`
accepted. At zero the equation degenerates before it turns ill-posed (the dynamics
stall just above one radius, with ever smaller steps; docs/stress.md); stopping at
this value turns that stall into an error."""


def contact_distance(eps_a: float, eps_h: float) -> float:
    r"""Distance below which two filaments touch: where the bending coefficient falls
    to :data:`MIN_COEFFICIENT`, :math:`d = (\epsilon_a/\epsilon_h)\,
    \epsilon_a^{-c_\min}`."""
    return eps_a / eps_h * eps_a ** (-MIN_COEFFICIENT)


def arclength(index: int, n: int) -> float:
    """Arclength of grid point `index` on the cell-centred grid of `n` points."""
    return float(cell_centres(n)[index])


def separations(positions: np.ndarray) -> np.ndarray:
    r"""Separations :math:`\mathbf{r}_i - \mathbf{r}_j` of all pairs i < j.

    Args:
        positions (:class:`~numpy.ndarray`): shape (N, 2, n)

    Returns:
        :class:`~numpy.ndarray`: shape (P, 2, n), pairs in the order (1,2), (1,3), ...
    """
    idx_a, idx_b = _pair_indices(len(positions))
    return positions[idx_a] - positions[idx_b]


@lru_cache(maxsize=64)
def _pair_indices(num: int) -> tuple[np.ndarray, np.ndarray]:
    return pair_indices(num)


def _pair(num: int, index: int) -> tuple[int, int]:
    idx_a, idx_b = _pair_indices(num)
    return int(idx_a[index]) + 1, int(idx_b[index]) + 1


def _segment_min_distance(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Closest approach to 0 of the straight segment from `old` to `new`, (P, 2, n)."""
    step = new - old
    length2 = (step**2).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.where(length2 > 0, -(old * step).sum(axis=1) / length2, 0.0)
    lam = np.clip(lam, 0.0, 1.0)
    closest = old + lam[:, None, :] * step
    return np.sqrt((closest**2).sum(axis=1))


def check_positions(
    positions: np.ndarray,
    t: float,
    eps_a: float,
    eps_h: float,
    *,
    previous: np.ndarray | None = None,
    labels: list[str] | None = None,
    data: np.ndarray | None = None,
) -> np.ndarray:
    """Raise if the positions are not finite, touch, or passed through each other.

    Args:
        positions (:class:`~numpy.ndarray`): all filaments, shape (N, 2, n)
        t (float): the time of the state
        eps_a (float): filament radius over length
        eps_h (float): base spacing over length
        previous (:class:`~numpy.ndarray`, optional): separations of the last checked
            state (the return value of the previous call), for the crossing check
        labels (list of str, optional): field labels of `data`, for the message
        data (:class:`~numpy.ndarray`, optional): the raw state (rows = fields)
            searched for non-finite entries; default `positions`

    Returns:
        :class:`~numpy.ndarray`: the separations (P, 2, n), to pass as `previous`
    """
    raw = np.asarray(positions if data is None else data)
    if not np.all(np.isfinite(raw)):
        raise NonFiniteStateError(_non_finite_message(raw, t, labels))
    num, _, n = positions.shape
    sep = separations(positions)
    if len(sep) == 0:
        return sep
    radius = eps_a / eps_h
    dist2 = sep[:, 0] ** 2 + sep[:, 1] ** 2
    if dist2.min() < contact_distance(eps_a, eps_h) ** 2:
        pair, i = np.unravel_index(np.argmin(dist2), dist2.shape)
        d = float(np.sqrt(dist2[pair, i]))
        coeff = bending_coefficient(d, eps_a, eps_h)
        a, b = _pair(num, pair)
        raise ContactError(
            f"filaments {a} and {b} touch at s = {arclength(i, n):.4g}, t = {t:.6g}: "
            f"d = {d:.4g} = {d / radius:.4g} filament radii (eps_a/eps_h = "
            f"{radius:g}), so the bending coefficient 1 - ln(eps_h d)/ln(eps_a) = "
            f"{coeff:.2g} (< {MIN_COEFFICIENT:g}) and the problem is ill-posed (use a "
            "stronger repulsion or a smaller Bu)"
        )
    if previous is not None and previous.shape == sep.shape:
        flipped = previous[:, 0] * sep[:, 0] + previous[:, 1] * sep[:, 1] < 0
        if np.any(flipped):
            closest = np.where(flipped, _segment_min_distance(previous, sep), np.inf)
            pair, i = np.unravel_index(np.argmin(closest), closest.shape)
            if closest[pair, i] < radius:
                a, b = _pair(num, pair)
                raise CrossingError(
                    f"filaments {a} and {b} passed through each other at s = "
                    f"{arclength(i, n):.4g} before t = {t:.6g}: their separation "
                    f"reversed between two accepted steps, passing {closest[pair, i]:.3g}"
                    f" from zero (< one radius {radius:g}); the step is too large or "
                    "the repulsion too weak"
                )
    return sep


def _non_finite_message(raw: np.ndarray, t: float, labels: list[str] | None) -> str:
    rows = raw.reshape(-1, raw.shape[-1])
    bad = ~np.isfinite(rows)
    row, i = (int(v[0]) for v in np.nonzero(bad))
    name = labels[row] if labels is not None and row < len(labels) else f"row {row}"
    return (
        f"the state is not finite at t = {t:.6g}: {int(bad.sum())} NaN/Inf entries, "
        f"first in {name} at s = {arclength(i, rows.shape[-1]):.4g} (the step was "
        "too large for the stiffness, or two filaments collided)"
    )


def describe_positions(
    positions: np.ndarray,
    t: float,
    eps_a: float,
    eps_h: float,
    *,
    labels: list[str] | None = None,
    data: np.ndarray | None = None,
) -> str:
    """One line on the state: non-finite entries and the closest pair, with where.

    Args:
        positions (:class:`~numpy.ndarray`): all filaments, shape (N, 2, n)
        t (float): the time
        eps_a (float): filament radius over length
        eps_h (float): base spacing over length
        labels (list of str, optional): field labels of `data`
        data (:class:`~numpy.ndarray`, optional): the raw state (default `positions`)
    """
    raw = np.asarray(positions if data is None else data)
    parts = []
    if not np.all(np.isfinite(raw)):
        parts.append(_non_finite_message(raw, t, labels))
    num, _, n = positions.shape
    if num > 1:
        dist = np.sqrt((separations(positions) ** 2).sum(axis=1))
        if np.any(np.isfinite(dist)):
            dist = np.where(np.isfinite(dist), dist, np.inf)
            pair, i = np.unravel_index(np.argmin(dist), dist.shape)
            a, b = _pair(num, pair)
            radius = eps_a / eps_h
            d = float(dist[pair, i])
            parts.append(
                f"closest pair: filaments {a} and {b}, d = {d:.3g} ({d / radius:.3g} "
                f"radii) at s = {arclength(i, n):.4g}, t = {t:.6g}"
            )
    return "; ".join(parts)
