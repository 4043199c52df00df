r"""Factorisation of the shifted Jacobian :math:`M = I - c J` of implicit steps.

Every implicit step of :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver` solves systems
with :math:`M = I - c\,J`, where :math:`J` is the PDE's sparse Jacobian. Its sparsity
pattern is fixed by the grid and the scene, so :class:`ShiftedFactorizer` analyses it
once and then, per step, only moves values:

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
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.linalg import lapack
from scipy.sparse.csgraph import reverse_cuthill_mckee
from scipy.sparse.linalg import splu

METHODS = ("auto", "banded", "splu")
"""tuple: the choices of ``ShiftedFactorizer(method=...)``"""


class ShiftedFactorizer:
    r"""Factorise :math:`I - c J` for Jacobians `J` that share one sparsity pattern.

    Args:
        method (str): ``"banded"`` (LAPACK banded LU after reverse Cuthill-McKee),
            ``"splu"`` (SuperLU), or ``"auto"``: banded when the bandwidth is small
        max_band (int): largest lower plus upper bandwidth ``"auto"`` treats as banded

    Calling the factorizer returns a function ``solve(b)`` for :math:`M x = b`.
    """

    def __init__(self, *, method: str = "auto", max_band: int = 160):
        if method not in METHODS:
            raise ValueError(f"linear_solver must be one of {METHODS}, got {method!r}")
        self.method = method
        self.max_band = max_band
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None
        self.banded = False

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

    def __call__(self, jac: sparse.spmatrix, c: float):
        """Factorise :math:`I - c\\,J`; returns ``solve(b)``."""
        if jac.format != "csc":
            jac = sparse.csc_matrix(jac)
        jac.sum_duplicates()  # canonical (sorted, no duplicates); no-op if already so
        if not self._same_pattern(jac):
            self._analyse(jac)
        size = jac.shape[0]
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
