"""Physics of two filaments: small-Bu asymptotics, grid convergence, regimes."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import slope

from bundling_pde.analysis.asymptotics import small_bu_x1, small_bu_y2
from bundling_pde.io.run import summarize
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.newton import SteadyStateNotFound, newton_steady_state
from bundling_pde.solve.scene import steady_state


def newton(bu, n, **kwargs):
    eq = make_pde(Scene.two_filaments(bu, **kwargs))
    state, _ = newton_steady_state(eq, eq.get_initial_state(n), tol=1e-10)
    return eq, state


def test_small_bu_steady_state_matches_asymptotics():
    """x -> Bu x1(s) with an error ~ Bu^3, y -> -1/2 + Bu^2 y2(s) (Eqs. x4stip-ytip)."""
    bus = np.array([0.05, 0.1, 0.2, 0.4])
    err_x, err_y = [], []
    for bu in bus:
        eq, state = newton(bu, 64, repulsion=None)
        s = state.grid.axes_coords[0]
        x, y = state.data
        err_x.append(np.abs(x - bu * small_bu_x1(s)).max())
        err_y.append(np.abs(y - (-0.5 + bu**2 * small_bu_y2(s))).max())
        tip = summarize(eq, state)["tip"][0]
        assert tip[0] == pytest.approx(3 * bu / 16, rel=bu**2)
    assert 2.8 < slope(bus, err_x) < 3.2
    assert slope(bus, err_y) > 3.5  # the next correction in y is O(Bu^4)
    assert err_x[0] < 1e-4


def test_tip_converges_at_second_order_in_n():
    """The Bu = 1 steady tip converges in n at second order (measured slope)."""
    grids = [16, 32, 64, 128]
    tips = []
    for n in grids:
        eq, state = newton(1.0, n)
        tips.append(np.array(summarize(eq, state)["tip"][0]))
    eq, state = newton(1.0, 512)
    ref = np.array(summarize(eq, state)["tip"][0])
    errors = [np.abs(t - ref).max() for t in tips]
    assert slope(grids, errors) < -1.8


def test_weakly_bent_branch_ends_near_paper_threshold():
    """Newton from straight finds weakly bent states at Bu = 2.1 and none at 2.12:
    the branch folds at Bu = 2.108 (paper: ~2.1)."""
    eq, state = newton(2.1, 128)
    assert summarize(eq, state)["regime"] == "bent"
    with pytest.raises(SteadyStateNotFound):
        newton(2.12, 128)


@pytest.mark.parametrize(
    ("bu", "regime"), [(2.0, "bent"), (30.0, "crossing"), (60.0, "bundled")]
)
def test_regimes_from_straight_start(bu, regime):
    run = steady_state(Scene.two_filaments(bu), t_max=20)
    summary = run.summary()
    assert run.steady.reached
    assert summary["regime"] == regime
    assert summary["residual"] < 1e-4
    if regime != "bent":
        # held apart by the repulsion (paper: never closer than three radii, 0.03)
        assert 0.03 < summary["min_distance"] < 0.1
    if regime == "crossing":
        # the crossing lies about a third of the way along (paper's estimate)
        pos = run.positions
        d = np.hypot(*(pos[0] - pos[1]))
        assert 0.2 < (np.argmin(d) + 0.5) / len(d) < 0.4
