"""The Rosenbrock solver on problems with known solutions."""

from __future__ import annotations

import numpy as np
import pde
import pytest
from conftest import slope
from scipy import sparse
from scipy.linalg import expm

import bundling_pde.numerics.rosenbrock  # noqa: F401  (registers "rosenbrock")
from bundling_pde.model.factory import make_pde
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.linsolve import ShiftedFactorizer
from bundling_pde.numerics.rosenbrock import SolverInstability
from bundling_pde.numerics.tableaus import (
    RODAS5P,
    RODAS5P_RTOL,
    SCHEMES,
    choose_scheme,
)


class BeamPDE(pde.PDEBase):
    """du/dt = -d4 u + f: a linear clamped-free beam with a known solution."""

    def __init__(self, n):
        super().__init__()
        self.op = clamped_free_operators(n)
        self.force = np.ones(n)

    def evolution_rate(self, state, t=0):
        rate = state.copy()
        rate.data[:] = -(self.op.d4 @ state.data) + self.force
        return rate

    def jacobian(self, state_data, t=0):
        return -self.op.d4

    def exact(self, u0, t):
        a = -self.op.d4.toarray()
        ss = np.linalg.solve(a, -self.force)
        return ss + expm(a * t) @ (u0 - ss)


def solve_beam(n, t_end, **kwargs):
    eq = BeamPDE(n)
    grid = pde.CartesianGrid([[0, 1]], n)
    # steady state plus the three slowest modes: smooth in time, no stiff transient
    a = -eq.op.d4.toarray()
    vals, vecs = np.linalg.eig(a)
    slow = vecs[:, np.argsort(-vals.real)[:3]].real
    u0 = np.linalg.solve(a, -eq.force) + slow @ np.array([1.0, 0.5, 0.25])
    state = pde.ScalarField(grid, u0)
    res, info = eq.solve(
        state,
        t_end,
        solver="rosenbrock",
        tracker=None,
        backend="numpy",
        ret_info=True,
        **kwargs,
    )
    return np.abs(res.data - eq.exact(u0, t_end)).max(), info["solver"]


@pytest.mark.parametrize(("scheme", "order"), [("ros2", 2), ("ros34pw2", 3)])
def test_fixed_step_order_in_time(scheme, order):
    dts = [0.004, 0.002, 0.001, 0.0005]
    errors = [
        solve_beam(32, 0.2, dt=dt, adaptive=False, scheme=scheme)[0] for dt in dts
    ]
    assert order - 0.2 < slope(dts, errors) < order + 0.3


@pytest.mark.parametrize("linear_solver", ["dense", "hessenberg"])
def test_fixed_step_order_with_dense_factorizations(linear_solver):
    """The dense LU and the Hessenberg form (the beam's sparse Jacobian densified)
    keep the third order of ROS34PW2 and give the error of the banded LU."""
    dts = [0.004, 0.002, 0.001, 0.0005]
    errors = [
        solve_beam(32, 0.2, dt=dt, adaptive=False, linear_solver=linear_solver)[0]
        for dt in dts
    ]
    assert 2.8 < slope(dts, errors) < 3.3
    banded = solve_beam(32, 0.2, dt=dts[0], adaptive=False, linear_solver="banded")
    assert abs(errors[0] - banded[0]) < 1e-4 * banded[0]  # round-off of D4 (n^4)


@pytest.mark.parametrize("scheme", ["ros2", "ros34pw2"])
def test_stable_far_above_explicit_limit(scheme):
    """dt = 0.05 is 8e5 h^4 at n = 64 (the explicit limit is ~ h^4/80): still
    accurate, and the fixed steps are reported as such."""
    err, info = solve_beam(64, 2.0, dt=0.05, adaptive=False, scheme=scheme)
    assert err < 1e-3
    assert info["dt_adaptive"] is False
    assert info["steps"] == 40


