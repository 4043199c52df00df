r"""The nonlocal bundling model: rotlet and stokeslet line integrals over each filament.

The paper's PDE (Eq. ``finalEq_components``) is the double limit
:math:`\epsilon_a \to 0`, :math:`\epsilon_h \to 0` of resistive-force theory (Eq.
``fh_nd``) with the flows of the other filaments given by the line integrals of Eq.
``eq:integrals``. This module keeps the integrals.

**Derivation.** In-plane positions :math:`\mathbf{r}` are in units of :math:`h_0`,
arclength :math:`s` in units of :math:`L`; in units of :math:`L` the position of filament
:math:`i` is :math:`(\epsilon_h \mathbf{r}_i(s), s)` (Eq. ``position``). The separation of
the point :math:`s` of filament :math:`i` from the point :math:`s'` of filament :math:`j` is

.. math::
    \mathbf{R}(s, s') = (\epsilon_h \mathbf{d}(s, s'),\ \Delta), \quad
    \mathbf{d}(s, s') = \mathbf{r}_i(s) - \mathbf{r}_j(s'), \quad \Delta = s - s', \quad
    R^2 = \Delta^2 + \epsilon_h^2 |\mathbf{d}|^2 .

With the tangent of :math:`j` taken as :math:`\mathbf{e}_z` (the order the paper keeps),
:math:`\mathbf{e}_z \times \mathbf{R} = \epsilon_h\, \mathbf{e}_z \times \mathbf{d}`. The
in-plane equation in units of :math:`L` is :math:`\epsilon_h(\partial_t \mathbf{r}_i +
\partial_s^4 \mathbf{r}_i) = \bar{\mathbf v}`, so a velocity :math:`\bar{\mathbf v}` of Eq.
``eq:integrals`` enters the rate in units of :math:`h_0` as :math:`\bar{\mathbf v} /
\epsilon_h`. With :math:`\epsilon_a^2 \omega_j = \mathrm{Bu}_j \epsilon_h^2` (Eq.
``eq:Bu``) the rotlet term becomes

.. math::
    \mathbf{v}_M(s) = \mathrm{Bu}_j \frac{\epsilon_h^2}{2} \int_0^1
        \frac{\mathbf{e}_z \times \mathbf{d}(s, s')}{R(s, s')^3}\, ds' .

The force filament :math:`j` exerts on the fluid is minus the hydrodynamic force on it,
which by its force balance is the elastic force :math:`\bar{\mathbf f}_e = -\partial_s^4
\bar{\mathbf r}_j` (Eq. ``fe_nd``; in-plane, in units of :math:`L`:
:math:`-\epsilon_h \partial_s^4 \mathbf{r}_j`). With :math:`\mathbf{F}_j(s') =
-\partial_s^4 \mathbf{r}_j(s')` (units of :math:`h_0`), the in-plane part of
:math:`(\mathsf I/R + \mathbf R \mathbf R/R^3) \cdot (\epsilon_h \mathbf F_j, 0)`, divided
by :math:`\epsilon_h`, is

.. math::
    \mathbf{v}_F(s) = \frac{1}{2 \ln(1/\epsilon_a)} \int_0^1 \left[
        \frac{\mathbf{F}_j(s')}{R} + \epsilon_h^2 \frac{\mathbf{d}\,(\mathbf{d} \cdot
        \mathbf{F}_j(s'))}{R^3} \right] ds' .

The repulsion stays pointwise, the ends clamped-free, the self-drag resistive-force
theory: :math:`\partial_t \mathbf r_i + \partial_s^4 \mathbf r_i = \sum_{j \ne i}
(\mathbf v_M + \mathbf v_F + \text{repulsion})`.

**Straight-line part.** Freezing :math:`\mathbf{d}(s, s') \to \mathbf{d}_0 = \mathbf{d}(s,
s)` and :math:`\mathbf F_j(s') \to \mathbf F_0 = \mathbf F_j(s)`, with :math:`a =
\epsilon_h |\mathbf d_0|`, :math:`u = 1 - s`, the integrals over the finite filament are

.. math::
    S_3 = \int_0^1 \frac{ds'}{(\Delta^2 + a^2)^{3/2}} = \frac{1}{a^2} \left[
        \frac{u}{\sqrt{u^2 + a^2}} + \frac{s}{\sqrt{s^2 + a^2}} \right], \qquad
    S_1 = \int_0^1 \frac{ds'}{\sqrt{\Delta^2 + a^2}} = \operatorname{asinh}\frac{u}{a}
        + \operatorname{asinh}\frac{s}{a},

so that the straight-line ("finite-length") model is

.. math::
    \mathbf v_M^0 = \mathrm{Bu}_j \frac{\epsilon_h^2}{2} S_3\, \mathbf e_z \times
        \mathbf d_0, \qquad
    \mathbf v_F^0 = \frac{1}{2 \ln(1/\epsilon_a)} \left[ S_1 \mathbf F_0
        + \epsilon_h^2 S_3\, \mathbf d_0 (\mathbf d_0 \cdot \mathbf F_0) \right] .

Far from the ends (:math:`s, u \gg a`), :math:`S_3 \to 2/a^2` and :math:`S_1 \to 2\ln(1/a)
+ \ln(4 s u)`, and :math:`\epsilon_h^2 S_3\, \mathbf d_0 \mathbf d_0 \to 2 \hat{\mathbf
d}_0 \hat{\mathbf d}_0`. Keeping only :math:`S_3 = 2/a^2`, :math:`S_1 = 2 \ln(1/a)` and
dropping the dyadic term gives the local model exactly,
:math:`\mathrm{Bu}_j \mathbf e_z \times \mathbf d_0 / d_0^2 - \mathcal L\,
\partial_s^4 \mathbf r_j` with :math:`\mathcal L = \ln(\epsilon_h d_0)/\ln\epsilon_a`:
these are the "local forms" of the two kernels. The terms dropped are the end
cut-off of the rotlet (:math:`S_3` falls from :math:`2/a^2` to :math:`1/a^2` within about
:math:`a` of each end), and in the stokeslet :math:`[\ln(4 s u)\,\mathbf F_0 + 2 \hat{\mathbf
d}_0 (\hat{\mathbf d}_0 \cdot \mathbf F_0)] / (2 \ln(1/\epsilon_a))`, which vanish as
:math:`\epsilon_a \to 0` at fixed :math:`\epsilon_h`, not as :math:`\epsilon_h \to 0`.

**Quadrature.** For each target :math:`s_k` the nonlocal integral is the analytic
straight-line part plus the remainder :math:`\int_0^1 [K(s_k, s') - K_0(s_k, s')] ds'`,
integrated by Gauss-Legendre panels (``order`` nodes each) graded geometrically toward
:math:`s_k`: a central panel :math:`|\Delta| \le a/2`, then panels whose length equals
their distance from :math:`s_k`, all capped at ``max_panel`` grid spacings (so that the
interpolated densities are resolved too). The panels are
symmetric about :math:`s_k` (except where an end clips them), so the odd first-order
Taylor term of the remainder cancels. :math:`\mathbf r_j` and :math:`\mathbf F_j =
-D_4 (\mathbf r_j - \mathbf r_{j,0})` are interpolated between grid points by local
Lagrange polynomials of degree five.

**Jacobian.** Analytic for fixed quadrature nodes: the derivatives of the kernels with
respect to :math:`\mathbf r_i(s_k)` and to the interpolated :math:`\mathbf r_j(s')`, plus
the stokeslet's linear part :math:`W_{ij} (-D_4)`, with :math:`W_{ij}` its quadrature
weight matrix. The pair blocks are dense.

.. autosummary::
   :nosignatures:

   NonlocalPDE
   pair_flow
   KERNEL_MODES
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba as nb
import numpy as np
from scipy import sparse

from ..numerics.validate import positive
from .full import BundlingPDE
from .operators import clamped_free_operators
from .scene import Scene

KERNEL_MODES = {"off": 0, "local": 1, "straight": 2, "nonlocal": 3}
"""dict: forms of each kernel: ``local`` (the paper's PDE), ``straight`` (the
finite-length straight-line integrals, O(N n)), ``nonlocal`` (the full integral)"""

MIN_HALF_PANEL = 1e-13
"""float: narrowest half-width of the central quadrature panel, about 450 units of
round-off of s in [0, 1]; the panels then number at most about 2 log2(max_panel/n /
1e-13) + 2 n/max_panel, within the kernel's arrays"""

