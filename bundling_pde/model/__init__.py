"""The model: scenes, the clamped-free operators, the interaction formulas (once each), the guard rails, the filament-PDE interface and its PDEs, and the factory that picks the PDE a scene needs."""

from .base import FilamentPDE, bending_energy, make_grid, straight_state
from .factory import DEFAULT_GRID_POINTS, make_pde
from .full import BundlingPDE
from .ring import RingPDE
from .scene import Repulsion, Scene

__all__ = [
    "DEFAULT_GRID_POINTS",
    "BundlingPDE",
    "FilamentPDE",
    "Repulsion",
    "RingPDE",
    "Scene",
    "bending_energy",
    "make_grid",
    "make_pde",
    "straight_state",
]