class LogisticPDE(pde.PDEBase):
    """du/dt = u (1 - u) pointwise, with a deliberately wrong Jacobian W = w J."""

    def __init__(self, w):
        super().__init__()
        self.w = w

    def evolution_rate(self, state, t=0):
        rate = state.copy()
        rate.data[:] = state.data * (1 - state.data)
        return rate

    def jacobian(self, state_data, t=0):
        return sparse.diags(self.w * (1 - 2 * state_data))


@pytest.mark.parametrize(("scheme", "order"), [("ros2", 2), ("ros34pw2", 3)])
def test_w_method_order_holds_with_a_wrong_jacobian(scheme, order):
    """Both schemes are W-methods: the order does not need the exact Jacobian (the
    premise of reusing Jacobians across steps). A classical Rosenbrock method drops to
    first order here (the W = 0 limit is then explicit Euler)."""
    grid = pde.CartesianGrid([[0, 1]], 4)
    u0 = pde.ScalarField(grid, [0.1, 0.3, 0.5, 0.7])
    exact = 1 / (1 + (1 / u0.data - 1) * np.exp(-2.0))
    dts = [0.2, 0.1, 0.05, 0.025]
    for w in (0.0, 0.5):
        errors = []
        for dt in dts:
            res = LogisticPDE(w).solve(
                u0,
                2.0,
                dt=dt,
                solver="rosenbrock",
                adaptive=False,
                scheme=scheme,
                tracker=None,
                backend="numpy",
            )
            errors.append(np.abs(res.data - exact).max())
        assert order - 0.25 < slope(dts, errors) < order + 0.8, w


def stability_function(tab, z: complex) -> complex:
    """R(z) of a tableau for y' = lambda y, z = tau lambda, with W = J."""
    u = np.zeros(tab.stages, complex)
    for i in range(tab.stages):
        rhs = z * (1 + tab.a[i, :i] @ u[:i]) + tab.s[i, :i] @ u[:i]
        u[i] = rhs / (1 - tab.gamma * z)
    return 1 + tab.m @ u


@pytest.mark.parametrize("name", sorted(SCHEMES))
def test_schemes_are_l_stable(name):
    """|R| <= 1 on the left half-plane (sampled) and R(-inf) -> 0: every scheme damps
    the stiff bending modes of the fourth difference in one step."""
    tab = SCHEMES[name]
    radii, angles = np.logspace(-2, 7, 60), np.linspace(np.pi / 2, 1.5 * np.pi, 41)
    z = (radii[:, None] * np.exp(1j * angles)).ravel()
    assert max(abs(stability_function(tab, v)) for v in z) <= 1 + 1e-9
    assert abs(stability_function(tab, -1e12)) < 1e-6


def test_rodas5p_is_fifth_order_and_needs_the_exact_jacobian():
    """Rodas5P: order five with the exact Jacobian (the logistic equation, fixed
    steps); not a W-method, so a wrong Jacobian costs it its order (about two), which
    is why the solver gives it a fresh Jacobian at every step."""
    grid = pde.CartesianGrid([[0, 1]], 4)
    u0 = pde.ScalarField(grid, [0.1, 0.3, 0.5, 0.7])
    exact = 1 / (1 + (1 / u0.data - 1) * np.exp(-2.0))
    dts = [0.2, 0.1, 0.05, 0.025]
    slopes = {}
    for w in (1.0, 0.5):
        errors = []
        for dt in dts:
            res = LogisticPDE(w).solve(
                u0, 2.0, dt=dt, solver="rosenbrock", adaptive=False,
                scheme="rodas5p", tracker=None, backend="numpy",
            )  # fmt: skip
            errors.append(np.abs(res.data - exact).max())
        slopes[w] = slope(dts, errors)
    assert 4.7 < slopes[1.0] < 5.5
    assert slopes[0.5] < 3
    assert not RODAS5P.w_method and RODAS5P.order == 5


