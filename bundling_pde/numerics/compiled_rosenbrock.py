r"""The compiled engine of the Rosenbrock-W solver for the local filament PDEs.

:class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver` with ``engine="compiled"``
(the choice of ``engine="auto"`` for a PDE with a compiled rate kernel, see
:func:`compiled_integration`) runs its steps in one numba loop, :func:`make_loop`:
the stages of the W-method with the PDE's own rate kernel
(:meth:`~bundling_pde.model.base.FilamentPDE._rate_kernel`), the error norm, the
step-size control and the rule of Jacobian reuse of
:class:`~bundling_pde.numerics.rosenbrock._Integration`, the same arithmetic in the
same order, with the PDE's compiled Jacobian in point blocks
(:mod:`bundling_pde.model.jacobian_kernels`). The loop returns to Python

* after at most :data:`CHUNK` step attempts, so that the step monitor (signals, the
  wall-time and step budgets, progress) sees every attempt, replayed in order; a
  budget of steps shortens the chunk so that a run stops at exactly that step;
* when a step is flagged by the compiled guard check :func:`guard_flag` (a pair
  closer than 1.5 radii, or a separation that reversed), whereupon the PDE's
  post-step hook (:mod:`bundling_pde.model.guards`) decides with its own message;
* when it has written a new :math:`I - \gamma\tau J` into the band storage for a
  band at least :data:`LAPACK_BANDWIDTH` wide (:data:`FACTOR`):
  :meth:`CompiledIntegration.advance` factorises it with LAPACK's blocked ``dgbtrf``
  (which a loop cached on disk cannot call: its address is per process) and calls
  the loop again, which goes on with that LU (on one BLAS thread: OpenBLAS's
  threads on the small blocks of a band LU cost up to a hundred times the work on a
  shared machine, see docs/solvers.md);
* on step-size collapse (:class:`~bundling_pde.numerics.rosenbrock.SolverInstability`
  with the message of ``describe_instability``), on a non-finite fixed step, and at
  the tracker time.

The shifted matrix :math:`I - \gamma\tau W` is stored and factorised as a band
matrix with partial pivoting (:mod:`bundling_pde.numerics.band_lu`, LAPACK's
``dgbtf2`` in numba, for narrow bands; LAPACK's ``dgbtrf`` beyond) with the
unknowns ordered point by point (all 2N components of one arclength together): the
fourth difference couples points at most three apart and the pair terms couple the
components of one point, so the half-bandwidths are at most :math:`4 \cdot 2N - 2`.

The loop is compiled once per rate kernel (one per combination of pair terms) and
cached on disk (:func:`~bundling_pde.numerics.jit_cache.cached_jit`: one entry per
composition and state of the sources), so a scene pays no compilation after the first
run of its model.

.. autosummary::
   :nosignatures:

   compiled_integration
   CompiledIntegration
   make_loop
"""

from __future__ import annotations

import math
from contextlib import nullcontext
from functools import cache

import numpy as np
from numba.extending import register_jitable
from scipy import sparse
from scipy.linalg import lapack
from threadpoolctl import ThreadpoolController

from .band_lu import band_factor, band_solve, blocks_to_band, shifted_band
from .dense_output import Lookahead
from .interrupt import RunStopped
from .jit_cache import cached_jit

CHUNK = 32
"""int: most step attempts of one call of the compiled loop"""

DONE, CHUNK_END, GUARD, COLLAPSE, NON_FINITE, SINGULAR, FACTOR = range(7)
"""int: why the compiled loop returned"""

LAPACK_BANDWIDTH = 30
"""int: the smallest lower half-bandwidth factorised by LAPACK's ``dgbtrf`` (in
Python, between calls of the loop) rather than by the loop's own ``dgbtf2``
(:func:`~bundling_pde.numerics.band_lu.band_factor`); measured in docs/solvers.md"""

