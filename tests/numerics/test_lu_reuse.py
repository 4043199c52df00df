"""The LU of the Rosenbrock-W solver: kept across steps inside the scheme's window
(stability of the W-method with W = cJ) and factorised by LAPACK in the compiled
engine."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import slope

from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.numerics import compiled_rosenbrock as engine
from bundling_pde.numerics.interrupt import StepMonitor
from bundling_pde.numerics.rosenbrock import RosenbrockSolver
from bundling_pde.numerics.tableaus import ROS2, ROS34PW2, lu_window, w_stability
from bundling_pde.solve.core import solve

THREE = Scene(bases=[(0.0, -0.5), (0.6, 0.3), (-0.4, 0.4)], bundling_number=30.0)
MAGNITUDES = np.logspace(-3, 12, 4000)


def sup_abs_r(tableau, c: float) -> float:
    """sup |R| on the imaginary axis and the negative real axis (W = cJ)."""
    z = np.concatenate([1j * MAGNITUDES, -MAGNITUDES])
    return float(np.abs(w_stability(tableau, c, z)).max())


def run(eq, t_end, n=32, **kwargs):
    kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy", **kwargs)
    kwargs.setdefault("engine", "compiled")
    kwargs.setdefault("scheme", "ros34pw2")  # the W-method's window
    res, info = eq.solve(eq.get_initial_state(n), t_end, ret_info=True, **kwargs)
    return res.data, info["solver"]


@pytest.mark.parametrize("tableau", [ROS34PW2, ROS2])
def test_window_ends_are_a_stable(tableau):
    """|R| <= 1 on both axes for W = cJ at the window's ends (c = tau_LU / tau) and
    in between; the stiff modes stay damped (|R(-inf)| < 0.75)."""
    low, high = lu_window(tableau)
    assert low < 1 < high
    for c in np.linspace(1 / high, 1 / low, 9):
        assert sup_abs_r(tableau, c) <= 1 + 1e-12, c
        assert abs(w_stability(tableau, c, -1e14)) < 0.75, c


def test_ros34pw2_is_unstable_just_beyond_its_a_stable_range():
    """The W-method is A-stable for c in about [0.62, 2.55] only: |R| > 1 at c = 0.61
    (a step 1.64 times the factorised one) and at c = 2.6 (0.38 times), so the
    window [0.5, 1.4] keeps a margin on both sides and is no formality."""
    assert sup_abs_r(ROS34PW2, 0.62) <= 1 + 1e-12 < sup_abs_r(ROS34PW2, 0.61)
    assert sup_abs_r(ROS34PW2, 2.55) <= 1 + 1e-12 < sup_abs_r(ROS34PW2, 2.6)
    assert abs(w_stability(ROS34PW2, 0.6, -1e14)) > 1.3  # |R(-inf)| = 1.33
    assert abs(w_stability(ROS34PW2, 1.0, -1e14)) < 1e-12  # L-stable for W = J


@pytest.mark.parametrize("c", [1 / 1.4, 1.0, 2.0])
def test_w_stability_keeps_the_order_for_any_c(c):
    """R(z) - exp(z) = O(z^4) for every c (order 3 with W = cJ): slope 4."""
    z = np.array([1e-2, 2e-2, 4e-2])
    err = np.abs(w_stability(ROS34PW2, c, -z) - np.exp(-z))
    assert 3.8 < slope(z, err) < 4.2


def test_non_w_method_refactorises_at_every_step():
    """A tableau that is not a W-method keeps no LU across step sizes."""

    class Classical:
        w_method = False

    assert lu_window(Classical()) == (1.0, 1.0)


def test_window_saves_factorisations_within_tolerance():
    """The pair at Bu = 2 (a smooth approach to steady state): the window [0.5, 1.4]
    needs fewer LUs than [1/1.2, 1.2] and than one per step, both engines count the
    same, and the state stays within the tolerance of a run with a fresh Jacobian
    and LU at every step."""
    eq = make_pde(Scene.two_filaments(2.0))
    opts = dict(rtol=1e-6, atol=1e-8)
    ref, _ = run(eq, 2.0, jacobian_reuse=1, **opts)
    ours, info = run(eq, 2.0, **opts)
    _, python = run(eq, 2.0, engine="python", **opts)
    assert info["lu_factorizations"] == python["lu_factorizations"]
    counts = {}
    for window in [(1 / 1.2, 1.2), (1.0, 1.0)]:
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(ROS34PW2, "lu_window", window)
            counts[window] = run(eq, 2.0, **opts)[1]["lu_factorizations"]
    assert info["lu_factorizations"] < 0.7 * counts[(1 / 1.2, 1.2)]
    assert counts[(1 / 1.2, 1.2)] < 0.5 * counts[(1.0, 1.0)]
    assert np.abs(ours - ref).max() < 1e-6


def test_lapack_and_numba_band_lu_take_the_same_steps(monkeypatch):
    """Three filaments (half-bandwidth 22 at n = 32), each band LU forced in turn:
    the same steps and counts, the states equal to round-off."""
    results = []
    for rule, name in [(0, "dgbtrf"), (10**9, "dgbtf2")]:
        monkeypatch.setattr(engine, "LAPACK_BANDWIDTH", rule)
        data, info = run(make_pde(THREE), 0.05, rtol=1e-6, atol=1e-8)
        assert info["band_lu"] == name and info["bandwidth"] == (22, 22)
        results.append((data, info))
    (lapack, info), (numba, ref) = results
    for key in ("steps", "steps_rejected", "jacobian_evaluations", "lu_factorizations"):
        assert info[key] == ref[key], key
    assert np.abs(lapack - numba).max() < 1e-10


def test_lapack_fixed_step_budget_and_singular_matrix(monkeypatch):
    """With LAPACK (a return to Python at every LU) a budget of k steps still stops
    at step k; a singular matrix gives the band LU's error."""
    monkeypatch.setattr(engine, "LAPACK_BANDWIDTH", 0)
    eq = make_pde(THREE)
    monitor = StepMonitor(max_steps=23)
    sol = solve(eq, eq.get_initial_state(32), 1.0, monitor=monitor, engine="compiled")
    assert sol.stop_reason == "max_steps" and monitor.steps == 23
    assert sol.info["solver"]["band_lu"] == "dgbtrf"

    state = eq.get_initial_state(32)
    solver = RosenbrockSolver(eq, engine="compiled", backend="numpy")
    solver._select_backend(state)
    integration, _ = engine.compiled_integration(
        solver,
        state,
        lambda y, t, d: (y, d),
        1e-3,
        control=(0.5, 1.4, 20, 10),
        error=None,
    )
    integration.lu[:] = 0.0  # as if I - gamma tau J had a zero column
    assert integration._factor() == engine.SINGULAR
    with pytest.raises(RuntimeError, match="banded LU: matrix is singular"):
        integration._raise_for(engine.SINGULAR)