def test_rodas5p_takes_a_fresh_jacobian_and_lu_every_step():
    """Adaptive Rodas5P on the beam: one Jacobian per accepted step (none reused),
    one LU per attempt, and the error within the tolerance."""
    err, info = solve_beam(32, 0.5, dt=1e-6, rtol=1e-7, atol=1e-7, scheme="rodas5p")
    assert err < 1e-5
    assert info["scheme"] == "rodas5p"
    assert info["jacobian_evaluations"] == info["steps"]
    assert info["lu_factorizations"] == info["steps"] + info["steps_rejected"]


def test_auto_scheme_by_tolerance_and_engine():
    """``scheme="auto"``: Rodas5P on the compiled engine at tight tolerance, the
    W-method ROS34PW2 at loose tolerance and on the Python loop (whose Jacobians
    may be dense or automatic, and costly at every step)."""
    tight, loose = RODAS5P_RTOL, 10 * RODAS5P_RTOL
    assert choose_scheme("auto", tight, compiled=True) == "rodas5p"
    assert choose_scheme("auto", loose, compiled=True) == "ros34pw2"
    assert choose_scheme("auto", tight, compiled=False) == "ros34pw2"
    assert choose_scheme("ros2", tight, compiled=True) == "ros2"
    eq = make_pde(Scene.two_filaments(30.0))
    state = eq.get_initial_state(32)
    kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy", ret_info=True)
    for engine, expected in (("auto", "rodas5p"), ("python", "ros34pw2")):
        _, info = eq.solve(state, 0.01, engine=engine, rtol=tight, **kwargs)
        assert info["solver"]["scheme"] == expected, engine
    with pytest.raises(ValueError, match="scheme must be one of"):
        eq.solve(state, 0.01, scheme="rodas4", **kwargs)


def test_adaptive_error_follows_tolerance():
    errs = [solve_beam(32, 0.5, dt=1e-6, rtol=tol, atol=tol)[0] for tol in (1e-3, 1e-6)]
    assert errs[1] < errs[0] / 30
    err, info = solve_beam(32, 0.5, dt=1e-6, rtol=1e-6, atol=1e-6)
    assert info["dt_statistics"]["max"] > 1e3 * (1 / 32) ** 4


def test_scipy_solver_with_analytic_jacobian_agrees():
    """py-pde's ScipySolver (BDF) with our sparse Jacobian gives the same state."""
    eq = make_pde(Scene.two_filaments(2.0))
    state = eq.get_initial_state(32)
    ours = eq.solve(
        state,
        0.3,
        dt=1e-6,
        solver="rosenbrock",
        tracker=None,
        backend="numpy",
        rtol=1e-7,
        atol=1e-9,
    )
    ref = eq.solve(
        state,
        0.3,
        solver="scipy",
        method="BDF",
        tracker=None,
        backend="numpy",
        jac=eq.make_scipy_jacobian(state),
        rtol=1e-8,
        atol=1e-10,
    )
    np.testing.assert_allclose(ours.data, ref.data, atol=1e-6)


def test_unstable_run_stops_with_message():
    class Blowup(BeamPDE):
        def evolution_rate(self, state, t=0):
            rate = state.copy()
            rate.data[:] = state.data**3 * 1e3
            return rate

        def jacobian(self, state_data, t=0):
            return sparse.csr_matrix(np.diag(3e3 * state_data**2))

    eq = Blowup(16)
    state = pde.ScalarField(pde.CartesianGrid([[0, 1]], 16), 1.0)
    with pytest.raises(SolverInstability, match="dt_min"):
        eq.solve(
            state,
            1.0,
            dt=1e-3,
            solver="rosenbrock",
            tracker=None,
            backend="numpy",
            dt_min=1e-9,
        )


