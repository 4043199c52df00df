"""The JSON summary of a solved state.

Solving lives in :mod:`bundling_pde.solve`; this module describes its result.

.. autosummary::
   :nosignatures:

   summarize
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.diagnostics import describe_state, scene_validity


def summarize(eq, state) -> dict[str, Any]:
    """JSON-ready summary of a state: the keys of
    :func:`~bundling_pde.analysis.diagnostics.describe_state`, ``residual`` (max |dr/dt|),
    ``validity`` (:func:`~bundling_pde.analysis.diagnostics.validity`) and
    ``hydrodynamics_model``. The model error (local against nonlocal) is part of the
    error estimate (``error=True``, :mod:`~bundling_pde.analysis.errors`).
    """
    pos = eq.filament_positions(state)
    out = describe_state(pos, eq.bending_energy(state))
    out["residual"] = float(np.abs(eq.evolution_rate(state, 0).data).max())
    scene = eq.scene
    bu = eq.bundling_numbers(np.inf)  # the last Bu of a protocol: a run's final state
    out["validity"] = scene_validity(pos, scene, bundling_number=bu)
    out["hydrodynamics_model"] = eq.scene.hydrodynamics_model
    if hasattr(eq, "inextensibility_error"):  # the exact model: max |chord/h - 1|
        out["inextensibility_error"] = eq.inextensibility_error(state.data)
    return out
