"""Dense factorisations of I - c J: LAPACK's LU, the Hessenberg form, and the
dense-or-sparse helpers every consumer of a Jacobian goes through."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

import bundling_pde.numerics.rosenbrock  # noqa: F401  (registers "rosenbrock")
from bundling_pde.model.nonlocal_model import NonlocalPDE
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.hessenberg import HessenbergForm
from bundling_pde.numerics.linsolve import (
    METHODS,
    ShiftedFactorizer,
    as_dense,
    as_sparse,
    solve_linear,
)

N = 16  # grid points: 64 unknowns for the pair


@pytest.fixture(scope="module")
def pair_jacobian() -> np.ndarray:
    """The nonlocal pair's dense Jacobian at a bent state."""
    eq = NonlocalPDE(Scene.two_filaments(30.0, hydrodynamics_model="nonlocal"))
    s = cell_centres(N)
    data = np.array(eq.get_initial_state(N).data)
    data += 0.1 * np.outer([1.0, 0.5, -0.8, -0.3], s**2)
    return eq.jacobian(data)


def test_every_factorization_solves_the_same_dense_system(pair_jacobian):
    """SuperLU, banded, dense LU and the Hessenberg form agree to 1e-12 on the
    nonlocal Jacobian (given dense, and given sparse), for two shifts of one
    factorizer (the second reuses its analysis or its Hessenberg form)."""
    jac = pair_jacobian
    assert isinstance(jac, np.ndarray)
    b = np.random.default_rng(2).standard_normal(jac.shape[0])
    for c in (1e-3, 1e-5):
        matrix = np.eye(jac.shape[0]) - c * jac
        ref = np.linalg.solve(matrix, b)
        for method in METHODS:
            factorizer = ShiftedFactorizer(method=method)
            for given in (jac, as_sparse(jac)):
                factorizer(given, 10 * c)
                x = factorizer(given, c)(b)
                err = np.abs(x - ref).max() / np.abs(ref).max()
                assert err < 1e-12, (method, type(given), c)
    auto = ShiftedFactorizer()
    auto(jac, 1e-3)
    assert auto.kind == "dense" and not auto.cheap_shift
    auto(as_sparse(jac), 1e-3)
    # the full pattern given sparse: the old path (64 unknowns: band 126 <= 160)
    assert auto.kind == "banded"


def test_hessenberg_form_equals_direct_lu_and_is_kept(pair_jacobian):
    """J = Q H Q^T with H upper Hessenberg and Q orthogonal; the O(m^2) shifted LU
    (large shifts, where the subdiagonal exceeds the diagonal and rows are
    exchanged) solves as LAPACK's dense LU does; a second shift of the same J keeps
    the reduction, a new J makes a new one."""
    jac = pair_jacobian
    m = jac.shape[0]
    form = HessenbergForm(jac)
    assert np.abs(np.tril(form.h, -2)).max() == 0
    assert np.abs(form.q @ form.q.T - np.eye(m)).max() < 1e-13
    assert np.abs(form.q @ form.h @ form.q.T - jac).max() < 1e-13 * np.abs(jac).max()
    b = np.random.default_rng(5).standard_normal(m)
    dense, hess = (
        ShiftedFactorizer(method="dense"),
        ShiftedFactorizer(method="hessenberg"),
    )
    kept = None
    for c in (1e-6, 1e-3, 1.0, 1e3):
        x = hess(jac, c)(b)
        assert hess.cheap_shift
        kept = kept or hess._hessenberg[1]
        assert hess._hessenberg[1] is kept
        ref = dense(jac, c)(b)
        assert np.abs(x - ref).max() < 1e-11 * np.abs(ref).max(), c
    hess(jac.copy(), 1.0)
    assert hess._hessenberg[1] is not kept


def test_singular_dense_systems_are_reported():
    """A singular matrix: the factorizers raise naming the method, the one-shot
    solve gives NaN (as spsolve does), for Newton's single finiteness test."""
    jac = np.zeros((3, 3))  # I - c J = I - I = 0 for J = I / c
    jac[np.diag_indices(3)] = 2.0
    for method in ("dense", "hessenberg"):
        with pytest.raises(RuntimeError, match="singular"):
            ShiftedFactorizer(method=method)(jac, 0.5)
    with np.errstate(all="ignore"):
        assert np.all(np.isnan(solve_linear(np.ones((3, 3)), np.ones(3))))
    x = solve_linear(jac, np.ones(3))
    assert np.allclose(x, 0.5) and np.allclose(
        solve_linear(as_sparse(jac), [1, 1, 1]), x
    )


def test_dense_and_sparse_forms_round_trip():
    """as_sparse keeps every entry of a dense array in the pattern (the zeros too,
    so the pattern does not change between states); as_dense undoes it."""
    full = np.array([[1.0, 0.0], [3.0, 4.0]])
    mat = as_sparse(full)
    assert sparse.isspmatrix_csc(mat) and mat.nnz == 4
    assert np.array_equal(as_dense(mat), full) and as_dense(full) is full


def run_pair(linear_solver: str):
    eq = NonlocalPDE(Scene.two_filaments(30.0, hydrodynamics_model="nonlocal"))
    state = eq.get_initial_state(N)
    res, info = eq.solve(
        state,
        0.02,
        dt=1e-6,
        solver="rosenbrock",
        tracker=None,
        backend="numpy",
        ret_info=True,
        linear_solver=linear_solver,
    )
    return np.array(res.data) - np.array(state.data), info["solver"]


def test_nonlocal_run_is_the_same_with_every_linear_solver():
    """The pair at Bu = 30 from straight: the dense LU takes the same steps as
    SuperLU on the full pattern (same state to round-off); the Hessenberg form,
    which refactorises at every step size, reaches the same state to the
    tolerance (rtol = 1e-4)."""
    shift, info = run_pair("auto")
    assert info["linear_solver"] == "dense"
    ref, ref_info = run_pair("splu")
    assert ref_info["linear_solver"] == "splu"
    assert info["steps"] == ref_info["steps"]
    scale = np.abs(ref).max()
    assert np.abs(shift - ref).max() < 1e-9 * scale
    hess, hess_info = run_pair("hessenberg")
    assert hess_info["linear_solver"] == "hessenberg"
    assert hess_info["lu_factorizations"] > info["lu_factorizations"]
    assert np.abs(hess - ref).max() < 1e-3 * scale