def test_jacobian_reuse_saves_jacobians_at_the_same_accuracy():
    """Bu = 30 crossing to t = 0.5: keeping Jacobians (with the rejection rule)
    evaluates fewer of them and ends within the tolerance of fresh ones at every step;
    the compiled rate gives the numpy rate's result."""
    eq = make_pde(Scene.two_filaments(30.0))
    state = eq.get_initial_state(64)
    runs = {}
    for reuse, compiled in ((1, True), (10, True), (10, False)):
        res, info = eq.solve(
            state,
            0.5,
            dt=1e-6,
            solver="rosenbrock",
            tracker=None,
            backend="numpy",
            rtol=1e-6,
            atol=1e-8,
            jacobian_reuse=reuse,
            compiled_rate=compiled,
            scheme="ros34pw2",  # a W-method: it may keep its Jacobian
            ret_info=True,
        )
        runs[reuse, compiled] = res.data, info["solver"]
    fresh, kept = runs[1, True][1], runs[10, True][1]
    assert fresh["jacobian_evaluations"] == fresh["steps"]  # one per accepted y
    assert kept["jacobian_evaluations"] < 0.7 * fresh["jacobian_evaluations"]
    assert kept["rate"] == "compiled" and runs[10, False][1]["rate"] == "rate_array"
    assert np.abs(runs[1, True][0] - runs[10, True][0]).max() < 1e-5
    assert np.abs(runs[10, True][0] - runs[10, False][0]).max() < 1e-9


def test_solver_rejects_bad_options():
    eq = BeamPDE(16)
    with pytest.raises(ValueError, match="rtol"):
        bundling_pde.numerics.rosenbrock.RosenbrockSolver(eq, rtol=-1)
    with pytest.raises(TypeError, match="jacobian"):  # no analytic one: 'auto'/'fd'
        bundling_pde.numerics.rosenbrock.RosenbrockSolver(
            pde.DiffusionPDE(), jacobian="analytic"
        )
    with pytest.raises(ValueError, match="linear_solver"):
        bundling_pde.numerics.rosenbrock.RosenbrockSolver(eq, linear_solver="lu")
    with pytest.raises(ValueError, match="jacobian_reuse"):
        bundling_pde.numerics.rosenbrock.RosenbrockSolver(eq, jacobian_reuse=0)


@pytest.mark.parametrize("reduce", [True, False])
def test_banded_and_sparse_factorizations_solve_the_same_system(reduce):
    eq = make_pde(Scene.ring(6, 40.0), reduce=reduce)
    data = eq.get_initial_state(64).data.copy()
    data += 0.02 * np.random.default_rng(1).standard_normal(data.shape)
    jac = eq.jacobian(data)
    b = np.random.default_rng(2).standard_normal(jac.shape[0])
    matrix = sparse.identity(jac.shape[0]) - 0.01 * jac
    solutions = {}
    for method in ("banded", "splu", "auto"):
        factorizer = ShiftedFactorizer(method=method)
        factorizer(jac, 0.5)  # a first call on another shift: the pattern is kept
        solutions[method] = factorizer(jac, 0.01)(b)
        residual = np.abs(matrix @ solutions[method] - b).max()
        assert residual < 1e-10 * np.abs(b).max(), method
    assert np.allclose(solutions["banded"], solutions["splu"], rtol=0, atol=1e-10)
    # one filament, or six coupled at each arclength: narrow enough for LAPACK
    auto = ShiftedFactorizer()
    auto(jac, 0.01)
    assert auto.banded


def test_factorization_without_diagonal_in_the_pattern():
    jac = sparse.csc_matrix(([2.0, 1.0], ([0, 1], [1, 0])), shape=(3, 3))
    for method in ("banded", "splu"):
        x = ShiftedFactorizer(method=method)(jac, 0.5)(np.array([1.0, 1.0, 1.0]))
        expected = np.linalg.solve(np.eye(3) - 0.5 * jac.toarray(), np.ones(3))
        assert np.allclose(x, expected), method


def test_solver_results_do_not_depend_on_the_factorization():
    eq = make_pde(Scene.two_filaments(30.0))
    state = eq.get_initial_state(64)
    results = [
        eq.solve(
            state,
            0.2,
            dt=1e-6,
            solver="rosenbrock",
            tracker=None,
            backend="numpy",
            linear_solver=method,
            engine="python",  # the one loop, two factorisations
        ).data
        for method in ("banded", "splu")
    ]
    assert np.abs(results[0] - results[1]).max() < 1e-9