MODEL_KERNELS = {
    "local": ("local", "local"),
    "nonlocal": ("nonlocal", "nonlocal"),
    "rotlet": ("nonlocal", "local"),
    "stokeslet": ("local", "nonlocal"),
    "straight": ("straight", "straight"),
}
"""dict: scene ``[hydrodynamics] model`` -> (rotlet form, stokeslet form)"""


def pair_flow(
    pos_i: np.ndarray,
    pos_j: np.ndarray,
    force_j: np.ndarray,
    bundling_number: float,
    eps_a: float,
    eps_h: float,
    *,
    rotlet: str = "nonlocal",
    stokeslet: str = "nonlocal",
    order: int = 8,
    max_panel: float = 4.0,
) -> np.ndarray:
    r"""The flow :math:`\mathbf v_M + \mathbf v_F` of filament j at the grid points of
    filament i (units of :math:`h_0/T_b`), for given positions (2, n) and force
    density :math:`\mathbf F_j` (2, n) on the cell-centred grid.

    Args:
        pos_i, pos_j (:class:`numpy.ndarray`): positions, shape (2, n), units of h0
        force_j (:class:`numpy.ndarray`): force density on the fluid, shape (2, n)
        bundling_number (float): :math:`\mathrm{Bu}_j`
        eps_a, eps_h (float): slenderness and spacing over length
        rotlet, stokeslet (str): forms of the kernels (:data:`KERNEL_MODES`)
        order (int): Gauss-Legendre nodes per panel
        max_panel (float): largest panel length in grid spacings
    """
    pos_i = np.ascontiguousarray(pos_i, dtype=float)
    pos_j = np.ascontiguousarray(pos_j, dtype=float)
    force_j = np.ascontiguousarray(force_j, dtype=float)
    n = pos_i.shape[-1]
    out = np.zeros((2, n))
    xg, wg = np.polynomial.legendre.leggauss(int(order))
    dummy3, dummy4 = np.zeros((1, 2, 2)), np.zeros((1, 1, 1, 1))
    _pair_kernel(
        pos_i,
        pos_j,
        force_j,
        (np.arange(n) + 0.5) / n,
        float(bundling_number),
        float(eps_h),
        1.0 / (2.0 * math.log(1.0 / eps_a)),
        KERNEL_MODES[rotlet],
        KERNEL_MODES[stokeslet],
        xg,
        wg,
        float(max_panel) / n,
        False,
        out,
        dummy3,
        dummy4,
        dummy4,
    )
    return out