# slots of the loop's float state `fs` and integer state `js`
T, TAU, TAU_LU, T_PREV, TAU_TRIED, T_RETURN = range(6)
(
    JAC_AGE,
    REUSE,
    PROBATION_LEFT,
    STEPS,
    REJECTED,
    LU_COUNT,
    RECORDS,
    NEW_JAC,
    JAC_COUNT,
) = range(9)


@cached_jit
def guard_flag(y_old, y_new, sep_map, contact2):  # pragma: no cover - compiled
    r"""Whether a step may have gone through the guard rails: some separation
    :math:`\Delta_p(s) = \sum_r C_{p c r} y_r(s)` (`sep_map` C, shape (P, 2, rows))
    is shorter than the contact distance (`contact2` its square) or reversed
    (:math:`\Delta_\text{old} \cdot \Delta_\text{new} < 0`)."""
    pairs, _, rows = sep_map.shape
    n = y_new.shape[0] // rows
    for p in range(pairs):
        for i in range(n):
            ox = oy = nx = ny = 0.0
            for r in range(rows):
                ox += sep_map[p, 0, r] * y_old[r * n + i]
                oy += sep_map[p, 1, r] * y_old[r * n + i]
                nx += sep_map[p, 0, r] * y_new[r * n + i]
                ny += sep_map[p, 1, r] * y_new[r * n + i]
            if nx * nx + ny * ny < contact2 or ox * nx + oy * ny < 0.0:
                return True
    return False


@cached_jit
def row_at(times, values, t):  # pragma: no cover - compiled
    """Row of `values` in force at time `t` (``values[k]`` from ``times[k]`` on),
    the lookup of the models' protocol tables."""
    k = np.searchsorted(times, t, side="right") - 1
    return values[max(k, 0)]


@cache
def make_loop(kernel, jacobian_kernel):
    """The compiled step loop of a rate kernel and its Jacobian kernel (one per
    pair of kernels, cached).

    ``loop(y, y_prev, fs, js, opts, flags, tab, lin, rate_args, record, t_end,
    max_attempts)`` advances `y` (flat, in place) from ``fs[T]`` towards `t_end`
    and returns why it stopped (:data:`DONE`, ...). `tab` is the tableau (gamma, a,
    s, c, m, e); `lin` the Jacobian's values with their band slots and the band LU;
    `rate_args` the rows and points of the state, the protocol table and the
    kernels' own arguments; `record` receives (t, next step, accepted step) of every
    attempt. The parts without the kernels are module-level numba functions
    (:func:`_refactor`, :func:`_stage_solve`, :func:`_error_norm`,
    :func:`_conclude`).

    The kernels enter as their Python functions (``py_func``), compiled into the
    loop, which is cached on disk under the key of
    :mod:`~bundling_pde.numerics.jit_cache` (the kernels' composition is part of
    it)."""
    kernel = register_jitable(kernel.py_func)
    jacobian_kernel = register_jitable(jacobian_kernel.py_func)

    @register_jitable
    def jacobian(y, blocks, t, rate_args):  # pragma: no cover - compiled
        rows, n, times, values, args = rate_args
        bu = row_at(times, values, t)
        jacobian_kernel(y.reshape((rows, n)), blocks, bu, *args)

    @register_jitable
    def stages(y, u, work, t, tau, tab, lin, rate_args):  # pragma: no cover
        """The stages `u` of the W-method from `y` at `t` with the step `tau`."""
        rows, n, times, values, args = rate_args
        a, s, c = tab[1], tab[2], tab[3]
        arg, f, b = work[0], work[1], work[3]
        for i in range(u.shape[0]):
            arg[:] = y
            for j in range(i):
                arg += a[i, j] * u[j]
            bu = row_at(times, values, t + c[i] * tau)
            kernel(arg.reshape((rows, n)), f.reshape((rows, n)), bu, *args)
            _stage_solve(u, i, f, b, tau, s, lin)

    @cached_jit
    def loop(
        y, y_prev, fs, js, opts, flags, tab, lin, rate_args, record, t_end, max_attempts
    ):  # pragma: no cover - compiled
        adaptive = flags[0]
        u = np.zeros((tab[4].shape[0], y.shape[0]))
        work = np.empty((4, y.shape[0]))
        attempts = 0
        while attempts < max_attempts:
            t = fs[T]
            if not t < t_end - 1e-12 * max(1.0, abs(t_end)) or t >= fs[T_RETURN]:
                return DONE
            if js[JAC_AGE] >= js[REUSE]:
                jacobian(y, lin[0], t, rate_args)
                _new_jacobian(js, lin)
            tau = min(fs[TAU], t_end - t)
            fs[TAU_TRIED] = tau
            code = _refactor(fs, js, tau, tab[0], lin, opts, flags[4])
            if code != _NEXT:
                return code
            stages(y, u, work, t, tau, tab, lin, rate_args)
            err, finite = _error_norm(y, u, work[2], tab, opts)
            if not (finite and math.isfinite(err)):
                if not adaptive:
                    fs[TAU] = tau
                    return NON_FINITE
                err = math.inf
            elif not adaptive:
                err = min(err, 1.0)
            attempts += 1
            code = _conclude(
                y, y_prev, work[2], fs, js, tau, err, opts, flags, lin, record
            )
            if code != _NEXT:
                return code
        return CHUNK_END

    return loop


