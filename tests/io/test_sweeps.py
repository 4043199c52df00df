"""Hysteresis by time stepping and the critical Bu by bisection."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.model.scene import Scene
from bundling_pde.study.sweeps import critical_bundling_number, hysteresis, run_sweeps


def test_hysteresis_loop_of_the_crossing_transition():
    bu = np.array([1.2, 1.8, 2.2, 2.6])
    res = hysteresis(Scene.two_filaments(1.0), bu, grid_points=32, max_workers=2)
    up, down = res["up"], res["down"]
    assert up.regime == ["bent", "bent", "crossing", "crossing"]
    # coming down the crossing state survives below the crossing onset
    assert down.regime[:3] == ["crossing", "crossing", "crossing"]
    assert up.bending_energy[1, 0] < 0.5 * down.bending_energy[2, 0]  # Bu = 1.8
    assert [t.bu for t in up.transitions()] == [2.0]
    assert [t.bu for t in down.transitions()] == [1.5]
    assert up.steady.all() and down.steady.all()


def test_bisection_agrees_with_the_fold():
    scene = Scene.two_filaments(1.0)
    fold = continue_branch(scene, bu_max=2.5, grid_points=32, max_folds=1).folds[0]
    crit = critical_bundling_number(scene, 2.0, 2.3, grid_points=32, bu_tol=4e-3)
    lo, hi = crit["bracket"]
    assert lo - 1e-3 <= fold.bu <= hi + 1e-3
    assert crit["regime_above"] == "crossing"


def test_dask_scheduler_optional():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, processes=False) as cluster:
        out = run_sweeps(
            [dict(scene=Scene.two_filaments(1.0), bu_values=[1.0], grid_points=32)],
            scheduler=cluster.scheduler_address,
        )
    assert out[0].regime == ["bent"]


def test_bad_input():
    with pytest.raises(ValueError, match="bu_values"):
        hysteresis(Scene.two_filaments(1.0), [2.0, 1.0])
    with pytest.raises(ValueError, match="max_workers"):
        run_sweeps([], max_workers=0)
