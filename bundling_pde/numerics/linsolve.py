r"""Factorisation of the shifted Jacobian :math:`M = I - c J` of implicit steps.

Every implicit step of :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver` solves systems
with :math:`M = I - c\,J`, where :math:`J` is the PDE's Jacobian: a sparse matrix
(the local models), or a dense :class:`numpy.ndarray` when every unknown is coupled
to every other (the nonlocal model,
:func:`~bundling_pde.model.nonlocal_model.dense_jacobian`).

A dense `J` is factorised by LAPACK's dense LU (``dgetrf``/``dgetrs``) with no sparse
round trip (``method="dense"``, the default for an ndarray), or through its
Hessenberg form (``method="hessenberg"``, :mod:`bundling_pde.numerics.hessenberg`):
reduced once per Jacobian, after which every new shift `c` costs :math:`O(m^2)`.
The two are compared side by side by ``python benchmarks/bench_dense_lu.py``
(docs/nonlocal_cost.md, "Dense linear algebra"): the reduction costs about ten dense
LUs, more than a Jacobian's worth of refactorisations, so ``"auto"`` takes the plain
dense LU.

A sparse `J` has its sparsity pattern fixed by the grid and the scene, so
:class:`ShiftedFactorizer` analyses it once and then, per step, only moves values:

* the diagonal slots of the pattern are located once, so :math:`M` is formed from
  :math:`J`'s values without building a new sparse matrix;
* the unknowns are ordered by reverse Cuthill-McKee. When the permuted matrix is
  banded (lower plus upper bandwidth at most `max_band`), :math:`M` is factorised by
  LAPACK's banded LU (``dgbtrf``, :math:`O(n\,b^2)`); otherwise by SuperLU
  (``splu``). Filaments couple only at the same arclength (and through the
  seven-point fourth difference), so the bandwidth is about 14 N for N filaments.
  The two factorisations are compared by ``python benchmarks/bench_timings.py``
  (figures in the README).

.. autosummary::
   :nosignatures:

   ShiftedFactorizer
   is_dense
   as_matrix
   as_sparse
   as_dense
   solve_linear
   factorize
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.linalg import lapack, lu_factor, lu_solve
from scipy.sparse.csgraph import reverse_cuthill_mckee
from scipy.sparse.linalg import splu, spsolve

from .hessenberg import HessenbergForm

METHODS = ("auto", "banded", "splu", "dense", "hessenberg")
"""tuple: the choices of ``ShiftedFactorizer(method=...)``"""

DENSE_METHODS = ("dense", "hessenberg")
"""tuple: the methods that factorise a dense matrix"""


def is_dense(jac) -> bool:
    """Whether the Jacobian `jac` is a dense array (not a sparse matrix)."""
    return not sparse.issparse(jac)


def as_sparse(jac) -> sparse.csc_matrix:
    """`jac` as a canonical CSC matrix. A dense array keeps every entry in the
    pattern (zeros too), so that the pattern does not change from one state to the
    next."""
    if sparse.issparse(jac):
        out = sparse.csc_matrix(jac)
        out.sum_duplicates()
        return out
    full = np.asarray(jac, dtype=float)
    size = full.shape[0]
    indptr = np.arange(0, size * size + 1, size)
    indices = np.tile(np.arange(size), size)
    return sparse.csc_matrix(
        (full.ravel(order="F"), indices, indptr), shape=(size, size)
    )


def as_dense(jac) -> np.ndarray:
    """`jac` as a dense array (no copy of one that is already dense)."""
    if sparse.issparse(jac):
        return jac.toarray()
    return np.asarray(jac, dtype=float)


def as_matrix(jac):
    """`jac` as what the solvers take: a dense array stays one, anything else
    becomes a canonical CSC matrix."""
    return jac if isinstance(jac, np.ndarray) else as_sparse(jac)


def solve_linear(mat, b: np.ndarray) -> np.ndarray:
    """Solve :math:`A x = b` for a sparse or dense `mat` (SuperLU's ``spsolve`` or
    LAPACK's ``dgesv``). A singular dense matrix gives a NaN solution, as
    ``spsolve`` does, so that callers test one thing (:func:`numpy.isfinite`)."""
    b = np.asarray(b, dtype=float)
    if sparse.issparse(mat):
        return spsolve(sparse.csc_matrix(mat), b)
    lu, piv, x, info = lapack.dgesv(np.asarray(mat, dtype=float), b)
    if info != 0:
        return np.full_like(b, np.nan)
    return x


def factorize(mat):
    """``solve(b)`` for :math:`A x = b` with `mat` (sparse or dense) factorised once
    (SuperLU or LAPACK's ``dgetrf``), for several right-hand sides."""
    if sparse.issparse(mat):
        return splu(sparse.csc_matrix(mat)).solve
    lu_piv = lu_factor(np.asarray(mat, dtype=float), check_finite=False)
    return lambda b: lu_solve(lu_piv, b, check_finite=False)


def _dense_lu(jac: np.ndarray, c: float):
    r"""LAPACK's LU of :math:`I - c J` for a dense `jac` in either memory order:
    :math:`M = I - cJ` is a new array in `jac`'s order; a C-ordered one is factorised
    as :math:`M^T` (Fortran order, no copy) and solved with ``trans=1``."""
    mat = np.multiply(jac, -c)
    diag = np.arange(mat.shape[0])
    mat[diag, diag] += 1.0
    trans = 0
    if not mat.flags.f_contiguous:
        mat, trans = mat.T, 1
    lu, piv, info = lapack.dgetrf(mat, overwrite_a=1)
    if info != 0:
        raise RuntimeError(f"dense LU: matrix is singular (info = {info})")

    def solve(b: np.ndarray) -> np.ndarray:
        x, _ = lapack.dgetrs(lu, piv, b, trans=trans)
        return x

    return solve


class ShiftedFactorizer:
    r"""Factorise :math:`I - c J` for Jacobians `J` that are dense or share one
    sparsity pattern.

    Args:
        method (str): for a sparse `J`: ``"banded"`` (LAPACK banded LU after reverse
            Cuthill-McKee) or ``"splu"`` (SuperLU); for a dense `J`: ``"dense"``
            (LAPACK dense LU) or ``"hessenberg"`` (the Hessenberg form of `J`, kept
            while the same `J` is factorised again with another `c`); ``"auto"``: for
            a sparse `J` banded when the bandwidth is small, else SuperLU, for a
            dense `J` the dense LU. A dense method given a sparse `J` densifies it;
            a sparse method given a dense `J` stores every entry.
        max_band (int): largest lower plus upper bandwidth ``"auto"`` treats as banded

    Calling the factorizer returns a function ``solve(b)`` for :math:`M x = b`; its
    attribute ``kind`` is then the factorisation used (``"banded"``, ``"splu"``,
    ``"dense"`` or ``"hessenberg"``), and ``cheap_shift`` whether a new `c` for the
    same `J` object costs only :math:`O(m^2)` (the Hessenberg form is reused).
    """

    def __init__(self, *, method: str = "auto", max_band: int = 160):
        if method not in METHODS:
            raise ValueError(f"linear_solver must be one of {METHODS}, got {method!r}")
        self.method = method
        self.max_band = max_band
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None
        self.banded = False
        self.kind = ""
        self._hessenberg: tuple[object, HessenbergForm] | None = None

    @property
    def cheap_shift(self) -> bool:
        """A new shift of the last `J` costs :math:`O(m^2)` (Hessenberg form kept)."""
        return self.kind == "hessenberg"

    def _analyse(self, jac: sparse.csc_matrix) -> None:
        """Locate the diagonal, and choose and prepare the factorisation."""
        size = jac.shape[0]
        self._pattern = (jac.indptr.copy(), jac.indices.copy())
        cols = np.repeat(np.arange(size), np.diff(jac.indptr))
        rows = jac.indices
        diag = np.flatnonzero(rows == cols)
        if len(diag) == size:  # every diagonal entry is in the pattern
            self._diag = diag
        else:
            self._diag = None
        if self.method == "splu":
            self.banded = False
            return
        perm = reverse_cuthill_mckee(jac, symmetric_mode=False)
        inverse = np.empty_like(perm)
        inverse[perm] = np.arange(size)
        prow, pcol = inverse[rows], inverse[cols]
        kl = int(np.max(prow - pcol, initial=0))
        ku = int(np.max(pcol - prow, initial=0))
        self.banded = self.method == "banded" or kl + ku <= self.max_band
        if self.banded:
            self._perm, self._kl, self._ku = perm, kl, ku
            # LAPACK's band storage, in Fortran order so that dgbtrf needs no copy
            self._band_shape = (2 * kl + ku + 1, size)
            self._band_index = np.ravel_multi_index(
                (kl + ku + prow - pcol, pcol), self._band_shape, order="F"
            )
            self._band_diag = np.ravel_multi_index(
                (np.full(size, kl + ku), np.arange(size)), self._band_shape, order="F"
            )

    def _same_pattern(self, jac: sparse.csc_matrix) -> bool:
        if self._pattern is None:
            return False
        indptr, indices = self._pattern
        return np.array_equal(indptr, jac.indptr) and np.array_equal(
            indices, jac.indices
        )

    def __call__(self, jac, c: float):
        """Factorise :math:`I - c\\,J` (`jac` sparse or a dense array); returns
        ``solve(b)``."""
        dense = self.method in DENSE_METHODS or (
            self.method == "auto" and is_dense(jac)
        )
        if dense:
            return self._dense(jac, c)
        self._hessenberg = None
        if is_dense(jac) or jac.format != "csc":
            jac = as_sparse(jac)
        jac.sum_duplicates()  # canonical (sorted, no duplicates); no-op if already so
        if not self._same_pattern(jac):
            self._analyse(jac)
        size = jac.shape[0]
        self.kind = "banded" if self.banded else "splu"
        if self.banded:
            band = np.zeros(self._band_shape, order="F")
            flat = band.reshape(-1, order="F")  # a view
            flat[self._band_index] = -c * jac.data
            flat[self._band_diag] += 1.0
            lu, piv, info = lapack.dgbtrf(band, self._kl, self._ku, overwrite_ab=1)
            if info != 0:
                raise RuntimeError(f"banded LU: matrix is singular (info = {info})")
            perm = self._perm

            def solve(b: np.ndarray) -> np.ndarray:
                x, _ = lapack.dgbtrs(lu, self._kl, self._ku, b[perm], piv)
                out = np.empty_like(x)
                out[perm] = x
                return out

            return solve
        if self._diag is not None:
            data = -c * jac.data
            data[self._diag] += 1.0
            mat = sparse.csc_matrix((data, jac.indices, jac.indptr), shape=jac.shape)
        else:
            mat = sparse.csc_matrix(sparse.identity(size) - c * jac)
        return splu(mat).solve

    def _dense(self, jac, c: float):
        """The dense factorisations: LAPACK's LU, or the kept Hessenberg form."""
        self.banded = False
        if self.method != "hessenberg":
            self.kind, self._hessenberg = "dense", None
            return _dense_lu(as_dense(jac), c)
        self.kind = "hessenberg"
        if self._hessenberg is None or self._hessenberg[0] is not jac:
            self._hessenberg = (jac, HessenbergForm(as_dense(jac)))
        return self._hessenberg[1].shifted(c)
