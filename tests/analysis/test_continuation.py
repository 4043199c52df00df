"""Continuation of the symmetric pair: folds, stability, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import ROOT

from bundling_pde.analysis.continuation import (
    BundlingFamily,
    continue_branch,
    leading_eigenvalues,
)
from bundling_pde.cli import main
from bundling_pde.model.scene import Scene

SCENE = ROOT / "scenes" / "two_filaments.toml"


@pytest.fixture(scope="module")
def branch64():
    return continue_branch(Scene.two_filaments(1.0), bu_max=5.0, grid_points=64)


def test_family_is_affine_in_bu():
    fam = BundlingFamily(Scene.two_filaments(1.0), grid_points=32)
    u = fam.straight() + 0.01 * np.random.default_rng(0).standard_normal(fam.size)
    f_mid = fam.residual(u, 1.5)
    assert np.allclose(f_mid, 0.5 * (fam.residual(u, 1.0) + fam.residual(u, 2.0)))
    eps = 0.5  # f is affine in Bu: the central difference is exact
    fd = (fam.residual(u, 1.5 + eps) - fam.residual(u, 1.5 - eps)) / (2 * eps)
    assert np.allclose(fd, fam.derivative_p(u), rtol=1e-5, atol=1e-6)


def test_weakly_bent_fold_and_crossing_fold(branch64):
    folds = [f.bu for f in branch64.folds]
    # going up the weakly bent branch folds near 2.1 (crossing onset); the unstable
    # branch turns back at 1.5 onto the stable crossing branch (paper: 2.1 and 1.5)
    assert len(folds) == 2
    assert 2.09 < folds[0] < 2.12
    assert 1.49 < folds[1] < 1.53
    for fold in branch64.folds:  # one eigenvalue of J vanishes at a fold
        assert abs(fold.eigenvalue) < 1e-3


def test_stability_changes_at_the_folds(branch64):
    bu = np.array(branch64.bu)
    stable = branch64.stable
    i1, i2 = (f.index for f in branch64.folds)
    assert stable[: i1 + 1].all()  # weakly bent: stable
    assert not stable[i1 + 1 : i2 + 1].any()  # between the folds: unstable
    assert stable[i2 + 1 :].all()  # crossing branch: stable
    assert bu[-1] == pytest.approx(5.0)
    rows = branch64.table()
    assert rows[0]["regime"] == "bent" and rows[-1]["regime"] == "crossing"
    # small Bu: E_b ~ Bu^2 on the weakly bent branch
    e = branch64.bending_energy[:3, 0]
    slope = np.polyfit(np.log(bu[:3]), np.log(e), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.02)


def test_leading_eigenvalues_of_a_beam():
    # straight filament at Bu = 0: clamped-free beam, sigma_1 = -K beta_1^4
    fam = BundlingFamily(Scene.two_filaments(1.0), grid_points=128)
    vals = leading_eigenvalues(fam.jacobian(fam.straight(), 0.0), 2)
    coeff = 1 - np.log(0.1) / np.log(1e-3)
    assert vals[0].real == pytest.approx(-coeff * 1.8751040687**4, rel=1e-3)


def test_cli_continue_json(capsys):
    code = main(["continue", str(SCENE), "--to", "2.5", "--grid-points", "32"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [round(f["bu"], 1) for f in out["folds"]] == [2.1, 1.5]
    assert out["branch"][-1]["bu"] == pytest.approx(2.5)
    assert out["bu_start"] == pytest.approx(0.05)
    assert {"bu", "bending_energy", "tip", "min_distance", "eigenvalues"} <= set(
        out["branch"][0]
    )


def test_cli_continue_starts_at_bu_start(capsys):
    """`continue --bu-start B` starts the branch at Bu = B; `--bu`, which means every
    filament's Bu in `run` and `steady`, is not an option of `continue`."""
    args = ["continue", str(SCENE), "--to", "1.2", "--grid-points", "16"]
    code = main([*args, "--bu-start", "1.0"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["branch"][0]["bu"] == pytest.approx(1.0)
    assert out["bu_start"] == 1.0
    assert main([*args, "--bu", "1.0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unrecognized arguments: --bu 1.0" in err[0]


def test_bad_input():
    with pytest.raises(ValueError, match="bu_max"):
        continue_branch(Scene.two_filaments(1.0), bu_start=1.0, bu_max=0.5)
    with pytest.raises(ValueError, match="filament"):
        BundlingFamily(Scene.two_filaments(1.0), filament=3)


@pytest.mark.slow
def test_nonlocal_pair_crossing_fold_by_continuation_lies_above_the_local_one():
    """The reduced nonlocal pair continued through its crossing fold at n = 16: the
    fold is the nonlocal one (2.867 at n = 16; 2.901 extrapolated, docs/nonlocal.md),
    0.77 above the local fold (2.102 at n = 16), with the tangents refined because
    the nonlocal Jacobian is approximate."""
    folds = {}
    for model in ("local", "nonlocal"):
        scene = Scene.two_filaments(1.0, hydrodynamics_model=model)
        branch = continue_branch(
            scene, bu_start=1.0, bu_max=4.0, grid_points=16, max_folds=1
        )
        assert branch.family.reduced
        assert branch.family.problem.exact_jacobian == (model == "local")
        folds[model] = branch.folds[0].bu
    assert folds["local"] == pytest.approx(2.1017, abs=1e-3)
    assert folds["nonlocal"] == pytest.approx(2.8670, abs=1e-3)
    assert folds["nonlocal"] - folds["local"] == pytest.approx(0.765, abs=0.01)
