r"""The interface every filament PDE offers, and what all of them share.

A filament PDE is a py-pde :class:`~pde.pdes.base.PDEBase` whose state is a
:class:`~pde.fields.FieldCollection` of :class:`~pde.fields.ScalarField` with labels
``x1, y1, x2, y2, ...`` on ``CartesianGrid([[0, 1]], n)`` (arclength, cell-centred).
The solvers, Newton, continuation, trackers and storage use a filament PDE only
through :class:`FilamentPDE`:

* :meth:`FilamentPDE.rate_array` and :meth:`FilamentPDE.jacobian` on raw arrays (the
  ordering of ``state.data.ravel()``), which a subclass implements;
* :meth:`FilamentPDE.filament_positions` (every filament, also those a reduced PDE
  does not store) and :meth:`FilamentPDE.bending_energy`;
* the guard rails (:meth:`FilamentPDE.make_post_step_hook`,
  :meth:`FilamentPDE.describe_instability`, see :mod:`bundling_pde.model.guards`);
* :meth:`FilamentPDE.bundling_numbers`, the Bundling number of every filament at
  time t.

Time dependence is data, not an override: the Bundling numbers come from the scene,
or from a piecewise-constant protocol (times :math:`t_k`, values
:math:`\mathrm{Bu}_j^{(k)}` from :math:`t_k` on) given to the constructor, and the
numpy rate, the Jacobian and the compiled (numba) rate all read them through the same
table. A subclass cannot override :meth:`~FilamentPDE.bundling_numbers` (it is
refused when the class is created), so no path can miss the time dependence.

.. autosummary::
   :nosignatures:

   FilamentPDE
   make_grid
   straight_state
   bending_energy
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pde import CartesianGrid, FieldCollection, PDEBase, ScalarField
from scipy import sparse

from ..numerics.jit_cache import cached_jit
from ..numerics.linsolve import as_matrix
from . import guards
from . import interactions as ia
from .operators import clamped_free_operators
from .scene import Scene
from .terms import twist_coefficient


def make_grid(grid: CartesianGrid | int) -> CartesianGrid:
    """The 1D arclength grid ``CartesianGrid([[0, 1]], n)`` (or check a given one)."""
    if isinstance(grid, CartesianGrid):
        if grid.dim != 1 or not np.allclose(grid.axes_bounds[0], (0, 1)):
            raise ValueError("the grid must be CartesianGrid([[0, 1]], n)")
        clamped_free_operators(grid.shape[0])  # validates n
        return grid
    clamped_free_operators(grid)  # validates the number of points
    return CartesianGrid([[0.0, 1.0]], int(grid))


def straight_state(
    scene: Scene, grid: CartesianGrid | int, *, num_filaments: int | None = None
) -> FieldCollection:
    r"""The straight start :math:`\mathbf{r}(s, 0) = \mathbf{r}_0` of the filaments.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene
        grid (:class:`~pde.grids.CartesianGrid` or int): the grid, or its number of
            points on [0, 1]
        num_filaments (int, optional): only the first filaments (a reduced PDE
            stores fewer than the scene has); default all
    """
    grid = make_grid(grid)
    count = scene.num_filaments if num_filaments is None else num_filaments
    fields = [
        ScalarField(grid, scene.bases[k, c], label=f"{'xy'[c]}{k + 1}")
        for k in range(count)
        for c in range(2)
    ]
    return FieldCollection(fields)


def bending_energy(positions: np.ndarray, bases: np.ndarray) -> np.ndarray:
    r""":math:`\bar E_b = \int_0^1 |\partial_s^2 \mathbf{r}|^2 ds` (the paper's
    dimensionless form) of every filament, for positions of shape (N, 2, n)."""
    n = positions.shape[-1]
    disp = (positions - np.expand_dims(bases, -1)).reshape(-1, n)
    curv = clamped_free_operators(n).d2 @ disp.T  # one sparse product, all rows
    return (curv**2).reshape(n, *positions.shape[:-1]).sum(axis=(0, 2)) / n


@cached_jit
def protocol_value(times, values, t):  # pragma: no cover - compiled
    """Row of `values` in force at time `t` (``values[k]`` from ``times[k]`` on)."""
    k = np.searchsorted(times, t, side="right") - 1
    return values[max(k, 0)]


class FilamentPDE(PDEBase):
    """Base of the filament PDEs: the interface of the numerics, and shared code.

    Subclasses implement :meth:`rate_array`, :meth:`jacobian`,
    :meth:`filament_positions` and, for the numba backend, :meth:`_rate_kernel` with
    :meth:`_kernel_args`. A subclass whose state holds fewer filaments than the scene
    sets :attr:`stored_filaments` and :meth:`_guard_positions`.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): filaments and parameters
        protocol (optional): Bundling numbers over time, an object with arrays
            ``times`` (increasing, the first 0) and ``values`` (one row per time, one
            column per filament), e.g. a
            :class:`~bundling_pde.model.protocols.RotationProtocol`; default the scene's
            constant numbers
    """

    check_guards: bool = True
    """bool: check finiteness, contact and crossing after every step"""

    exact_jacobian: bool = True
    """bool: whether :meth:`jacobian` is the exact derivative of the rate (False: an
    approximation, whose continuation tangents are refined by differences of the rate)"""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "bundling_numbers" in cls.__dict__:
            raise TypeError(
                f"{cls.__name__} overrides bundling_numbers: pass protocol= to "
                "FilamentPDE.__init__ instead, so the numpy, Jacobian and compiled "
                "paths all see the same time dependence"
            )

    def __init__(self, scene: Scene, *, protocol=None):
        super().__init__()
        if not isinstance(scene, Scene):
            raise TypeError("scene must be a bundling_pde.Scene")
        self.scene = scene
        self.protocol = protocol
        if protocol is None:
            times = np.zeros(1)
            values = np.array(scene.bundling_number, dtype=float)[None, :]
        else:
            times = np.asarray(protocol.times, dtype=float)
            values = np.atleast_2d(np.asarray(protocol.values, dtype=float))
            if values.shape != (len(times), scene.num_filaments):
                raise ValueError(
                    f"protocol drives {values.shape[-1]} filaments at {len(times)} "
                    f"times, the scene has {scene.num_filaments} filaments"
                )
        rep = scene.repulsion
        self._rep_q = rep.q if rep is not None else 4.0
        self._rep_amp = (  # the pair repulsion factor's amplitude k q c^q
            ia.repulsion_amplitude(scene.eps_a, scene.eps_h, rep.q, rep.strength)
            if scene.repulsion_active
            else 0.0
        )
        self.twist_factor = (
            twist_coefficient(scene.eps_a, scene.eps_h) if scene.twist else 0.0
        )  # tau_i / Bu_i: zero leaves the twist-bend term out of every path
        self._bu_times = np.ascontiguousarray(times)
        self._bu_values = np.ascontiguousarray(values)
        self.explicit_time_dependence = len(times) > 1

    stored_filaments: int | None = None
    """int or None: filaments held in the state (None: all of the scene's)"""

    @property
    def num_stored(self) -> int:
        """int: number of filaments whose coordinates the state holds"""
        return self.stored_filaments or self.scene.num_filaments

    @property
    def reduced(self) -> bool:
        """bool: whether the state holds fewer filaments than the scene (a symmetry
        rebuilds the others)"""
        return self.num_stored < self.scene.num_filaments

    @property
    def labels(self) -> list[str]:
        """list of str: the labels of the state's fields"""
        return self.scene.labels[: 2 * self.num_stored]

    def bundling_numbers(self, t: float) -> np.ndarray:
        """Bundling number of every filament at time `t` (the scene's, or the
        protocol's piece in force at `t`)."""
        return protocol_value(self._bu_times, self._bu_values, float(t))

    def twist_rates(self, t: float) -> np.ndarray:
        r"""The twist-bend coefficients :math:`\tau_i = \mathrm{Bu}_i \epsilon_h^2
        \ln(1/\epsilon_a)` of every filament at time `t` (zero without twist)."""
        return self.twist_factor * np.asarray(self.bundling_numbers(t), dtype=float)

    def _elastic_bands(self, n: int) -> np.ndarray:
        """The bands of :func:`~bundling_pde.model.terms.elastic_force` on `n` points:
        the fourth difference's seven, and with twist the twist operator's seven
        times :attr:`twist_factor` (the compiled kernels then add it)."""
        op = clamped_free_operators(n)
        if not self.twist_factor:
            return op.d4_bands
        key = ("elastic-bands", n)
        if key not in self._cache:
            twist = self.twist_factor * op.twist_bands
            bands = np.ascontiguousarray(np.hstack([op.d4_bands, twist]))
            bands.setflags(write=False)  # the type of d4_bands: one compiled code
            self._cache[key] = bands
        return self._cache[key]

    def _twist_triplets(self, n: int) -> sparse.coo_matrix:
        """The twist operator on `n` points as triplets (built once per `n`)."""
        key = ("twist-triplets", n)
        if key not in self._cache:
            self._cache[key] = clamped_free_operators(n).twist.tocoo()
        return self._cache[key]

    def set_bundling_numbers(self, bundling_numbers) -> None:
        """Set every filament's constant Bundling number in place, so that one PDE
        serves a family of steady problems (a continuation in Bu); the compiled
        kernels see the new values. The terms stay those of the scene it was built
        for (build it for nonzero Bu to keep the rotlet).

        Raises:
            ValueError: for a PDE with a protocol, or values of the wrong shape
        """
        if self.protocol is not None:
            raise ValueError("bundling_numbers: this PDE follows a protocol")
        values = np.asarray(bundling_numbers, dtype=float)
        if values.shape != self._bu_values[0].shape or not np.isfinite(values).all():
            raise ValueError(
                f"bundling_numbers must be {self._bu_values.shape[1]} finite values, "
                f"got {bundling_numbers!r}"
            )
        self._bu_values[0] = values

    # -- state -----------------------------------------------------------------------
    def get_initial_state(self, grid: CartesianGrid | int) -> FieldCollection:
        """The straight start on `grid` (a grid or its number of points)."""
        return straight_state(self.scene, grid, num_filaments=self.num_stored)

    def filament_positions(self, state: FieldCollection) -> np.ndarray:
        """Positions of every filament of the scene, a new array (N, 2, n)."""
        raise NotImplementedError

    def _check_state(self, state: FieldCollection) -> int:
        """Number of grid points of `state`, after checking its fields."""
        expected = 2 * self.num_stored
        if not isinstance(state, FieldCollection) or len(state) != expected:
            raise ValueError(
                f"state must be a FieldCollection of {expected} scalar fields "
                f"({', '.join(self.labels)})"
            )
        return state.grid.shape[0]

    # -- right-hand side -------------------------------------------------------------
    def rate_array(self, data: np.ndarray, t: float = 0) -> np.ndarray:
        """The numpy right-hand side on a raw state array (shape of ``state.data``)."""
        raise NotImplementedError

    def jacobian(self, state_data: np.ndarray, t: float = 0) -> sparse.spmatrix:
        r"""Jacobian :math:`\partial \dot{\mathbf{r}} / \partial \mathbf{r}` of the
        flattened state (the ordering of ``state.data.ravel()``): a sparse matrix, or
        a dense :class:`numpy.ndarray` where every unknown is coupled to every other
        (the nonlocal model; :mod:`bundling_pde.numerics.linsolve` takes both)."""
        raise NotImplementedError

    def evolution_rate(self, state: FieldCollection, t: float = 0) -> FieldCollection:
        """Evaluate the right-hand side with numpy."""
        self._check_state(state)
        rate = state.copy(label="evolution rate")
        rate.data[:] = self.rate_array(np.asarray(state.data), t)
        return rate

    def _rate_kernel(self) -> Callable:
        """The module-level compiled kernel ``kernel(data, out, bu, *args)``."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled rate")

    def _kernel_args(self, n: int) -> tuple:
        """The arguments of :meth:`_rate_kernel` after `bu` for `n` grid points."""
        raise NotImplementedError

    def make_evolution_rate(self, state: FieldCollection, backend) -> Callable:
        """Compiled right-hand side for py-pde's numba backend.

        The work is done by a module-level kernel compiled once and cached on disk;
        the returned closure binds this PDE's parameters and looks up the Bundling
        numbers at time t in the same table as :meth:`bundling_numbers`.
        """
        if getattr(backend, "name", backend) != "numba":
            raise NotImplementedError(f"no compiled rate for backend {backend}")
        n = self._check_state(state)
        kernel = self._rate_kernel()
        args = self._kernel_args(n)
        times, values = self._bu_times, self._bu_values

        def evolution_rate(state_data: np.ndarray, t: float = 0) -> np.ndarray:
            out = np.empty_like(state_data)
            kernel(state_data, out, protocol_value(times, values, t), *args)
            return out

        return evolution_rate

    def make_scipy_jacobian(self, state: FieldCollection) -> Callable:
        """The Jacobian in SciPy's ``jac(t, y)`` convention, for py-pde's ScipySolver.

        Example::

            eq.solve(state, 10, solver="scipy", method="BDF",
                     jac=eq.make_scipy_jacobian(state))
        """
        shape = state.data.shape

        def jac(t: float, y: np.ndarray):  # SciPy takes a dense array too
            return as_matrix(self.jacobian(y.reshape(shape), t))

        return jac

    # -- guard rails (see :mod:`bundling_pde.model.guards`) ---------------------------------
    def _guard_positions(self, state_data: np.ndarray) -> np.ndarray:
        """Positions (M, 2, n) the guards check: by default every stored filament."""
        return np.asarray(state_data).reshape(self.num_stored, 2, -1)

    def make_post_step_hook(self, state: FieldCollection, backend="numpy"):
        """py-pde's post-step hook: the guard rails of :mod:`bundling_pde.model.guards`.

        The hook raises :class:`~bundling_pde.model.guards.IllPosedError` (a
        :class:`RuntimeError`) when the state holds NaN/Inf, when two filaments are
        closer than one radius (the bending coefficient is negative), or when they
        passed through each other since the last step. It is plain numpy: on the
        numba backend (which would compile it) it is not offered, so py-pde runs
        without guards there; :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver` on the
        numpy backend, and py-pde's explicit and implicit solvers on the numpy
        backend, call it after every accepted step. SciPy's solvers do not call it.

        Raises:
            NotImplementedError: for the numba backend or with ``check_guards`` off
        """
        if not self.check_guards or getattr(backend, "name", backend) == "numba":
            raise NotImplementedError("guards run on the numpy backend only")
        self._check_state(state)
        scene, labels = self.scene, self.labels

        def post_step_hook(state_data, t, post_step_data):
            sep = guards.check_positions(
                self._guard_positions(state_data),
                t,
                scene.eps_a,
                scene.eps_h,
                previous=post_step_data,
                labels=labels,
                data=state_data,
            )
            return state_data, sep

        return post_step_hook, guards.separations(self._guard_positions(state.data))

    def describe_instability(self, state_data: np.ndarray, t: float) -> str:
        """One line on where the state went wrong (non-finite entries, closest pair);
        used by :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver` on step collapse."""
        return guards.describe_positions(
            self._guard_positions(state_data),
            t,
            self.scene.eps_a,
            self.scene.eps_h,
            labels=self.labels,
            data=state_data,
        )

    # -- diagnostics -----------------------------------------------------------------
    def bending_energy(self, state: FieldCollection) -> np.ndarray:
        r"""Bending energy :math:`\bar E_b = \int_0^1 (x_{ss}^2 + y_{ss}^2)\, ds` of
        every filament of the scene."""
        return bending_energy(self.filament_positions(state), self.scene.bases)
