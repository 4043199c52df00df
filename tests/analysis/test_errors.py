"""Error estimates (bundling_pde.analysis.errors): on scenes with a known answer the
estimate brackets the true error within a factor of three; a state outside the
asymptotic range of its grid is reported as such."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bundling_pde.analysis import errors
from bundling_pde.analysis.asymptotics import (
    small_bu_x1_polynomial,
    small_bu_y2_polynomial,
)
from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.model.base import make_grid
from bundling_pde.model.ring import RingPDE
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.newton import newton_steady_state
from bundling_pde.solve.scene import solve_scene, steady_state


def newton_pair(bu: float, n: int, **scene_options):
    """The reduced pair's steady state on n points by Newton from straight."""
    eq = RingPDE(Scene.two_filaments(bu, **scene_options))
    state, _ = newton_steady_state(eq, eq.get_initial_state(make_grid(n)))
    return eq, state


def brackets(estimate, true) -> bool:
    """Whether the estimate lies within a factor of three of the true error."""
    return true / 3 <= estimate <= 3 * true


@pytest.mark.parametrize("n", [16, 32])
def test_estimate_brackets_the_small_bu_asymptotics(n):
    """At Bu = 1e-3 the steady pair is the small-Bu series (its O(Bu^4) rest is far
    below the grid error): y(1) = -1/2 + Bu^2 y2(1), E_b = Bu^2 int x1''^2 ds. The
    grid estimate brackets the true error, and the Richardson value is closer."""
    bu = 1e-3
    eq, state = newton_pair(bu, n, repulsion=None)
    block = errors.steady_error(eq, state)
    assert block["asymptotic"] is True and block["reason"] is None
    q = errors.quantities(eq, state)
    x1, y2 = small_bu_x1_polynomial(), small_bu_y2_polynomial()
    exact = {
        "y": -0.5 + bu**2 * y2(1.0),
        "E": bu**2 * (x1.deriv(2) ** 2).integ(lbnd=0)(1.0),
    }
    got = {"y": q["tip"][0][1], "E": q["bending_energy"][0]}
    est = {"y": block["grid"]["tip"][0][1], "E": block["grid"]["bending_energy"][0]}
    extra = {
        "y": block["extrapolated"]["tip"][0][1],
        "E": block["extrapolated"]["bending_energy"][0],
    }
    for key in ("y", "E"):
        true = abs(got[key] - exact[key])
        assert brackets(est[key], true), (key, est[key], true)
        assert abs(extra[key] - exact[key]) < true / 10


@pytest.mark.parametrize("n", [16, 32])
def test_estimate_brackets_a_fine_grid_reference(n):
    """The symmetric pair at Bu = 2 (bent): tip, energy and closest distance on n
    points against n = 256 (extrapolated with n = 128) within a factor of three."""
    eq, state = newton_pair(2.0, n)
    block = errors.steady_error(eq, state)
    assert block["asymptotic"] is True
    ref = errors.steady_error(*newton_pair(2.0, 256))["extrapolated"]
    q = errors.quantities(eq, state)
    tip = np.abs(np.subtract(q["tip"], ref["tip"]))
    assert all(
        brackets(e, t)
        for e, t in zip(np.ravel(block["grid"]["tip"]), tip.ravel(), strict=True)
    )
    energy = abs(q["bending_energy"][0] - ref["bending_energy"][0])
    assert brackets(block["grid"]["bending_energy"][0], energy)
    # the summary's grid-point minimum against the continuous minimum
    distance = abs(q["min_distance_grid"] - ref["min_distance"])
    assert brackets(block["grid"]["min_distance"], distance)
    # the pair's symmetry: both filaments carry the same error
    assert block["grid"]["tip"][0] == pytest.approx(block["grid"]["tip"][1])


def test_three_grids_observe_the_operators_order():
    """Three grids measure the order: second order on 64, 32, 16 points (and on 16,
    32, 64); on 32, 16, 8 points the coarsest grid is outside the asymptotic range
    and said to be."""
    good = errors.steady_error(*newton_pair(2.0, 64), grids=3, finer=False)
    assert good["grids"] == [64, 32, 16] and good["asymptotic"] is True
    for p in good["observed_order"].values():
        assert abs(p - errors.OPERATOR_ORDER) < errors.ORDER_TOLERANCE
    finer = errors.steady_error(*newton_pair(2.0, 16), grids=3)  # the default
    assert finer["grids"] == [16, 32, 64] and finer["asymptotic"] is True
    coarse = errors.steady_error(*newton_pair(2.0, 32), grids=3, finer=False)
    assert coarse["asymptotic"] is False and "observed order" in coarse["reason"]
    assert coarse["extrapolated"]["tip"] is None
    assert min(coarse["observed_order"].values()) < 1.5


def test_too_coarse_state_is_reported_as_such():
    """n = 8 beyond the second fold: the state has no counterpart on 16 points (or
    a correction of more than a tenth of its size): no confident error is given."""
    branch = continue_branch(
        Scene.two_filaments(1.0), bu_start=0.05, bu_max=3, grid_points=8, max_folds=2
    )
    fam = branch.family
    eq = RingPDE(fam.scene_at(branch.bu[-1]))
    block = errors.steady_error(eq, fam.state(branch.states[-1]))
    assert block["grids"] == [8, 16]  # n / 2 is below the smallest grid
    assert block["asymptotic"] is False and isinstance(block["reason"], str)
    assert block["extrapolated"]["tip"] is None


