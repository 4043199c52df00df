"""bundling_pde: elasto-hydrodynamic bundling of rotating elastic filaments on py-pde.

The model is the long-wavelength equation of Man, Page, Poole & Lauga for N straight
elastic filaments, clamped and rotated at s = 0 and free at s = 1, coupled by rotlet and
stokeslet hydrodynamic interactions and governed by the Bundling number Bu.

The public API is the list :data:`__all__` below, each name imported from the module
that defines it; everything else is imported from its own module
(``from bundling_pde.analysis.stability import ...``). Importing the package registers
the solvers ``"rosenbrock"`` and ``"cvode"`` with py-pde.
"""

from __future__ import annotations

from . import _startup  # noqa: F401  (the command's signals, before the imports below)
from .io.trackers import BendingEnergyTracker, DistanceTracker, SteadyStateTracker
from .model.base import FilamentPDE
from .model.factory import make_pde
from .model.full import BundlingPDE
from .model.ring import RingPDE
from .model.scene import Repulsion, Scene
from .numerics import cvode as _cvode  # noqa: F401  (registers solver="cvode")
from .numerics import rosenbrock as _rosenbrock  # noqa: F401  (registers "rosenbrock")
from .numerics.newton import newton_steady_state
from .solve.scene import solve_scene, steady_state

__all__ = [
    "BendingEnergyTracker",
    "BundlingPDE",
    "DistanceTracker",
    "FilamentPDE",
    "Repulsion",
    "RingPDE",
    "Scene",
    "SteadyStateTracker",
    "make_pde",
    "newton_steady_state",
    "solve_scene",
    "steady_state",
]
