"""Fast assembly of sparse matrices whose pattern stays fixed between calls.

A Jacobian is assembled at every implicit step. Its sparsity pattern depends only on
the grid and the scene, so the mapping from (row, column, value) triplets to the
compressed storage is computed once and each assembly is a single weighted bincount.

.. autosummary::
   :nosignatures:

   PatternAssembler
"""

from __future__ import annotations

import numpy as np
from scipy import sparse


class PatternAssembler:
    """Assemble CSC matrices from triplets with a fixed (row, column) pattern.

    Args:
        rows (:class:`numpy.ndarray`): row index of every triplet
        cols (:class:`numpy.ndarray`): column index of every triplet
        shape (tuple): shape of the matrix

    Duplicate (row, column) pairs are summed, as in :class:`scipy.sparse.coo_matrix`.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        key = cols * shape[0] + rows  # column-major order, as CSC stores it
        unique, self._slot = np.unique(key, return_inverse=True)
        self.shape = shape
        self.nnz = len(unique)
        self._indices = (unique % shape[0]).astype(np.int32)
        counts = np.bincount(unique // shape[0], minlength=shape[1])
        self._indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self.size = len(rows)

    def assemble(self, values: np.ndarray) -> sparse.csc_matrix:
        """The matrix with `values` given in the order of the triplets."""
        if len(values) != self.size:
            raise ValueError(f"expected {self.size} values, got {len(values)}")
        data = np.bincount(self._slot, weights=values, minlength=self.nnz)
        return sparse.csc_matrix(
            (data, self._indices.copy(), self._indptr.copy()), shape=self.shape
        )
