"""The model's own assumptions: small slopes and no overlap (diagnostics.validity)."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.analysis.diagnostics import SLOPE_LIMIT, validity
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import steady_state

S = cell_centres(64)


def pair(x_tip: float) -> np.ndarray:
    """Two filaments bent apart in x by x_tip s^2 (units of h0), bases at y = -+1/2."""
    x = x_tip * S**2
    return np.array([[x, np.full_like(S, -0.5)], [-x, np.full_like(S, 0.5)]])


def test_straight_valid_and_slope_exact():
    """Straight: slope 0, 1 h0 apart = eps_h/eps_a = 100 radii; a parabola x = c s^2
    has largest slope eps_h 2c at s -> 1 (second-order differences are exact)."""
    v = validity(pair(0.0), 1e-3, 0.1)
    assert v["within"] and v["verdict"] == "within assumptions"
    assert v["max_slope"] == 0
    assert v["min_distance_radii"] == pytest.approx(100)
    v = validity(pair(1.0), 1e-3, 0.1)
    assert v["max_slope"] == pytest.approx(0.1 * 2 * S[-1], rel=1e-12)


def test_weakly_bent_steady_state_valid():
    """The steady Bu = 2 pair (weakly bent, tip moved 0.4 h0) keeps small slopes."""
    summary = steady_state(Scene.two_filaments(2.0), grid_points=32).summary()
    assert summary["validity"]["within"]
    assert summary["validity"]["max_slope"] < 0.1


def test_unbundled_deflection_flagged():
    """A deflection of 4.5 h0 at the tip (the N = 2 unbundled end state of Fig. 11)
    has slope 0.9 > 0.3: outside the small-slope assumption. Filaments 1.5 radii apart
    overlap."""
    v = validity(pair(4.5), 1e-3, 0.1)
    assert v["max_slope"] > 2.5 * SLOPE_LIMIT
    assert not v["within"] and v["verdict"] == "outside small-slope assumption"
    close = pair(0.0)
    close[1, 1] = -0.5 + 0.015  # 1.5 radii of 0.01 h0
    assert validity(close, 1e-3, 0.1)["verdict"] == "filaments overlap"


def test_bad_input():
    with pytest.raises(ValueError, match="eps_a"):
        validity(pair(0.0), 0.2, 0.1)
    with pytest.raises(ValueError, match="positions"):
        validity(np.zeros((2, 3)), 1e-3, 0.1)
    with pytest.raises(ValueError, match="slope_limit"):
        validity(pair(0.0), 1e-3, 0.1, slope_limit=-1)


def test_continuation_rows_report_validity():
    """Every branch point reported by the continuation carries the verdict: the
    weakly bent pair up to Bu = 1 keeps small slopes, growing with Bu."""
    from bundling_pde.analysis.continuation import continue_branch

    branch = continue_branch(Scene.two_filaments(1.0), bu_max=1.0, grid_points=32)
    rows = branch.table()
    assert all(row["validity"]["within"] for row in rows)
    slopes = [row["validity"]["max_slope"] for row in rows]
    assert slopes[-1] > slopes[0] > 0
