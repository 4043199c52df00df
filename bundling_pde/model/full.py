r"""The bundling model as a py-pde PDE: N filaments, each a pair of scalar fields.

For filament :math:`i` with in-plane position :math:`\mathbf{r}_i(s, t)` (units of
:math:`h_0`, arclength :math:`s \in [0, 1]`, time in units of :math:`T_b`), the paper's
Eq. ``Multi_general`` in the form of Eq. ``finalEq_components`` reads

.. math::
    \partial_t \mathbf{r}_i + \partial_s^4 \mathbf{r}_i = \sum_{j \ne i} \left[
        \frac{\mathrm{Bu}_j}{d_{ij}^2}\, \mathbf{e}_z \times (\mathbf{r}_i - \mathbf{r}_j)
        - \frac{\ln(\epsilon_h d_{ij})}{\ln \epsilon_a}\, \partial_s^4 \mathbf{r}_j
        + k\,\frac{q V(d_{ij})}{d_{ij}^2} (\mathbf{r}_i - \mathbf{r}_j) \right],

with :math:`d_{ij} = |\mathbf{r}_i - \mathbf{r}_j|`, clamped at :math:`s = 0`
(:math:`\mathbf{r} = \mathbf{r}_0`, :math:`\partial_s \mathbf{r} = 0` in the plane) and
free at :math:`s = 1` (:math:`\partial_s^2 \mathbf{r} = \partial_s^3 \mathbf{r} = 0`).
The state is a :class:`~pde.fields.FieldCollection` of :class:`~pde.fields.ScalarField`
on ``CartesianGrid([[0, 1]], n)`` with labels ``x1, y1, x2, y2, ...``.

.. autosummary::
   :nosignatures:

   BundlingPDE
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pde import FieldCollection
from scipy import sparse

from ..numerics.assembly import PatternAssembler
from . import interactions as ia
from .base import FilamentPDE
from .operators import clamped_free_operators
from .scene import Scene


class BundlingPDE(FilamentPDE):
    r"""N hydrodynamically coupled filaments, clamped and rotated at s = 0.

    .. math::
        \partial_t \mathbf{r}_i + \partial_s^4 \mathbf{r}_i = \sum_{j \ne i} \left[
            \frac{\mathrm{Bu}_j}{d_{ij}^2}\, \mathbf{e}_z \times
            (\mathbf{r}_i - \mathbf{r}_j)
            - \mathcal{L}(d_{ij})\, \partial_s^4 \mathbf{r}_j
            + g(d_{ij}) (\mathbf{r}_i - \mathbf{r}_j) \right]

    with the stokeslet coefficient :math:`\mathcal{L} = \ln(\epsilon_h d)/
    \ln\epsilon_a` and the repulsion factor :math:`g` of
    :mod:`bundling_pde.model.interactions`. Only the terms the scene switches on are
    evaluated: without repulsion or bending coupling those loops are skipped, in the
    numpy and the compiled path alike.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): filaments and parameters
        protocol (optional): Bundling numbers over time (see
            :class:`~bundling_pde.model.base.FilamentPDE`)
    """

    def __init__(self, scene: Scene, *, protocol=None):
        super().__init__(scene, protocol=protocol)
        nf = scene.num_filaments
        self._pairs = np.array(ia.pair_indices(nf), dtype=int).T.reshape(-1, 2)
        # scatter of pair terms onto filaments: rate[a] += X_k, rate[b] += Y_k
        self._onto_a = np.eye(nf)[:, self._pairs[:, 0]]  # (N, P)
        self._onto_b = np.eye(nf)[:, self._pairs[:, 1]]

    # -- state -----------------------------------------------------------------------
    def filament_positions(self, state: FieldCollection) -> np.ndarray:
        """Positions of all filaments as a new array of shape (N, 2, n)."""
        return np.array(state.data).reshape(self.scene.num_filaments, 2, -1)  # a copy

    # -- right-hand side -------------------------------------------------------------
    def rate_array(self, data: np.ndarray, t: float = 0) -> np.ndarray:
        """The numpy right-hand side on a raw state array (shape of ``state.data``).

        The pair terms are evaluated for all pairs a < b at once (arrays with a leading
        pair axis) and scattered onto the filaments."""
        scene = self.scene
        n = data.shape[-1]
        pos = data.reshape(scene.num_filaments, 2, n)
        d4r = clamped_free_operators(n).fourth_derivative(pos, scene.bases)
        if not len(self._pairs):
            return -d4r.reshape(data.shape)
        a, b = self._pairs.T
        bu = np.asarray(self.bundling_numbers(t), dtype=float)
        delta = pos[a] - pos[b]  # (P, 2, n)
        d2 = delta[:, 0] ** 2 + delta[:, 1] ** 2
        rot = ia.rotlet(delta, d2)
        on_a = rot * bu[b, None, None]  # rate[a] += on_a, rate[b] += on_b
        on_b = rot * -bu[a, None, None]
        if scene.bending_coupling:
            coeff = self._coupling(d2)[:, None, :]
            on_a -= coeff * d4r[b]
            on_b -= coeff * d4r[a]
        if self._rep_amp:
            force = ia.repulsion_factor(d2, self._rep_amp, self._rep_q)[:, None] * delta
            on_a += force
            on_b -= force
        rate = self._scatter(on_a, on_b) - d4r
        return rate.reshape(data.shape)

    def _coupling(self, d2: np.ndarray) -> np.ndarray:
        """Stokeslet coefficient of :mod:`bundling_pde.model.interactions` for squared
        distances `d2`."""
        return ia.stokeslet_coefficient(d2, self.scene.eps_a, self.scene.eps_h)

    def _scatter(self, on_a: np.ndarray, on_b: np.ndarray) -> np.ndarray:
        """Sum pair terms (P, ...) onto the filaments: (N, ...)."""
        shape = on_a.shape[1:]
        flat = self._onto_a @ on_a.reshape(len(on_a), -1)
        flat += self._onto_b @ on_b.reshape(len(on_b), -1)
        return flat.reshape((-1, *shape))

    def _rate_kernel(self):
        return _bundling_rate_kernel

    def _kernel_args(self, n: int) -> tuple:
        op = clamped_free_operators(n)
        scene = self.scene
        return (
            op.d4_bands,
            np.ascontiguousarray(scene.bases),
            math.log(scene.eps_a),
            math.log(scene.eps_h),
            scene.bending_coupling,
            float(self._rep_amp),
            float(self._rep_q),
        )

    # -- Jacobian --------------------------------------------------------------------
    def jacobian(self, state_data: np.ndarray, t: float = 0) -> sparse.csc_matrix:
        r"""Sparse Jacobian :math:`\partial \dot{\mathbf{r}} / \partial \mathbf{r}` of
        the flattened state (the ordering of ``state.data.ravel()``).

        Its values are computed for all pairs at once, in the order of the pattern of
        :meth:`_jacobian_pattern`, which is built once per grid."""
        scene = self.scene
        nf = scene.num_filaments
        n = np.asarray(state_data).shape[-1]
        pos = np.asarray(state_data).reshape(nf, 2, n)
        assembler, d4 = self._jacobian_pattern(n)
        vals = [np.tile(-d4.data, 2 * nf)]  # bending of every filament and component
        if len(self._pairs):
            a, b = self._pairs.T
            bu = np.asarray(self.bundling_numbers(t), dtype=float)
            delta = pos[a] - pos[b]
            d2 = delta[:, 0] ** 2 + delta[:, 1] ** 2
            rot = ia.rotlet_derivative(delta, d2)  # (P, 2, 2, n), wrt delta
            ka = rot * bu[b, None, None, None]  # of rate[a]
            kb = rot * -bu[a, None, None, None]  # of rate[b]
            if self._rep_amp:
                rep = ia.repulsion_derivative(delta, d2, self._rep_amp, self._rep_q)
                ka += rep
                kb -= rep
            if scene.bending_coupling:
                op = clamped_free_operators(n)
                d4r = op.fourth_derivative(pos, scene.bases)
                # the coefficient's gradient wrt delta is 2 delta dL/d(d2)
                dlog = (
                    2
                    * delta
                    * ia.stokeslet_coefficient_derivative(d2, scene.eps_a)[:, None]
                )
                ka -= d4r[b][:, :, None, :] * dlog[:, None, :, :]
                kb -= d4r[a][:, :, None, :] * dlog[:, None, :, :]
                coupling = -self._coupling(d2)[:, d4.row] * d4.data  # (P, nnz)
                vals.append(np.repeat(coupling, 4, axis=0).ravel())
            vals.append(np.stack([ka, -ka, kb, -kb], axis=1).ravel())
        return assembler.assemble(np.concatenate(vals))

    def _jacobian_pattern(self, n: int) -> tuple[PatternAssembler, sparse.coo_matrix]:
        """The Jacobian's pattern on `n` points and the fourth difference as triplets.

        Triplets in this order: bending of every filament and component; if the
        scene couples bending, for each pair (a, b) the blocks (a, b) and (b, a) of
        each component; for each pair the 2 x 2 point blocks (a, a), (a, b), (b, a),
        (b, b), components (x, x), (x, y), (y, x), (y, y)."""
        key = ("jacobian", n)
        if key not in self._cache:
            nf = self.scene.num_filaments
            d4 = clamped_free_operators(n).d4.tocoo()
            idx = np.arange(n)
            rows = [r * n + d4.row for r in range(2 * nf)]
            cols = [r * n + d4.col for r in range(2 * nf)]
            if self.scene.bending_coupling:
                for a, b in self._pairs:
                    for p, q in ((a, b), (b, a)):
                        for c in range(2):
                            rows.append((2 * p + c) * n + d4.row)
                            cols.append((2 * q + c) * n + d4.col)
            for a, b in self._pairs:
                for p, q in ((a, a), (a, b), (b, a), (b, b)):
                    for c1 in range(2):
                        for c2 in range(2):
                            rows.append((2 * p + c1) * n + idx)
                            cols.append((2 * q + c2) * n + idx)
            size = 2 * nf * n
            assembler = PatternAssembler(
                np.concatenate(rows), np.concatenate(cols), (size, size)
            )
            self._cache[key] = (assembler, d4)
        return self._cache[key]


@nb.njit(cache=True)
def _bundling_rate_kernel(
    data, out, bu, bands, bases, ln_eps_a, ln_eps_h, coupling, rep_amp, rep_q
):  # pragma: no cover - compiled
    nrow, n = data.shape
    nf = nrow // 2
    d4r = np.empty_like(data)
    for r in range(nrow):
        base = bases[r // 2, r % 2]
        for i in range(n):
            acc = 0.0
            for k in range(7):
                j = i + k - 3
                if 0 <= j < n:
                    acc += bands[i, k] * (data[r, j] - base)
            d4r[r, i] = acc
            out[r, i] = -acc
    rep_exp = -(rep_q + 2.0) / 2.0
    for a in range(nf):
        for b in range(a + 1, nf):
            for i in range(n):
                dx = data[2 * a, i] - data[2 * b, i]
                dy = data[2 * a + 1, i] - data[2 * b + 1, i]
                d2 = dx * dx + dy * dy
                out[2 * a, i] += -bu[b] * dy / d2
                out[2 * a + 1, i] += bu[b] * dx / d2
                out[2 * b, i] += bu[a] * dy / d2
                out[2 * b + 1, i] += -bu[a] * dx / d2
                if coupling:
                    coeff = ia.stokeslet_coefficient_ln(d2, ln_eps_a, ln_eps_h)
                    out[2 * a, i] -= coeff * d4r[2 * b, i]
                    out[2 * a + 1, i] -= coeff * d4r[2 * b + 1, i]
                    out[2 * b, i] -= coeff * d4r[2 * a, i]
                    out[2 * b + 1, i] -= coeff * d4r[2 * a + 1, i]
                if rep_amp > 0:
                    g = rep_amp * d2**rep_exp
                    out[2 * a, i] += g * dx
                    out[2 * a + 1, i] += g * dy
                    out[2 * b, i] -= g * dx
                    out[2 * b + 1, i] -= g * dy
