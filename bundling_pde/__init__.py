"""bundling_pde: elasto-hydrodynamic bundling of rotating elastic filaments on py-pde.

The model is the long-wavelength equation of Man, Page, Poole & Lauga for N straight
elastic filaments, clamped and rotated at s = 0 and free at s = 1, coupled by rotlet and
stokeslet hydrodynamic interactions and governed by the Bundling number Bu.
"""

from __future__ import annotations

from . import cvode as _cvode  # noqa: F401  (registers solver="cvode")
from . import solver as _solver  # noqa: F401  (registers solver="rosenbrock")
from .model import BundlingPDE
from .reduced import RingPDE
from .run import make_pde, solve_scene, steady_state
from .scene import Repulsion, Scene
from .steady import newton_steady_state
from .trackers import BendingEnergyTracker, DistanceTracker, SteadyStateTracker

__all__ = [
    "BendingEnergyTracker",
    "BundlingPDE",
    "DistanceTracker",
    "Repulsion",
    "RingPDE",
    "Scene",
    "SteadyStateTracker",
    "make_pde",
    "newton_steady_state",
    "solve_scene",
    "steady_state",
]
