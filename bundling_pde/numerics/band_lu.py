r"""LU with partial pivoting of band matrices, compiled (LAPACK's ``dgbtf2`` and
``dgbtrs`` in numba), for the compiled engine of the Rosenbrock-W solver
(:mod:`bundling_pde.numerics.compiled_rosenbrock`), which calls them from its numba
loop (LAPACK's own routines cannot be called from a loop cached on disk).

The matrix is stored column-major in band form: element (i, j) is
``lu[j, kl + ku + i - j]``, with `kl` extra superdiagonals for the fill-in of the
pivoting.

.. autosummary::
   :nosignatures:

   band_factor
   band_solve
   blocks_to_band
   shifted_band
"""

from __future__ import annotations

import numpy as np

from .jit_cache import cached_jit


@cached_jit
def band_factor(lu, piv, kl, ku):  # pragma: no cover - compiled
    """LU with partial pivoting of a band matrix, in place (LAPACK's ``dgbtf2``).

    Element (i, j) of the matrix is ``lu[j, kl + ku + i - j]`` (column-major band
    storage with `kl` extra superdiagonals for the fill-in). Returns 0, or ``j + 1``
    if the pivot of column j is zero."""
    m = lu.shape[0]
    kv = kl + ku
    ju = 0
    col = np.empty(kl + 1)
    for j in range(m):
        km = min(kl, m - 1 - j)
        jp, big = 0, abs(lu[j, kv])
        for k in range(1, km + 1):
            if abs(lu[j, kv + k]) > big:
                jp, big = k, abs(lu[j, kv + k])
        piv[j] = j + jp
        if big == 0.0:
            return j + 1
        ju = max(ju, min(j + ku + jp, m - 1))
        if jp:
            for c in range(j, ju + 1):
                a, b = kv + j - c, kv + j + jp - c
                lu[c, a], lu[c, b] = lu[c, b], lu[c, a]
        inv = 1.0 / lu[j, kv]
        for k in range(1, km + 1):
            lu[j, kv + k] *= inv
            col[k] = lu[j, kv + k]  # a copy: the update below reads no aliased row
        for c in range(j + 1, ju + 1):
            row = lu[c]
            off = kv + j - c
            u = row[off]
            if u != 0.0:
                for k in range(1, km + 1):
                    row[off + k] -= col[k] * u
    return 0


@cached_jit
def band_solve(lu, piv, kl, ku, b):  # pragma: no cover - compiled
    """Solve with the factors of :func:`band_factor`, `b` overwritten by x."""
    m = lu.shape[0]
    kv = kl + ku
    for j in range(m - 1):
        p = piv[j]
        if p != j:
            b[p], b[j] = b[j], b[p]
        bj = b[j]
        if bj != 0.0:
            for k in range(1, min(kl, m - 1 - j) + 1):
                b[j + k] -= lu[j, kv + k] * bj
    for c in range(m - 1, -1, -1):
        b[c] /= lu[c, kv]
        bc = b[c]
        if bc != 0.0:
            for i in range(max(0, c - kv), c):
                b[i] -= lu[c, kv + i - c] * bc


@cached_jit
def blocks_to_band(blocks, jband, kl, ku):  # pragma: no cover - compiled
    """The point blocks (n, 7, R, R) of a Jacobian (see
    :mod:`bundling_pde.model.jacobian_kernels`) into the band storage of
    :func:`band_factor` for the point-major order (unknown i R + r). Every call
    writes the same slots (the rest of `jband` keeps its zeros), each column of the
    band in order of its rows."""
    n, _, rows, _ = blocks.shape
    kv = kl + ku
    for i in range(n):
        for k in range(7):
            j = i + k - 3
            if 0 <= j < n:
                for q in range(rows):
                    col = jband[j * rows + q]
                    for r in range(rows):
                        d = (i - j) * rows + r - q
                        if -ku <= d <= kl:
                            col[kv + d] = blocks[i, k, r, q]


@cached_jit
def shifted_band(lu, jband, kv, c):  # pragma: no cover - compiled
    r""":math:`I - c J` into `lu` from the band of `J` (diagonal in column `kv`)."""
    for p in range(lu.shape[0]):
        for d in range(lu.shape[1]):
            lu[p, d] = -c * jband[p, d]
        lu[p, kv] += 1.0
