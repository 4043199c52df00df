r"""py-pde trackers for bundling runs: bending energy, distance, winding, steady state.

Each tracker takes the PDE (a :class:`~bundling_pde.model.full.BundlingPDE` or
:class:`~bundling_pde.model.ring.RingPDE`) so it can read the positions of every
filament, also when a symmetric scene is solved as one filament. Intervals are in
simulation time by default, so runs are reproducible.

.. autosummary::
   :nosignatures:

   BendingEnergyTracker
   DistanceTracker
   WindingTracker
   SteadyStateTracker
"""

from __future__ import annotations

import numpy as np
from pde.trackers import DataTracker
from pde.trackers.base import FinishedSimulation, TrackerBase

from ..analysis.diagnostics import min_distance, winding_angle
from ..model.interactions import pair_indices
from ..numerics.newton import residual_target
from ..numerics.validate import positive


class BendingEnergyTracker(DataTracker):
    r"""Record the bending energy :math:`\bar E_b = \int_0^1 (x_{ss}^2 + y_{ss}^2)ds`
    of every filament.

    A py-pde :class:`~pde.trackers.DataTracker`: ``times``, ``data`` (one array of
    the N energies per time), ``dataframe`` and ``filename=`` work as there.
    """

    name = "bending_energy"

    def __init__(self, eq, interrupts=0.1, *, filename: str | None = None):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to record (py-pde interrupt data; a number is a
                simulation-time interval)
            filename (str, optional): write the data there at the end (see
                :class:`~pde.trackers.DataTracker`)
        """
        self.eq = eq
        super().__init__(self._measure, interrupts=interrupts, filename=filename)

    def _measure(self, field) -> np.ndarray:
        return np.asarray(self.eq.bending_energy(field))

    @property
    def energies(self) -> np.ndarray:
        """:class:`numpy.ndarray`: energies, shape (times, filaments)"""
        return np.array(self.data)


class DistanceTracker(DataTracker):
    """Record the minimum in-plane distance between any two filaments (units of h0).

    A py-pde :class:`~pde.trackers.DataTracker` (``times``, ``data``, ``dataframe``).
    """

    name = "min_distance"

    def __init__(self, eq, interrupts=0.1, *, filename: str | None = None):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to record (a number is a simulation-time interval)
            filename (str, optional): write the data there at the end
        """
        self.eq = eq
        super().__init__(self._measure, interrupts=interrupts, filename=filename)

    def _measure(self, field) -> float:
        return min_distance(self.eq.filament_positions(field))

    @property
    def distances(self) -> list[float]:
        """list of float: the minimum distance at each recorded time"""
        return self.data

    @property
    def minimum(self) -> float:
        """float: the smallest distance over the run"""
        return float(min(self.data, default=np.inf))


class WindingTracker(DataTracker):
    r"""Record the winding angle (units of :math:`\pi`, absolute value) of chosen
    pairs of filaments, and when each first crosses a level.

    A py-pde :class:`~pde.trackers.DataTracker`: ``data`` holds one array of the
    pairs' windings per time.
    """

    name = "winding"

    def __init__(
        self,
        eq,
        interrupts=0.005,
        *,
        pairs=None,
        filename: str | None = None,
    ):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to record (a number is a simulation-time interval)
            pairs (list of (int, int), optional): the pairs (0-based); default
                every pair i < j
            filename (str, optional): write the data there at the end
        """
        self.eq = eq
        self.pairs = [tuple(map(int, p)) for p in pairs] if pairs is not None else None
        super().__init__(self._measure, interrupts=interrupts, filename=filename)

    def _measure(self, field) -> np.ndarray:
        pos = self.eq.filament_positions(field)
        pairs = self.pairs
        if pairs is None:
            pairs = list(zip(*pair_indices(len(pos)), strict=True))
        return np.array([abs(winding_angle(pos, i, j)) / np.pi for i, j in pairs])

    @property
    def windings(self) -> np.ndarray:
        """:class:`numpy.ndarray`: windings / pi, shape (times, pairs)"""
        return np.array(self.data)

    def first_time(self, level: float, pair: int = 0) -> float | None:
        """First recorded time at which pair number `pair` (index into `pairs`)
        reaches `level` (units of pi), or None."""
        w = self.windings
        if not len(w):
            return None
        hit = np.nonzero(w[:, pair] >= level)[0]
        return float(self.times[hit[0]]) if len(hit) else None


class SteadyStateTracker(TrackerBase):
    r"""End the run once :math:`\max |\partial_t \mathbf{r}| <` `tol`.

    The residual is the PDE's own right-hand side (numpy path), evaluated every
    `interrupts` units of simulation time. A tolerance must sit above the round-off
    floor of the fourth difference, about :math:`16\,\epsilon_{\rm mach}|\mathbf{r}|
    /h^4` (3e-7 at n = 128, 5e-6 at n = 256); smaller values are raised to four times
    that floor.

    Attributes:
        residual (float): the last residual evaluated
        reached (bool): whether the steady state was detected
    """

    name = "bundling_steady_state"

    def __init__(self, eq, interrupts=0.5, *, tol: float = 1e-5):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to check (a number is a simulation-time interval)
            tol (float): residual below which the state counts as steady
        """
        super().__init__(interrupts=interrupts)
        tol = positive("tol", tol)
        self.eq = eq
        self.tol = tol
        self.residual = np.inf
        self.reached = False

    def initialize(self, field, info=None) -> float:
        """Raise `tol` above the round-off floor of this grid."""
        scale = float(np.abs(field.data).max())
        self.tol = residual_target(self.tol, field.grid.shape[0], scale)
        return super().initialize(field, info)

    def handle(self, field, t: float) -> None:
        """Check the residual of `field`; raise FinishedSimulation when steady."""
        self.residual = float(np.abs(self.eq.evolution_rate(field, t).data).max())
        if self.residual < self.tol:
            self.reached = True
            raise FinishedSimulation(
                f"Reached steady state (residual {self.residual:.2e})"
            )