def test_straight_filament_has_no_grid_or_time_error():
    """One filament stays straight at any Bu: every estimate is zero, the closest
    distance has none, and the model error says why it is absent."""
    scene = Scene([[0.0, 0.0]], 5.0)
    run = solve_scene(scene, 0.1, grid_points=16, error=True)
    block = run.summary()["error"]
    assert block["grids"] == [16, 8] and block["asymptotic"] is True
    assert np.abs(block["grid"]["tip"]).max() < 1e-14
    assert np.abs(block["time"]["tip"]).max() < 1e-14
    assert block["grid"]["bending_energy"][0] < 1e-20
    assert block["grid"]["min_distance"] is None
    assert np.abs(block["extrapolated"]["tip"]).max() < 1e-14  # the base


def test_time_error_brackets_a_tight_tolerance_reference():
    """A transient run at rtol = 1e-4: the estimate from rtol / 10 brackets the
    error against rtol = 1e-9 (same grid); it is separate from the grid error."""
    scene = Scene.two_filaments(2.0)
    run = solve_scene(scene, 0.5, grid_points=16, rtol=1e-4, atol=1e-6, error=True)
    ref = solve_scene(scene, 0.5, grid_points=16, rtol=1e-9, atol=1e-11)
    true = errors.difference(
        errors.quantities(run.eq, run.state), errors.quantities(ref.eq, ref.state)
    )
    est = run.error["time"]
    assert brackets(np.max(est["tip"]), np.max(true["tip"]))
    assert brackets(est["bending_energy"][0], true["bending_energy"][0])
    assert brackets(est["min_distance"], true["min_distance"])
    assert run.error["model"] is None and "transient" in run.error["notes"]["model"]


def test_fold_estimate_brackets_a_fine_grid_reference():
    """The pair's first fold Bu_c on 16 points with its error against 64 points
    (extrapolated with 32), within a factor of three."""
    scene = Scene.two_filaments(1.0)
    branch = continue_branch(
        scene, bu_start=0.05, bu_max=3, grid_points=16, max_folds=1, error=True
    )
    block = branch.error
    assert block["grids"] == [16, 8] and block["asymptotic"] is True
    fine = [
        continue_branch(scene, bu_start=0.05, bu_max=3, grid_points=n, max_folds=1)
        for n in (64, 32)
    ]
    ref = fine[0].folds[0].bu + (fine[0].folds[0].bu - fine[1].folds[0].bu) / 3
    true = abs(branch.folds[0].bu - ref)
    assert brackets(block["grid"]["folds"][0]["bu"], true)
    assert abs(block["extrapolated"]["folds"][0]["bu"] - ref) < true / 2


def test_error_option_is_checked():
    with pytest.raises(ValueError, match="error must be"):
        solve_scene(Scene.two_filaments(1.0), 0.1, grid_points=16, error=4)
    with pytest.raises(ValueError, match="error grids must be 2 or 3"):
        errors.second_grids(32, 4)


def test_cli_error_block(capsys, tmp_path):
    """`steady --error`: one block whose grid, time, model and extrapolated values
    have the shapes of the summary values; without --error no block and no
    nonlocal model is built."""
    from bundling_pde.cli import main

    path = tmp_path / "scene.toml"
    path.write_text(Scene.two_filaments(2.0).to_toml())
    assert main(["steady", str(path), "--grid-points", "16"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "error" not in plain and "local_model_error" not in plain
    assert main(["steady", str(path), "--grid-points", "16", "--error"]) == 0
    out = json.loads(capsys.readouterr().out)
    block = out["error"]
    assert list(block)[:6] == [
        "grid",
        "time",
        "model",
        "grids",
        "order",
        "extrapolated",
    ]
    assert block["grids"] == [16, 32] and block["order"] == 2
    for part in ("grid", "time", "model", "extrapolated"):
        for key in errors.STATE_KEYS:
            assert np.shape(block[part][key]) == np.shape(out[key]), (part, key)
    assert out["tip"] == plain["tip"]
    assert main(["steady", str(path), "--error", "--error-grids", "4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--error-grids" in err and "choose from 2, 3" in err
    assert main(["steady", str(path), "--grid-points", "16", "--error-grids", "3"]) == 0
    three = json.loads(capsys.readouterr().out)["error"]
    assert three["grids"] == [16, 32, 64] and "observed_order" in three


def test_steady_state_error_is_newton_on_the_second_grid():
    """steady_state(error=True) takes the steady branch: the second grid by Newton,
    the time error from the residual left by the steady-state tolerance."""
    run = steady_state(Scene.two_filaments(2.0), grid_points=16, error=True)
    assert run.steady.reached
    block = run.error
    assert "Newton" in block["notes"]["grid"] and "residual" in block["notes"]["time"]
    # tol = 1e-5 on the rate: the state is within about tol / lambda_1 of steady
    assert 0 < np.max(block["time"]["tip"]) < 1e-5


def test_stopped_run_and_stored_run_with_error(tmp_path):
    """A run stopped early gets no estimate (with the reason, in the block's
    shape); the extra runs of the estimate write nothing to the run file."""
    from bundling_pde.io.storage import load_run

    scene = Scene.two_filaments(2.0)
    stopped = solve_scene(scene, 50.0, grid_points=16, max_wall=1e-3, error=True)
    block = stopped.summary()["error"]
    assert stopped.interrupted and block["asymptotic"] is False
    assert block["reason"] == "run stopped early (max_wall)"
    assert block["grid"] == dict.fromkeys(errors.STATE_KEYS)
    path = tmp_path / "run.h5"
    run = solve_scene(scene, 0.2, grid_points=16, storage_path=path, error=True)
    assert run.error["grids"] == [16, 8]
    stored = load_run(path)
    assert stored.positions.shape[-1] == 16 and stored.status == "complete"
    assert stored.times[-1] == pytest.approx(0.2)
    np.testing.assert_array_equal(stored.positions[-1], run.positions)