_NEXT = -1
"""int: :func:`_conclude`'s answer when the loop goes on"""


@cached_jit
def _new_jacobian(js, lin):  # pragma: no cover - compiled
    """The Jacobian's blocks (just evaluated) into its band; the counters."""
    blocks_to_band(lin[0], lin[1], lin[5], lin[6])
    js[JAC_AGE] = 0
    js[NEW_JAC] = 1
    js[JAC_COUNT] += 1


@cached_jit
def _refactor(fs, js, tau, gamma, lin, opts, lapack):  # pragma: no cover - compiled
    r"""Factorise :math:`I - \gamma\tau J` anew after a new Jacobian or when
    :math:`\tau/\tau_\text{LU}` leaves the window ``opts[5:7]`` of the scheme
    (:func:`~bundling_pde.numerics.tableaus.lu_window`); returns :data:`_NEXT`,
    :data:`SINGULAR`, or with `lapack` :data:`FACTOR` (the matrix is in `lu`, for
    the caller to factorise and to count)."""
    jband, lu, piv, kl, ku = lin[1], lin[3], lin[4], lin[5], lin[6]
    tau_lu = fs[TAU_LU]
    ratio = tau / tau_lu if tau_lu > 0 else math.inf
    if js[NEW_JAC] or not opts[5] <= ratio <= opts[6]:
        shifted_band(lu, jband, kl + ku, gamma * tau)
        if lapack:
            return FACTOR
        if band_factor(lu, piv, kl, ku):
            return SINGULAR
        fs[TAU_LU] = tau
        js[NEW_JAC] = 0
        js[LU_COUNT] += 1
    return _NEXT


@cached_jit
def _stage_solve(u, i, f, b, tau, s, lin):  # pragma: no cover - compiled
    r"""Stage `i`: :math:`u_i` from :math:`(I - \gamma\tau J) u_i = \tau f +
    \sum_{j<i} s_{ij} u_j` with the band LU (in point-major order, `b` the work)."""
    perm, lu, piv, kl, ku = lin[2], lin[3], lin[4], lin[5], lin[6]
    size = f.shape[0]
    for k in range(size):
        b[perm[k]] = tau * f[k]
    for j in range(i):
        for k in range(size):
            b[perm[k]] += s[i, j] * u[j, k]
    band_solve(lu, piv, kl, ku, b)
    for k in range(size):
        u[i, k] = b[perm[k]]


