r"""py-pde trackers for bundling runs: bending energy, distance and steady state.

Each tracker takes the PDE (a :class:`~bundling_pde.model.BundlingPDE` or
:class:`~bundling_pde.ring.RingPDE`) so it can read the positions of every
filament, also when a symmetric scene is solved as one filament. Intervals are in
simulation time by default, so runs are reproducible.

.. autosummary::
   :nosignatures:

   BendingEnergyTracker
   DistanceTracker
   SteadyStateTracker
"""

from __future__ import annotations

import numpy as np
from pde.trackers.base import FinishedSimulation, TrackerBase

from .diagnostics import min_distance
from .operators import residual_target


class BendingEnergyTracker(TrackerBase):
    r"""Record the bending energy :math:`\bar E_b = \int_0^1 (x_{ss}^2 + y_{ss}^2)ds`
    of every filament.

    Attributes:
        times (list of float): the recorded times
        energies (list of :class:`numpy.ndarray`): the energy of each filament
    """

    name = "bending_energy"

    def __init__(self, eq, interrupts=0.1):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to record (py-pde interrupt data; a number is a
                simulation-time interval)
        """
        super().__init__(interrupts=interrupts)
        self.eq = eq
        self.times: list[float] = []
        self.energies: list[np.ndarray] = []

    def handle(self, field, t: float) -> None:
        """Record the energies of the state `field` at time `t`."""
        self.times.append(float(t))
        self.energies.append(np.asarray(self.eq.bending_energy(field)))

    @property
    def data(self) -> np.ndarray:
        """:class:`numpy.ndarray`: energies, shape (times, filaments)"""
        return np.array(self.energies)


class DistanceTracker(TrackerBase):
    """Record the minimum in-plane distance between any two filaments (units of h0).

    Attributes:
        times (list of float): the recorded times
        distances (list of float): the minimum distance at each time
    """

    name = "min_distance"

    def __init__(self, eq, interrupts=0.1):
        """
        Args:
            eq: the PDE being solved
            interrupts: when to record (a number is a simulation-time interval)
        """
        super().__init__(interrupts=interrupts)
        self.eq = eq
        self.times: list[float] = []
        self.distances: list[float] = []

    def handle(self, field, t: float) -> None:
        """Record the minimum distance of the state `field` at time `t`."""
        self.times.append(float(t))
        self.distances.append(min_distance(self.eq.filament_positions(field)))

    @property
    def minimum(self) -> float:
        """float: the smallest distance over the run"""
        return float(min(self.distances, default=np.inf))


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
        if not tol > 0:
            raise ValueError(f"tol must be positive, got {tol}")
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
