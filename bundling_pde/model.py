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
from collections.abc import Callable

import numba as nb
import numpy as np
from pde import CartesianGrid, FieldCollection, PDEBase, ScalarField
from scipy import sparse

from . import guards
from . import interactions as ia
from .assembly import PatternAssembler
from .operators import clamped_free_operators
from .scene import Scene


def straight_state(scene: Scene, grid: CartesianGrid | int) -> FieldCollection:
    r"""The straight start :math:`\mathbf{r}(s, 0) = \mathbf{r}_0` of every filament.

    Args:
        scene (:class:`~bundling_pde.scene.Scene`): the scene
        grid (:class:`~pde.grids.CartesianGrid` or int): the grid, or its number of
            points on [0, 1]
    """
    grid = make_grid(grid)
    fields = [
        ScalarField(grid, scene.bases[k, c], label=f"{'xy'[c]}{k + 1}")
        for k in range(scene.num_filaments)
        for c in range(2)
    ]
    return FieldCollection(fields)


def make_grid(grid: CartesianGrid | int) -> CartesianGrid:
    """The 1D arclength grid ``CartesianGrid([[0, 1]], n)`` (or check a given one)."""
    if isinstance(grid, CartesianGrid):
        if grid.dim != 1 or not np.allclose(grid.axes_bounds[0], (0, 1)):
            raise ValueError("the grid must be CartesianGrid([[0, 1]], n)")
        clamped_free_operators(grid.shape[0])  # validates n
        return grid
    clamped_free_operators(grid)  # validates the number of points
    return CartesianGrid([[0.0, 1.0]], int(grid))