@cached_jit
def _error_norm(y, u, y_new, tab, opts):  # pragma: no cover - compiled
    """The new state `y_new` from the stages, the RMS error norm of the embedded
    estimate and whether the new state is finite."""
    m, e = tab[4], tab[5]
    rtol, atol = opts[0], opts[1]
    size, stages = y.shape[0], m.shape[0]
    acc, finite = 0.0, True
    for k in range(size):
        yk = y[k]
        for i in range(stages):
            yk += m[i] * u[i, k]
        y_new[k] = yk
        finite = finite and math.isfinite(yk)
        ek = 0.0
        for i in range(stages):
            ek += e[i] * u[i, k]
        ek /= atol + rtol * max(abs(y[k]), abs(yk))
        acc += ek * ek
    return math.sqrt(acc / size), finite


@cached_jit
def _conclude(
    y, y_prev, y_new, fs, js, tau, err, opts, flags, lin, record
):  # pragma: no cover - compiled
    """Accept (`y_new` into `y`, the old state into `y_prev`) or reject the step
    and record the attempt (:func:`_record`, not a collapsed one); returns
    :data:`COLLAPSE`, :data:`GUARD` (an accepted step the guard check flags) or
    :data:`_NEXT`."""
    adaptive, guard, reuse_default, probation = flags[:4]
    accepted = err <= 1
    if accepted:
        t = fs[T]
        fs[T_PREV] = t
        fs[T] = t + tau
        y_prev[:] = y
        y[:] = y_new
        _accept(fs, js, tau, err, opts, adaptive, reuse_default)
    else:
        _reject(fs, js, tau, err, opts[4], probation)
        if fs[TAU] < opts[2]:
            return COLLAPSE
    _record(record, fs, js, tau if accepted else 0.0)
    if accepted and guard and guard_flag(y_prev, y, lin[7], lin[8]):
        return GUARD
    return _NEXT


@cached_jit
def _record(record, fs, js, step):  # pragma: no cover - compiled
    """(t, next step, accepted `step` or 0) of an attempt into the next row."""
    k = js[RECORDS]
    record[k, 0], record[k, 1] = fs[T], fs[TAU]
    record[k, 2] = step
    js[RECORDS] = k + 1


@cached_jit
def _accept(fs, js, tau, err, opts, adaptive, reuse_default):  # pragma: no cover
    """:meth:`~bundling_pde.numerics.rosenbrock._Integration.accept`."""
    js[STEPS] += 1
    js[JAC_AGE] += 1
    if js[PROBATION_LEFT]:
        js[PROBATION_LEFT] -= 1
        if not js[PROBATION_LEFT]:
            js[REUSE] = reuse_default
    if not adaptive:
        return
    exponent, dt_max = opts[4], opts[3]
    factor = 5.0 if err == 0 else min(5.0, 0.9 * err**exponent)
    if tau < fs[TAU] and factor >= 1:
        return
    fs[TAU] = min(dt_max, tau * max(0.2, factor))


@cached_jit
def _reject(fs, js, tau, err, exponent, probation):  # pragma: no cover - compiled
    """:meth:`~bundling_pde.numerics.rosenbrock._Integration.reject` (the caller
    checks ``dt_min``)."""
    js[REJECTED] += 1
    factor = max(0.2, 0.9 * err**exponent) if math.isfinite(err) else 0.2
    fs[TAU] = tau * factor
    if js[JAC_AGE] > 0:
        js[JAC_AGE] = js[REUSE]
        js[REUSE] = 1
        js[PROBATION_LEFT] = probation


@cache
def _blas_controller() -> ThreadpoolController:
    """The BLAS libraries of this process (found once)."""
    return ThreadpoolController()


def _one_blas_thread():
    """A context that runs BLAS and LAPACK on one thread (restored on exit)."""
    return _blas_controller().limit(limits=1, user_api="blas")


