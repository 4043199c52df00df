"""bundling_pde: elasto-hydrodynamic bundling of rotating elastic filaments on py-pde.

The model is the long-wavelength equation of Man, Page, Poole & Lauga for N straight
elastic filaments, clamped and rotated at s = 0 and free at s = 1, coupled by rotlet and
stokeslet hydrodynamic interactions and governed by the Bundling number Bu.
"""

from __future__ import annotations
