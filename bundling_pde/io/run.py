"""The JSON summary of a solved state, and the local model's error estimate.

Solving lives in :mod:`bundling_pde.solve`; this module describes its result.

.. autosummary::
   :nosignatures:

   summarize
   local_model_error
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..analysis.diagnostics import describe_state, validity
from ..model.scene import Scene


def summarize(eq, state) -> dict[str, Any]:
    """JSON-ready summary of a state: the keys of
    :func:`~bundling_pde.analysis.diagnostics.describe_state`, ``residual`` (max |dr/dt|) and
    ``validity`` (:func:`~bundling_pde.analysis.diagnostics.validity`), ``hydrodynamics_model`` and
    ``local_model_error`` (:func:`local_model_error`).
    """
    pos = eq.filament_positions(state)
    out = describe_state(pos, eq.bending_energy(state))
    out["residual"] = float(np.abs(eq.evolution_rate(state, 0).data).max())
    out["validity"] = validity(pos, eq.scene.eps_a, eq.scene.eps_h)
    out["hydrodynamics_model"] = eq.scene.hydrodynamics_model
    out["local_model_error"] = local_model_error(eq.scene, pos)
    return out


NEWTON_ESTIMATE_LIMIT = 1024
"""int: largest number of unknowns for which :func:`local_model_error` takes a Newton
step of the nonlocal model (a dense solve)"""


def local_model_error(scene: Scene, positions: np.ndarray) -> dict[str, Any] | None:
    """An estimate of the error of the paper's local model at `positions` (N, 2, n).

    For a scene of the local model with two or more filaments: one evaluation of the
    nonlocal model (:meth:`~bundling_pde.model.nonlocal_model.NonlocalPDE.local_model_error`),
    ``rate_difference`` relative to the local hydrodynamic terms, and, up to
    :data:`NEWTON_ESTIMATE_LIMIT` unknowns, one Newton step of the nonlocal model
    (``state_shift``, ``tip_shift``: the first-order change of a steady state).
    `None` for one filament or a scene that is not local.
    """
    if scene.hydrodynamics_model != "local" or scene.num_filaments < 2:
        return None
    from ..model.nonlocal_model import NonlocalPDE

    eq = NonlocalPDE(replace(scene, hydrodynamics_model="nonlocal"))
    data = np.asarray(positions, dtype=float).reshape(2 * scene.num_filaments, -1)
    newton = data.size <= NEWTON_ESTIMATE_LIMIT
    return eq.local_model_error(data, newton=newton)