def compiled_integration(solver, state, post_step_hook, dt, *, control, error):
    r"""The compiled engine of `solver` on `state`, or the reason it cannot run.

    Args:
        solver: the :class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver`
        state: the initial state
        post_step_hook (callable): py-pde's post-step hook (the guard rails)
        dt (float): the first step
        control (tuple): the step control's (lowest and highest ratio
            :math:`\tau/\tau_\text{LU}` that keeps the LU, probation, most steps a
            Jacobian serves) of :mod:`bundling_pde.numerics.rosenbrock`
        error (type): the exception of a collapsed step

    Returns:
        (:class:`CompiledIntegration` or None, str): the engine, or None and why:
        it needs the numpy backend, the compiled rate (``compiled_rate=True``), the
        banded factorisation (``linear_solver`` ``"auto"`` or ``"banded"``, not
        ``"splu"``, ``"dense"`` or ``"hessenberg"``) and a PDE with a compiled rate
        kernel (the local models)."""
    pde = solver.pde
    if solver.backend.name != "numpy" or not solver.compiled_rate:
        return None, "it needs the numpy backend and compiled_rate=True"
    if solver.linear_solver not in ("auto", "banded"):
        return None, (
            "it factorises banded matrices, not with "
            f"linear_solver={solver.linear_solver!r}"
        )
    if not _kernels_are_the_model(type(pde)):
        return None, f"{type(pde).__name__} has no compiled rate and Jacobian"
    try:
        kernels = (pde._rate_kernel(), pde._jacobian_kernel())
        args = tuple(pde._kernel_args(state.data.shape[-1]))
        tables = (pde._bu_times, pde._bu_values)
    except (AttributeError, NotImplementedError, TypeError):
        return None, f"{type(pde).__name__} has no compiled rate and Jacobian"
    engine = CompiledIntegration(solver, state, post_step_hook, dt, kernels, control)
    engine.rate_args = (*engine.rate_args, *tables, args)
    engine.error = error
    return engine, ""


def _kernels_are_the_model(cls) -> bool:
    """Whether the kernels are the model's equations: the class that defines the
    compiled Jacobian also defines the numpy rate and Jacobian, and the compiled
    rate is the kernel's (a subclass that changes the equations, such as the
    nonlocal model, does not inherit the local kernels' engine)."""

    def owner(name):
        return next((c for c in cls.__mro__ if name in c.__dict__), None)

    home = owner("_jacobian_kernel")
    return (
        home is not None
        and owner("jacobian") is home
        and owner("rate_array") is home
        and owner("_rate_kernel") is home
        and owner("make_evolution_rate") in home.__mro__
    )