class NonlocalPDE(BundlingPDE):
    r"""The bundling model with the rotlet and stokeslet line integrals.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): filaments and parameters
        rotlet (str): form of the rotlet kernel, one of :data:`KERNEL_MODES`; default
            from the scene's ``hydrodynamics_model`` (see :data:`MODEL_KERNELS`)
        stokeslet (str): form of the stokeslet kernel (``off`` if the scene has no
            bending coupling)
        order (int): Gauss-Legendre nodes per panel
        max_panel (float): largest panel length in grid spacings
    """

    def __init__(
        self,
        scene: Scene,
        *,
        rotlet: str | None = None,
        stokeslet: str | None = None,
        order: int = 8,
        max_panel: float = 4.0,
    ):
        super().__init__(scene)
        model = getattr(scene, "hydrodynamics_model", "nonlocal")
        if model == "local":
            model = "nonlocal"
        rot_default, stk_default = MODEL_KERNELS[model]
        rotlet = rot_default if rotlet is None else rotlet
        stokeslet = stk_default if stokeslet is None else stokeslet
        for name, value in (("rotlet", rotlet), ("stokeslet", stokeslet)):
            if value not in KERNEL_MODES:
                raise ValueError(
                    f"{name} must be one of {sorted(KERNEL_MODES)}, got {value!r}"
                )
        if not scene.bending_coupling:
            stokeslet = "off"
        if int(order) != order or not 2 <= order <= 32:
            raise ValueError(f"order must be an integer in [2, 32], got {order}")
        positive("max_panel", max_panel)
        self.rotlet = rotlet
        self.stokeslet = stokeslet
        self.order = int(order)
        self.max_panel = float(max_panel)
        self._gl = np.polynomial.legendre.leggauss(self.order)

    # -- the pair integrals -------------------------------------------------------------
    def _pair_terms(self, pos, force, bu, *, jac: bool):
        """Run the kernel over every ordered pair (i, j), i != j.

        Returns the hydrodynamic rate (N, 2, n) and, with `jac`, lists of blocks."""
        nf, _, n = pos.shape
        s_grid = (np.arange(n) + 0.5) / n
        scene = self.scene
        rate = np.zeros_like(pos)
        c_stk = 1.0 / (2.0 * math.log(1.0 / scene.eps_a))
        rot_mode = KERNEL_MODES[self.rotlet]
        stk_mode = KERNEL_MODES[self.stokeslet]
        xg, wg = self._gl
        blocks = []
        for i in range(nf):
            for j in range(nf):
                if i == j:
                    continue
                if jac:
                    jgi = np.zeros((n, 2, 2))
                    jgj = np.zeros((2, n, 2, n))
                    jw = np.zeros((2, n, 2, n))
                else:
                    jgi = np.zeros((1, 2, 2))
                    jgj = jw = np.zeros((1, 1, 1, 1))
                _pair_kernel(
                    pos[i],
                    pos[j],
                    force[j],
                    s_grid,
                    float(bu[j]),
                    scene.eps_h,
                    c_stk,
                    rot_mode if bu[j] != 0 else 0,  # no rotlet of a still filament
                    stk_mode,
                    xg,
                    wg,
                    self.max_panel / n,
                    jac,
                    rate[i],
                    jgi,
                    jgj,
                    jw,
                )
                if jac:
                    blocks.append((i, j, jgi, jgj, jw))
        return rate, blocks

    def rate_array(self, data: np.ndarray, t: float = 0) -> np.ndarray:
        """The right-hand side on a raw state array (shape of ``state.data``)."""
        scene = self.scene
        n = data.shape[-1]
        pos = np.ascontiguousarray(data, dtype=float).reshape(scene.num_filaments, 2, n)
        d4r = clamped_free_operators(n).fourth_derivative(pos, scene.bases)
        rate = -d4r
        if len(self._pairs):
            bu = np.asarray(self.bundling_numbers(t), dtype=float)
            hydro, _ = self._pair_terms(pos, np.ascontiguousarray(-d4r), bu, jac=False)
            rate = rate + hydro
            if self._rep_amp:
                rate = rate + self._repulsion(pos)
        return rate.reshape(data.shape)

    def _repulsion(self, pos: np.ndarray) -> np.ndarray:
        from . import interactions as ia

        a, b = self._pairs.T
        delta = pos[a] - pos[b]
        d2 = delta[:, 0] ** 2 + delta[:, 1] ** 2
        force = ia.repulsion_factor(d2, self._rep_amp, self._rep_q)[:, None] * delta
        return self._scatter(force, -force)

    def hydrodynamic_rate(self, data: np.ndarray, t: float = 0) -> np.ndarray:
        """Only the rotlet and stokeslet terms (shape (N, 2, n)), for diagnostics."""
        scene = self.scene
        n = data.shape[-1]
        pos = np.ascontiguousarray(data, dtype=float).reshape(scene.num_filaments, 2, n)
        d4r = clamped_free_operators(n).fourth_derivative(pos, scene.bases)
        bu = np.asarray(self.bundling_numbers(t), dtype=float)
        return self._pair_terms(pos, np.ascontiguousarray(-d4r), bu, jac=False)[0]

    def make_evolution_rate(self, state, backend) -> Callable:
        """Not offered: the pair integrals are compiled kernels called from numpy, so
        use the numpy backend (the default of :func:`~bundling_pde.solve.scene.solve_scene`).

        Raises:
            NotImplementedError: always
        """
        raise NotImplementedError(
            "the nonlocal model runs on the numpy backend (its integrals are compiled)"
        )

    # -- Jacobian -----------------------------------------------------------------------
    def jacobian(self, state_data: np.ndarray, t: float = 0) -> sparse.csc_matrix:
        r"""Jacobian :math:`\partial \dot{\mathbf r} / \partial \mathbf r` of the
        flattened state (the ordering of ``state.data.ravel()``). With a nonlocal kernel
        the pair blocks are dense, so with two or more filaments it is stored as a full
        matrix; the local and straight-line forms keep the seven bands of the fourth
        difference in every block. The pattern is fixed, so that factorisers analysing
        it once see the same one every step."""
        scene = self.scene
        nf = scene.num_filaments
        data = np.asarray(state_data, dtype=float)
        n = data.shape[-1]
        pos = np.ascontiguousarray(data).reshape(nf, 2, n)
        op = clamped_free_operators(n)
        d4 = op.d4.toarray()
        d4t = sparse.csr_matrix(op.d4.T)
        d4r = op.fourth_derivative(pos, scene.bases)
        size = 2 * nf * n
        if not len(self._pairs):
            return sparse.csc_matrix(sparse.kron(sparse.identity(2 * nf), -op.d4))
        full = np.zeros((size, size))
        idx = np.arange(n)

        def block(p, c, q, c2):  # rows of (filament p, component c), cols of (q, c2)
            return slice((2 * p + c) * n, (2 * p + c + 1) * n), slice(
                (2 * q + c2) * n, (2 * q + c2 + 1) * n
            )

        def add_diag(p, c, q, c2, values):
            full[(2 * p + c) * n + idx, (2 * q + c2) * n + idx] += values

        for i in range(nf):
            for c in range(2):
                full[block(i, c, i, c)] -= d4
        bu = np.asarray(self.bundling_numbers(t), dtype=float)
        _, blocks = self._pair_terms(pos, np.ascontiguousarray(-d4r), bu, jac=True)
        for i, j, jgi, jgj, jw in blocks:
            for c in range(2):
                for c2 in range(2):
                    add_diag(i, c, i, c2, jgi[:, c, c2])
                    # W (-D4) through the sparse transpose (dense BLAS is slow here)
                    w_d4 = d4t @ np.ascontiguousarray(jw[c, :, c2, :].T)
                    full[block(i, c, j, c2)] += jgj[c, :, c2, :] - w_d4.T
        if self._rep_amp:
            from . import interactions as ia

            a, b = self._pairs.T
            delta = pos[a] - pos[b]
            d2 = delta[:, 0] ** 2 + delta[:, 1] ** 2
            rep = ia.repulsion_derivative(delta, d2, self._rep_amp, self._rep_q)
            for k, (pa, pb) in enumerate(self._pairs):
                for c in range(2):
                    for c2 in range(2):
                        g = rep[k, c, c2]
                        add_diag(pa, c, pa, c2, g)
                        add_diag(pa, c, pb, c2, -g)
                        add_diag(pb, c, pb, c2, g)
                        add_diag(pb, c, pa, c2, -g)
        if "nonlocal" not in (self.rotlet, self.stokeslet):
            # local and straight-line forms couple only the fourth difference's bands
            rows, cols = self._banded_pattern(nf, n)
            return sparse.csc_matrix(
                (full[rows, cols], (rows, cols)), shape=(size, size)
            )
        # every filament is coupled to every other: the pattern is the full matrix
        indptr = np.arange(0, size * size + 1, size)
        indices = np.tile(np.arange(size), size)
        return sparse.csc_matrix(
            (full.ravel(order="F"), indices, indptr), shape=(size, size)
        )

    def _banded_pattern(self, nf: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows and columns of every entry within three points of the diagonal of
        every (filament, component) block."""
        key = ("banded-pattern", nf, n)
        if key not in self._cache:
            idx = np.arange(n)
            band = np.abs(idx[:, None] - idx[None, :]) <= 3
            mask = np.kron(np.ones((2 * nf, 2 * nf), dtype=bool), band)
            self._cache[key] = np.nonzero(mask)
        return self._cache[key]

    # -- diagnostics --------------------------------------------------------------------
    def local_model_error(self, data: np.ndarray, *, newton: bool = True) -> dict:
        r"""How far the local model is from this one at a state of the local model.

        ``rate_difference``: max |f_this - f_local| over max |f_local hydrodynamic
        terms|; ``state_shift``: one Newton step :math:`\delta = -J^{-1} f(\mathbf r)`
        of this model from `data`, as max |delta| over max |r - r_0|;
        ``tip_shift``: max |delta| at the tips in units of h0. For a steady state of
        the local model, the last two estimate its error to first order.
        """
        from scipy.sparse.linalg import spsolve

        scene = self.scene
        data = np.asarray(data, dtype=float)
        n = data.shape[-1]
        local = BundlingPDE(scene)
        f_loc = local.rate_array(data)
        f_nl = self.rate_array(data)
        pos = data.reshape(scene.num_filaments, 2, n)
        d4r = clamped_free_operators(n).fourth_derivative(pos, scene.bases)
        hydro_loc = f_loc.reshape(pos.shape) + d4r
        scale = max(float(np.abs(hydro_loc).max()), 1e-300)
        out = {
            "model": f"rotlet={self.rotlet}, stokeslet={self.stokeslet}",
            "rate_difference": float(np.abs(f_nl - f_loc).max()) / scale,
        }
        if not newton:
            return out
        delta = spsolve(self.jacobian(data), -f_nl.reshape(-1)).reshape(pos.shape)
        disp = max(float(np.abs(pos - scene.bases[:, :, None]).max()), 1e-300)
        tips = clamped_free_operators(n).tip_value(delta)
        out["state_shift"] = float(np.abs(delta).max()) / disp
        out["tip_shift"] = float(np.abs(tips).max())
        return out


@nb.njit(cache=True)
def _lagrange6(sp, n, w):  # pragma: no cover - compiled
    """First index m0 and weights w[0:6] of the degree-5 interpolant at `sp` from the
    cell-centred values m0..m0+5."""
    x = sp * n - 0.5
    m0 = int(math.floor(x)) - 2
    if m0 < 0:
        m0 = 0
    if m0 > n - 6:
        m0 = n - 6
    t = x - m0
    for ll in range(6):
        v = 1.0
        for k in range(6):
            if k != ll:
                v *= (t - k) / (ll - k)
        w[ll] = v
    return m0


@nb.njit(cache=True)
def _pair_kernel(
    pi,
    pj,
    fj,
    s_grid,
    bu,
    eh,
    c_stk,
    rot_mode,
    stk_mode,
    xg,
    wg,
    max_len,
    want_jac,
    rate,
    jgi,
    jgj,
    jw,
):  # pragma: no cover - compiled
    """Add the flow of filament j at the grid points of filament i to `rate` (2, n),
    and with `want_jac` the derivatives: `jgi[k]` wrt r_i(s_k), `jgj[c, k, c2, m]` wrt
    r_j[c2, m] (geometry) and `jw[c, k, c2, m]` wrt F_j[c2, m]."""
    n = s_grid.shape[0]
    e2 = eh * eh
    bfac = bu * e2 / 2.0
    cw = np.empty(6)
    order = xg.shape[0]
    # panel end points, reused per target
    size = int(2.0 / max_len) + 256
    lo = np.empty(size)
    hi = np.empty(size)
    for k in range(n):
        s = s_grid[k]
        u = 1.0 - s
        d0x = pi[0, k] - pj[0, k]
        d0y = pi[1, k] - pj[1, k]
        dd0 = d0x * d0x + d0y * d0y
        a = eh * math.sqrt(dd0)
        a2 = a * a
        f0x = fj[0, k]
        f0y = fj[1, k]
        # finite-length straight-line integrals and their a-derivatives
        gu = u / math.sqrt(u * u + a2)
        gs = s / math.sqrt(s * s + a2)
        s3f = (gu + gs) / a2
        hu = u / (u * u + a2) ** 1.5
        hs = s / (s * s + a2) ** 1.5
        ds3f = -2.0 * s3f / a - (hu + hs) / a
        # ---- rotlet straight part
        if rot_mode > 0:
            if rot_mode == 1:
                s3 = 2.0 / a2
                ds3 = -4.0 / (a2 * a)
            else:
                s3 = s3f
                ds3 = ds3f
            jdx = -d0y
            jdy = d0x
            rate[0, k] += bfac * s3 * jdx
            rate[1, k] += bfac * s3 * jdy
            if want_jac:
                # M = B [S3 J + dS3 (J d0)(e2 d0^T)/a]
                g = bfac * ds3 * e2 / a
                m00 = g * jdx * d0x
                m01 = -bfac * s3 + g * jdx * d0y
                m10 = bfac * s3 + g * jdy * d0x
                m11 = g * jdy * d0y
                jgi[k, 0, 0] += m00
                jgi[k, 0, 1] += m01
                jgi[k, 1, 0] += m10
                jgi[k, 1, 1] += m11
                jgj[0, k, 0, k] -= m00
                jgj[0, k, 1, k] -= m01
                jgj[1, k, 0, k] -= m10
                jgj[1, k, 1, k] -= m11
        # ---- stokeslet straight part
        if stk_mode > 0:
            if stk_mode == 1:
                s1 = -2.0 * math.log(a)
                ds1 = -2.0 / a
                s3d = 0.0
                ds3d = 0.0
            else:
                s1 = math.asinh(u / a) + math.asinh(s / a)
                ds1 = -a * s3f
                s3d = s3f
                ds3d = ds3f
            dotf = d0x * f0x + d0y * f0y
            rate[0, k] += c_stk * (s1 * f0x + e2 * s3d * d0x * dotf)
            rate[1, k] += c_stk * (s1 * f0y + e2 * s3d * d0y * dotf)
            if want_jac:
                # wrt d0: C[F0 dS1 e2 d0^T/a + e2 S3 ((d0.F0) I + d0 F0^T)
                #          + e2 d0 (d0.F0) dS3 e2 d0^T / a]
                q1 = c_stk * ds1 * e2 / a
                q2 = c_stk * e2 * s3d
                q3 = c_stk * e2 * dotf * ds3d * e2 / a
                n00 = q1 * f0x * d0x + q2 * (dotf + d0x * f0x) + q3 * d0x * d0x
                n01 = q1 * f0x * d0y + q2 * (d0x * f0y) + q3 * d0x * d0y
                n10 = q1 * f0y * d0x + q2 * (d0y * f0x) + q3 * d0y * d0x
                n11 = q1 * f0y * d0y + q2 * (dotf + d0y * f0y) + q3 * d0y * d0y
                jgi[k, 0, 0] += n00
                jgi[k, 0, 1] += n01
                jgi[k, 1, 0] += n10
                jgi[k, 1, 1] += n11
                jgj[0, k, 0, k] -= n00
                jgj[0, k, 1, k] -= n01
                jgj[1, k, 0, k] -= n10
                jgj[1, k, 1, k] -= n11
                # wrt F0: C [S1 I + e2 S3 d0 d0^T]
                jw[0, k, 0, k] += c_stk * (s1 + e2 * s3d * d0x * d0x)
                jw[0, k, 1, k] += c_stk * e2 * s3d * d0x * d0y
                jw[1, k, 0, k] += c_stk * e2 * s3d * d0y * d0x
                jw[1, k, 1, k] += c_stk * (s1 + e2 * s3d * d0y * d0y)
        rot_nl = rot_mode == 3
        stk_nl = stk_mode == 3
        if not (rot_nl or stk_nl):
            continue
        # ---- panels graded toward s: central |D| <= a/2, then length = distance
        npan = 0
        # at least MIN_HALF_PANEL: a narrower panel would not move s + c0 off s in
        # double precision, and the panels would never grow (an endless loop
        # writing past lo/hi when two points coincide, a -> 0)
        c0 = max(min(0.5 * a, 0.5 * max_len), MIN_HALF_PANEL)
        lo[npan] = max(0.0, s - c0)
        hi[npan] = min(1.0, s + c0)
        npan += 1
        start = s + c0
        while start < 1.0:
            length = min(start - s, max_len)
            end = min(start + length, 1.0)
            lo[npan] = start
            hi[npan] = end
            npan += 1
            start = end
        start = s - c0
        while start > 0.0:
            length = min(s - start, max_len)
            end = max(start - length, 0.0)
            lo[npan] = end
            hi[npan] = start
            npan += 1
            start = end
        for p in range(npan):
            half = 0.5 * (hi[p] - lo[p])
            if half <= 0.0:
                continue
            mid = 0.5 * (hi[p] + lo[p])
            for q in range(order):
                sp = mid + half * xg[q]
                wq = half * wg[q]
                m0 = _lagrange6(sp, n, cw)
                qx = 0.0
                qy = 0.0
                gx = 0.0
                gy = 0.0
                for ll in range(6):
                    qx += cw[ll] * pj[0, m0 + ll]
                    qy += cw[ll] * pj[1, m0 + ll]
                    gx += cw[ll] * fj[0, m0 + ll]
                    gy += cw[ll] * fj[1, m0 + ll]
                dx = pi[0, k] - qx
                dy = pi[1, k] - qy
                dl = s - sp
                r2 = dl * dl + e2 * (dx * dx + dy * dy)
                r0s = dl * dl + a2
                ir = 1.0 / math.sqrt(r2)
                ir3 = ir * ir * ir
                ir0 = 1.0 / math.sqrt(r0s)
                ir03 = ir0 * ir0 * ir0
                # geometry derivative of the node (M), and of the subtracted part (M0)
                mm00 = 0.0
                mm01 = 0.0
                mm10 = 0.0
                mm11 = 0.0
                z00 = 0.0
                z01 = 0.0
                z10 = 0.0
                z11 = 0.0
                if rot_nl:
                    rate[0, k] += wq * bfac * (-dy * ir3 + d0y * ir03)
                    rate[1, k] += wq * bfac * (dx * ir3 - d0x * ir03)
                    if want_jac:
                        # M(d) = J/R^3 - 3 e2 (J d) d^T / R^5
                        ir5 = ir3 * ir * ir
                        ir05 = ir03 * ir0 * ir0
                        g = wq * bfac
                        t5 = 3.0 * e2 * ir5
                        mm00 += g * (t5 * dy * dx)
                        mm01 += g * (-ir3 + t5 * dy * dy)
                        mm10 += g * (ir3 - t5 * dx * dx)
                        mm11 += g * (-t5 * dx * dy)
                        t05 = 3.0 * e2 * ir05
                        z00 += g * (t05 * d0y * d0x)
                        z01 += g * (-ir03 + t05 * d0y * d0y)
                        z10 += g * (ir03 - t05 * d0x * d0x)
                        z11 += g * (-t05 * d0x * d0y)
                if stk_nl:
                    dg = dx * gx + dy * gy
                    d0f = d0x * f0x + d0y * f0y
                    rate[0, k] += (
                        wq
                        * c_stk
                        * (
                            gx * ir
                            + e2 * dx * dg * ir3
                            - f0x * ir0
                            - e2 * d0x * d0f * ir03
                        )
                    )
                    rate[1, k] += (
                        wq
                        * c_stk
                        * (
                            gy * ir
                            + e2 * dy * dg * ir3
                            - f0y * ir0
                            - e2 * d0y * d0f * ir03
                        )
                    )
                    if want_jac:
                        # N(d, G) = -e2 G d^T/R^3 + e2 ((d.G) I + d G^T)/R^3
                        #           - 3 e2^2 d (d.G) d^T / R^5
                        g = wq * c_stk
                        ir5 = ir3 * ir * ir
                        ir05 = ir03 * ir0 * ir0
                        t5 = 3.0 * e2 * e2 * dg * ir5
                        mm00 += g * (
                            -e2 * gx * dx * ir3
                            + e2 * (dg + dx * gx) * ir3
                            - t5 * dx * dx
                        )
                        mm01 += g * (
                            -e2 * gx * dy * ir3 + e2 * (dx * gy) * ir3 - t5 * dx * dy
                        )
                        mm10 += g * (
                            -e2 * gy * dx * ir3 + e2 * (dy * gx) * ir3 - t5 * dy * dx
                        )
                        mm11 += g * (
                            -e2 * gy * dy * ir3
                            + e2 * (dg + dy * gy) * ir3
                            - t5 * dy * dy
                        )
                        t05 = 3.0 * e2 * e2 * d0f * ir05
                        z00 += g * (
                            -e2 * f0x * d0x * ir03
                            + e2 * (d0f + d0x * f0x) * ir03
                            - t05 * d0x * d0x
                        )
                        z01 += g * (
                            -e2 * f0x * d0y * ir03
                            + e2 * (d0x * f0y) * ir03
                            - t05 * d0x * d0y
                        )
                        z10 += g * (
                            -e2 * f0y * d0x * ir03
                            + e2 * (d0y * f0x) * ir03
                            - t05 * d0y * d0x
                        )
                        z11 += g * (
                            -e2 * f0y * d0y * ir03
                            + e2 * (d0f + d0y * f0y) * ir03
                            - t05 * d0y * d0y
                        )
                        # wrt F: T(d) c_m at the stencil, -T0 at k
                        t00 = g * (ir + e2 * dx * dx * ir3)
                        t01 = g * (e2 * dx * dy * ir3)
                        t11 = g * (ir + e2 * dy * dy * ir3)
                        for ll in range(6):
                            m = m0 + ll
                            jw[0, k, 0, m] += t00 * cw[ll]
                            jw[0, k, 1, m] += t01 * cw[ll]
                            jw[1, k, 0, m] += t01 * cw[ll]
                            jw[1, k, 1, m] += t11 * cw[ll]
                        jw[0, k, 0, k] -= g * (ir0 + e2 * d0x * d0x * ir03)
                        jw[0, k, 1, k] -= g * (e2 * d0x * d0y * ir03)
                        jw[1, k, 0, k] -= g * (e2 * d0x * d0y * ir03)
                        jw[1, k, 1, k] -= g * (ir0 + e2 * d0y * d0y * ir03)
                if want_jac:
                    # d = r_i(s_k) - sum c r_j ; d0 = r_i(s_k) - r_j(s_k)
                    jgi[k, 0, 0] += mm00 - z00
                    jgi[k, 0, 1] += mm01 - z01
                    jgi[k, 1, 0] += mm10 - z10
                    jgi[k, 1, 1] += mm11 - z11
                    for ll in range(6):
                        m = m0 + ll
                        jgj[0, k, 0, m] -= mm00 * cw[ll]
                        jgj[0, k, 1, m] -= mm01 * cw[ll]
                        jgj[1, k, 0, m] -= mm10 * cw[ll]
                        jgj[1, k, 1, m] -= mm11 * cw[ll]
                    jgj[0, k, 0, k] += z00
                    jgj[0, k, 1, k] += z01
                    jgj[1, k, 0, k] += z10
                    jgj[1, k, 1, k] += z11