class BundlingPDE(PDEBase):
    r"""N hydrodynamically coupled filaments, clamped and rotated at s = 0.

    Only the terms the scene switches on are evaluated: without repulsion or bending
    coupling those loops are skipped, in the numpy and the compiled path alike.

    Args:
        scene (:class:`~bundling_pde.scene.Scene`): filaments and parameters
    """

    explicit_time_dependence = False

    def __init__(self, scene: Scene):
        super().__init__()
        if not isinstance(scene, Scene):
            raise TypeError("scene must be a bundling_pde.Scene")
        self.scene = scene
        rep = scene.repulsion
        self._rep_q = rep.q if rep is not None else 4.0
        self._rep_amp = (
            ia.repulsion_amplitude(scene.eps_a, scene.eps_h, rep.q, rep.strength)
            if scene.repulsion_active
            else 0.0
        )
        nf = scene.num_filaments
        self._pairs = np.array(
            [(a, b) for a in range(nf) for b in range(a + 1, nf)], dtype=int
        ).reshape(-1, 2)
        # scatter of pair terms onto filaments: rate[a] += X_k, rate[b] += Y_k
        self._onto_a = np.eye(nf)[:, self._pairs[:, 0]]  # (N, P)
        self._onto_b = np.eye(nf)[:, self._pairs[:, 1]]

    def bundling_numbers(self, t: float) -> np.ndarray:
        """Bundling number of every filament at time `t` (constant here; a subclass
        may make it depend on time, e.g. for run-and-tumble protocols)."""
        return self.scene.bundling_number

    # -- state -----------------------------------------------------------------------
    def get_initial_state(self, grid: CartesianGrid | int) -> FieldCollection:
        """The straight start on `grid` (a grid or its number of points)."""
        return straight_state(self.scene, grid)

    def filament_positions(self, state: FieldCollection) -> np.ndarray:
        """Positions of all filaments as a new array of shape (N, 2, n)."""
        return np.array(state.data).reshape(self.scene.num_filaments, 2, -1)  # a copy

    def _check_state(self, state: FieldCollection) -> int:
        expected = 2 * self.scene.num_filaments
        if not isinstance(state, FieldCollection) or len(state) != expected:
            raise ValueError(
                f"state must be a FieldCollection of {expected} scalar fields "
                f"({', '.join(self.scene.labels)})"
            )
        return state.grid.shape[0]

    # -- right-hand side -------------------------------------------------------------
    def evolution_rate(self, state: FieldCollection, t: float = 0) -> FieldCollection:
        """Evaluate the right-hand side with numpy."""
        self._check_state(state)
        rate = state.copy(label="evolution rate")
        rate.data[:] = self.rate_array(np.asarray(state.data), t)
        return rate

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
        r"""Stokeslet coefficient :math:`\mathcal{L} = \ln(\epsilon_h d) / \ln
        \epsilon_a` from the squared distances `d2`."""
        scene = self.scene
        return (math.log(scene.eps_h) + 0.5 * np.log(d2)) / math.log(scene.eps_a)

    def _scatter(self, on_a: np.ndarray, on_b: np.ndarray) -> np.ndarray:
        """Sum pair terms (P, ...) onto the filaments: (N, ...)."""
        shape = on_a.shape[1:]
        flat = self._onto_a @ on_a.reshape(len(on_a), -1)
        flat += self._onto_b @ on_b.reshape(len(on_b), -1)
        return flat.reshape((-1, *shape))

    def make_evolution_rate(self, state: FieldCollection, backend) -> Callable:
        """Compiled right-hand side for py-pde's numba backend.

        The work is done by a module-level kernel compiled once and cached on disk; the
        returned closure only binds this scene's parameters.
        """
        if getattr(backend, "name", backend) != "numba":
            raise NotImplementedError(f"no compiled rate for backend {backend}")
        n = self._check_state(state)
        args = self._kernel_args(n)
        kernel = _bundling_rate_kernel

        def evolution_rate(state_data: np.ndarray, t: float = 0) -> np.ndarray:
            out = np.empty_like(state_data)
            kernel(state_data, out, *args)
            return out

        return evolution_rate

    def _kernel_args(self, n: int) -> tuple:
        op = clamped_free_operators(n)
        scene = self.scene
        return (
            op.d4_bands,
            np.ascontiguousarray(scene.bases),
            np.ascontiguousarray(scene.bundling_number),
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
                # the coefficient's gradient wrt delta is delta / (d2 ln eps_a)
                dlog = delta / (d2[:, None] * math.log(scene.eps_a))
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

    def make_scipy_jacobian(self, state: FieldCollection) -> Callable:
        """The Jacobian in SciPy's ``jac(t, y)`` convention, for py-pde's ScipySolver.

        Example::

            eq.solve(state, 10, solver="scipy", method="BDF",
                     jac=eq.make_scipy_jacobian(state))
        """
        shape = state.data.shape

        def jac(t: float, y: np.ndarray) -> sparse.csc_matrix:
            return sparse.csc_matrix(self.jacobian(y.reshape(shape), t))

        return jac

    # -- guard rails (see :mod:`bundling_pde.guards`) ---------------------------------
    check_guards: bool = True
    """bool: check finiteness, contact and crossing after every step"""

    def make_post_step_hook(self, state: FieldCollection, backend="numpy"):
        """py-pde's post-step hook: the guard rails of :mod:`bundling_pde.guards`.

        The hook raises :class:`~bundling_pde.guards.IllPosedError` (a
        :class:`RuntimeError`) when the state holds NaN/Inf, when two filaments are
        closer than one radius (the bending coefficient is negative), or when they
        passed through each other since the last step. It is plain numpy: on the
        numba backend (which would compile it) it is not offered, so py-pde runs
        without guards there; :class:`~bundling_pde.solver.RosenbrockSolver` on the
        numpy backend, and py-pde's explicit and implicit solvers on the numpy
        backend, call it after every accepted step. SciPy's solvers do not call it.

        Raises:
            NotImplementedError: for the numba backend or with ``check_guards`` off
        """
        if not self.check_guards or getattr(backend, "name", backend) == "numba":
            raise NotImplementedError("guards run on the numpy backend only")
        self._check_state(state)
        scene = self.scene
        labels = scene.labels
        nf = scene.num_filaments

        def post_step_hook(state_data, t, post_step_data):
            pos = np.asarray(state_data).reshape(nf, 2, -1)
            sep = guards.check_positions(
                pos,
                t,
                scene.eps_a,
                scene.eps_h,
                previous=post_step_data,
                labels=labels,
                data=state_data,
            )
            return state_data, sep

        initial = guards.separations(self.filament_positions(state))
        return post_step_hook, initial

    def describe_instability(self, state_data: np.ndarray, t: float) -> str:
        """One line on where the state went wrong (non-finite entries, closest pair);
        used by :class:`~bundling_pde.solver.RosenbrockSolver` on step collapse."""
        pos = np.asarray(state_data).reshape(self.scene.num_filaments, 2, -1)
        return guards.describe_positions(
            pos,
            t,
            self.scene.eps_a,
            self.scene.eps_h,
            labels=self.scene.labels,
            data=state_data,
        )

    # -- diagnostics -----------------------------------------------------------------
    def bending_energy(self, state: FieldCollection) -> np.ndarray:
        r"""Bending energy per filament, :math:`\bar E_b = \int_0^1 (x_{ss}^2 +
        y_{ss}^2)\, ds` (the paper's dimensionless form)."""
        return bending_energy(self.filament_positions(state), self.scene.bases)


def bending_energy(positions: np.ndarray, bases: np.ndarray) -> np.ndarray:
    r""":math:`\int_0^1 |\partial_s^2 \mathbf{r}|^2 ds` for positions (N, 2, n)."""
    n = positions.shape[-1]
    op = clamped_free_operators(n)
    curv = op.second_derivative(positions, bases)
    return (curv**2).sum(axis=(1, 2)) / n


@nb.njit(cache=True)
def _bundling_rate_kernel(
    data, out, bands, bases, bu, ln_eps_a, ln_eps_h, coupling, rep_amp, rep_q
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
                    coeff = (ln_eps_h + 0.5 * np.log(d2)) / ln_eps_a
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