class CompiledIntegration:
    """One integration by the compiled engine: the loop's state kept from one
    tracker interval to the next, the Jacobian's evaluation, and the monitor and
    guard rails in Python between calls of the loop (see the module docstring)."""

    def __init__(self, solver, state, post_step_hook, dt, kernels, control):
        self.solver, self.info = solver, solver.info
        self.shape = state.data.shape
        rows, n = self.shape[0], int(np.prod(self.shape[1:]))
        size = rows * n
        self.loop = make_loop(*kernels)
        self.rate_args = (rows, n)  # the caller adds the protocol and `args`
        tab = solver.tableau
        self.tab = (tab.gamma, tab.a, tab.s, tab.c, tab.m, tab.e)
        self.opts = (solver.rtol, solver.atol, solver.dt_min, solver.dt_max)
        self.opts += (-1.0 / tab.order, float(control[0]), float(control[1]))
        self.post_step_hook = post_step_hook
        guard = self.info.get("post_step_data") is not None
        self.flags = (bool(solver.adaptive), guard, int(control[3]))
        self.flags += (int(control[2]),)  # the LAPACK flag after the band, below
        self.sep_map = self._separation_map(rows) if guard else np.zeros((0, 2, rows))
        scene = solver.pde.scene  # flag below 1.5 radii; the hook decides
        self.contact2 = (1.5 * scene.eps_a / scene.eps_h) ** 2 if guard else 0.0
        perm = np.arange(size).reshape(rows, n).T.ravel()  # point-major: new -> old
        self.order = np.empty_like(perm)
        self.order[perm] = np.arange(size)  # old -> new
        self.fs = np.array([0.0, float(dt) if dt else 1e-6, math.nan, 0.0, 0.0, 0.0])
        self.ahead = Lookahead(lambda: solver._make_rate(state), self.shape)
        self.js = np.zeros(9, dtype=np.int64)
        self.js[REUSE] = control[3]
        self.js[JAC_AGE] = control[3]  # no Jacobian yet
        self.y = np.empty(size)
        self.y_prev = np.empty(size)
        self.record = np.empty((CHUNK, 3))
        self._band(sparse.csc_matrix(solver.pde.jacobian(state.data, 0.0)))
        self.flags += (self.band[0] >= LAPACK_BANDWIDTH,)
        self.blocks = np.zeros((n, 7, rows, rows))
        self.lin = (self.blocks, self.jband, self.order, self.lu, self.piv)
        self.lin += (*self.band, self.sep_map, self.contact2)
        self.info["linear_solver"] = "banded (compiled)"
        self.info["engine"] = "compiled"
        self.info["rate"] = "compiled"

    def _separation_map(self, rows: int) -> np.ndarray:
        """C (P, 2, rows): the separations of all pairs of the guards' positions
        (``pde._guard_positions``, linear in the state) as maps of the state rows."""
        unit = np.eye(rows)[:, :, None]  # row r of state r is 1 (one point)
        pos = np.stack([self.solver.pde._guard_positions(e)[..., 0] for e in unit])
        a, b = np.triu_indices(pos.shape[1], 1)  # pos: (rows, M, 2)
        return np.ascontiguousarray(np.moveaxis(pos[:, a] - pos[:, b], 0, -1))

    def _band(self, jac: sparse.csc_matrix) -> None:
        """The bandwidths of the PDE's Jacobian pattern in point-major order, and
        the storage of the band and its LU."""
        coo = jac.tocoo()
        diff = self.order[coo.row] - self.order[coo.col]
        kl, ku = int(max(0, diff.max(initial=0))), int(max(0, -diff.min(initial=0)))
        self.band = (kl, ku)
        self.jband = np.zeros((jac.shape[0], 2 * kl + ku + 1))
        self.lu = np.zeros_like(self.jband)
        self.piv = np.zeros(jac.shape[0], dtype=np.int64)
        self.info["bandwidth"] = (kl, ku)
        self.info["band_lu"] = "dgbtrf" if kl >= LAPACK_BANDWIDTH else "dgbtf2"

    def _attempts(self, monitor) -> int:
        """Attempts of the next loop call: a step budget ends it at that step."""
        left = CHUNK
        budget = getattr(monitor, "max_steps", None)
        if budget is not None:
            left = min(left, max(1, budget - getattr(monitor, "steps", 0)))
        return left

    def advance(self, field, t_start: float, t_end: float) -> float:
        """Integrate `field` in place from `t_start` to `t_end`; returns the time.
        With ``t_stop`` the steps go past `t_end` as in the Python loop."""
        y, fs = self.y, self.fs
        if not self.ahead.resumes(field, t_start):  # else: on from the last step
            y[:] = np.asarray(field.data, dtype=float).ravel()
            fs[T] = t_start
        stop = self.solver.t_stop if self.flags[0] else None
        fs[T_RETURN] = math.inf if stop is None else t_end  # steps past t_end
        threads = _one_blas_thread() if self.flags[4] else nullcontext()
        try:
            with threads:
                self._run(t_end if stop is None else max(stop, t_end))
        finally:
            field.data[:] = y.reshape(self.shape)
            self.ahead.out = None
        self.info["dt"] = fs[TAU]  # the guard rails ran in the loop (guard_flag)
        return self.ahead.write(field, t_end, fs[T_PREV], self.y_prev, fs[T], y)

    def _run(self, t_end: float) -> None:
        """Calls of the loop up to `t_end`, with the monitor, the guard rails and
        LAPACK's factorisations between them."""
        y, fs, js = self.y, self.fs, self.js
        monitor = self.solver.step_monitor
        while True:
            js[RECORDS] = 0
            code = self.loop(
                y, self.y_prev, fs, js, self.opts, self.flags, self.tab, self.lin,
                self.rate_args, self.record, t_end, self._attempts(monitor),
            )  # fmt: skip
            if code == FACTOR:
                code = self._factor()
            if code == GUARD:
                self._check_guards()
            self._report(monitor)
            if code == DONE:
                return
            self._raise_for(code)

    def _factor(self) -> int:
        """LAPACK's ``dgbtrf`` on the matrix the loop left in the band storage, in
        place (the C-ordered band ``lu[j, kl + ku + i - j]`` is LAPACK's Fortran
        ``ab``), its pivots into ``piv`` (0-based: SciPy's wrapper subtracts 1);
        the LU's step and count as the loop keeps them. Returns :data:`CHUNK_END` (the loop goes on with this LU)
        or :data:`SINGULAR`."""
        kl, ku = self.band
        ab, ipiv, info = lapack.dgbtrf(self.lu.T, kl, ku, overwrite_ab=1)
        if info > 0:
            return SINGULAR
        if info < 0:  # pragma: no cover - a wrong call, not a wrong matrix
            raise ValueError(f"dgbtrf: argument {-info} is illegal")
        if not np.shares_memory(ab, self.lu):  # pragma: no cover - f2py copied
            self.lu[:] = ab.T
        self.piv[:] = ipiv  # SciPy's wrapper returns them 0-based, as ours
        self.fs[TAU_LU] = self.fs[TAU_TRIED]
        self.js[NEW_JAC] = 0
        self.js[LU_COUNT] += 1
        return CHUNK_END

    def _check_guards(self) -> None:
        """The PDE's guard rails on the flagged step (from the state before it); the
        state stays the one before when they raise."""
        y, y_prev, fs = self.y, self.y_prev, self.fs
        _, sep = self.post_step_hook(y_prev.reshape(self.shape), fs[T_PREV], None)
        try:
            self.post_step_hook(y.reshape(self.shape), fs[T], sep)
        except Exception:
            y[:] = y_prev
            fs[T] = fs[T_PREV]
            raise

    def _report(self, monitor) -> None:
        """Counters, step statistics and the monitor for the attempts just made."""
        info, js, record = self.info, self.js, self.record
        info["steps"], info["steps_rejected"] = int(js[STEPS]), int(js[REJECTED])
        info["lu_factorizations"] = int(js[LU_COUNT])
        info["jacobian_evaluations"] = int(js[JAC_COUNT])
        stats = info["dt_statistics"]
        for k in range(js[RECORDS]):
            if record[k, 2] > 0:
                stats.add(record[k, 2])
            if monitor is not None and (reason := monitor(record[k, 0], record[k, 1])):
                info["t_stopped"] = self.fs[T]
                info["dt"] = self.fs[TAU]
                if self.flags[1]:
                    info["post_step_data"] = self.post_step_hook(
                        self.y.reshape(self.shape), self.fs[T], None
                    )[1]
                raise RunStopped(f"stopped at t={self.fs[T]:.6g} ({reason})")

    def _raise_for(self, code: int) -> None:
        """The error of a loop that stopped without reaching the end."""
        fs, solver = self.fs, self.solver
        if code == COLLAPSE:
            raise self.error(solver._describe(self.y, fs[T], fs[TAU_TRIED], self.shape))
        if code == NON_FINITE:
            raise self.error(
                f"fixed step dt={fs[TAU_TRIED]:.3g} gave a non-finite state at "
                f"t={fs[T]:.6g}; use a smaller dt or adaptive steps"
            )
        if code == SINGULAR:
            raise RuntimeError("banded LU: matrix is singular")
