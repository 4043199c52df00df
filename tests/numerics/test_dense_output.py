"""Stepping past tracker times: the steps do not depend on the tracker interval,
the states at tracker times are interpolated to fourth order."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.io.trackers import BendingEnergyTracker
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.dense_output import hermite
from bundling_pde.solve.core import solve

PAIR = Scene.two_filaments(30.0)


def test_hermite_is_exact_for_cubics():
    """The cubic Hermite interpolant reproduces a cubic from its ends and slopes."""

    def cubic(t):
        return np.array([1 - 2 * t + 3 * t**2 - 0.5 * t**3, t**3])

    def slope(t):
        return np.array([-2 + 6 * t - 1.5 * t**2, 3 * t**2])

    t0, t1 = 0.3, 1.1
    for t in np.linspace(t0, t1, 7):
        got = hermite(t, t0, cubic(t0), slope(t0), t1, cubic(t1), slope(t1))
        np.testing.assert_allclose(got, cubic(t), rtol=1e-13, atol=1e-14)


def run(engine, interval, **options):
    eq = make_pde(PAIR)
    tracker = BendingEnergyTracker(eq, interval)
    options = {"rtol": 1e-6, "atol": 1e-8, "t_stop": 1.0, **options}
    sol = solve(
        eq, eq.get_initial_state(32), 1.0, interval=interval, trackers=[tracker],
        engine=engine, **options,
    )  # fmt: skip
    return sol, np.array(tracker.data)


@pytest.mark.parametrize("engine", ["python", "auto"])
def test_steps_do_not_depend_on_the_tracker_interval(engine):
    """With the run's final time given (``t_stop``), the steps cross tracker times: the same steps and the same final state for any interval, fewer
    steps than cutting a step at every tracker time."""
    coarse, _ = run(engine, 1.0)
    fine, _ = run(engine, 0.01)
    cut, _ = run(engine, 0.01, t_stop=None)
    info, fine_info = coarse.info["solver"], fine.info["solver"]
    assert info["steps"] == fine_info["steps"]
    assert np.array_equal(coarse.state.data, fine.state.data)
    assert coarse.t == fine.t == 1.0
    assert cut.info["solver"]["steps"] > info["steps"] + 50  # about one per interval


def test_interpolated_tracker_states_are_accurate_and_the_engines_agree():
    """Energies at 100 tracker times from interpolated states: within 1e-5 (rtol
    1e-6) and 1e-6 (rtol 1e-8) of a tight run, relative to the largest, the two
    engines alike (fourth-order interpolation on fifth-order steps)."""
    _, ref = run("python", 0.01, t_stop=None, scheme="rodas5p", rtol=1e-10, atol=1e-12)
    scale = np.abs(ref).max()
    for rtol, bound in ((1e-6, 1e-5), (1e-8, 1e-6)):
        energies = {
            engine: run(engine, 0.01, scheme="rodas5p", rtol=rtol, atol=rtol / 100)[1]
            for engine in ("python", "auto")
        }
        for engine, data in energies.items():
            assert np.abs(data - ref).max() < bound * scale, (engine, rtol)
        np.testing.assert_allclose(energies["python"], energies["auto"], rtol=1e-8)


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_a_changed_state_restarts_the_steps_from_it(engine):
    """When the state handed back at a tracker time is not the interpolated one
    (changed in between), the stepper starts from it, not from its own."""
    eq = make_pde(PAIR)
    state = eq.get_initial_state(32)
    solver_cls = __import__("pde").solvers.base.SolverBase._subclasses["rosenbrock"]
    options = dict(backend="numpy", engine=engine, rtol=1e-6, atol=1e-8, t_stop=1.0)
    stepper = solver_cls(eq, **options).make_stepper(state, dt=1e-6)
    assert stepper(state, 0.0, 0.3) == pytest.approx(0.3)
    state.data *= 0.5
    moved = state.copy()
    stepper(state, 0.3, 1.0)
    fresh = solver_cls(eq, **options).make_stepper(moved, dt=1e-6)
    fresh(moved, 0.3, 1.0)
    np.testing.assert_allclose(state.data, moved.data, rtol=1e-6, atol=1e-8)
