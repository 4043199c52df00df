"""The assembly of the nonlocal model's dense Jacobian, and its dense form."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from bundling_pde.model.nonlocal_model import NonlocalPDE
from bundling_pde.model.operators import cell_centres, clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.linsolve import as_sparse


def looped_jacobian(eq: NonlocalPDE, data: np.ndarray) -> np.ndarray:
    """The assembly the vectorised one replaced: Python loops over the (filament,
    component) blocks, one diagonal at a time (the reference)."""
    nf = eq.scene.num_filaments
    n = data.shape[-1]
    pos = np.ascontiguousarray(data).reshape(nf, 2, n)
    op = clamped_free_operators(n)
    d4, d4t = op.d4.toarray(), sparse.csr_matrix(op.d4.T)
    full = np.zeros((2 * nf * n, 2 * nf * n))
    idx = np.arange(n)

    def block(p, c, q, c2):
        return slice((2 * p + c) * n, (2 * p + c + 1) * n), slice(
            (2 * q + c2) * n, (2 * q + c2 + 1) * n
        )

    def add_diag(p, c, q, c2, values):
        full[(2 * p + c) * n + idx, (2 * q + c2) * n + idx] += values

    for i in range(nf):
        for c in range(2):
            full[block(i, c, i, c)] -= d4
    bu = np.asarray(eq.bundling_numbers(0.0), dtype=float)
    d4r = op.fourth_derivative(pos, eq.scene.bases)
    _, blocks = eq._pair_terms(pos, np.ascontiguousarray(-d4r), bu, jac=True)
    for i, j, jgi, jgj, jw in blocks:
        for c in range(2):
            for c2 in range(2):
                add_diag(i, c, i, c2, jgi[:, c, c2])
                w_d4 = d4t @ np.ascontiguousarray(jw[c, :, c2, :].T)
                full[block(i, c, j, c2)] += jgj[c, :, c2, :] - w_d4.T
    args = eq._pair_arguments(pos, np.zeros_like(pos), 0.0)
    params = tuple(eq.term_parameters(t) for t in eq._pointwise)
    jac = np.broadcast_arrays(*eq._pointwise_jacobian(*args, params))
    rep = np.stack(jac[:4], axis=1).reshape(-1, 2, 2, n)
    for k, (pa, pb) in enumerate(eq._pairs):
        for c in range(2):
            for c2 in range(2):
                g = rep[k, c, c2]
                add_diag(pa, c, pa, c2, g)
                add_diag(pa, c, pb, c2, -g)
                add_diag(pb, c, pb, c2, g)
                add_diag(pb, c, pa, c2, -g)
    return full


def bent(scene: Scene, n: int, seed: int) -> np.ndarray:
    """The bases plus a smooth clamped random bend a s^2 + b s^3 of each coordinate,
    large enough that the repulsion and the rotlet's nonlinearity matter."""
    rng = np.random.default_rng(seed)
    s = cell_centres(n)
    rows = (2 * scene.num_filaments, 1)
    bend = 0.2 * (rng.normal(size=rows) * s**2 + rng.normal(size=rows) * s**3)
    return np.repeat(scene.bases.reshape(-1, 1), n, axis=1) + bend


SCENES = {
    "pair": Scene.two_filaments(30.0, hydrodynamics_model="nonlocal"),
    "three": Scene(
        [[0.0, -0.5], [0.0, 0.5], [0.8, 0.1]],
        [30.0, 20.0, 0.0],
        hydrodynamics_model="nonlocal",
    ),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_vectorised_assembly_equals_the_looped_one(name):
    """Same matrix to 1e-13 on a bent 2- and 3-filament state (one of the three
    still, so that the rotlet-free kernel is assembled too), a dense C-ordered
    array whose full-pattern sparse form holds every entry."""
    scene = SCENES[name]
    eq = NonlocalPDE(scene)
    data = bent(scene, 24, seed=len(name))
    jac = eq.jacobian(data)
    ref = looped_jacobian(eq, data)
    assert isinstance(jac, np.ndarray) and jac.flags.c_contiguous
    assert np.abs(jac - ref).max() <= 1e-13 * np.abs(ref).max()
    # the off-diagonal blocks are dense (the pair coupling is there to be tested)
    m = 2 * 24
    assert np.count_nonzero(jac[:m, m:]) > 0.9 * jac[:m, m:].size
    assert as_sparse(jac).nnz == jac.size


def test_straight_form_keeps_the_banded_sparse_pattern():
    """The straight-line form couples only the fourth difference's bands: the same
    entries as the looped assembly, sparse."""
    scene = SCENES["three"]
    eq = NonlocalPDE(scene, rotlet="straight", stokeslet="straight")
    data = bent(scene, 24, seed=7)
    jac = eq.jacobian(data)
    ref = looped_jacobian(eq, data)
    assert sparse.issparse(jac) and jac.nnz < (6 * 24) * 6 * 7
    assert np.abs(jac.toarray() - ref).max() <= 1e-13 * np.abs(ref).max()
