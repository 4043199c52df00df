"""Guard rails: contact, crossing and non-finite states stop the run with a message."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.cli import main
from bundling_pde.model import guards
from bundling_pde.model.full import BundlingPDE
from bundling_pde.model.ring import RingPDE
from bundling_pde.model.scene import Repulsion, Scene
from bundling_pde.solve.scene import solve_scene

RADIUS = 0.01  # eps_a / eps_h for the paper's values


def pair_state(eq, n, sep):
    """Two filaments centred at the origin with separation `sep` (2, n) or (2,)."""
    state = eq.get_initial_state(n)
    half = np.broadcast_to(np.asarray(sep, dtype=float).reshape(2, -1) / 2, (2, n))
    state.data[:2] = half
    state.data[2:] = -half
    return state


def test_bending_coefficient_changes_sign_at_one_radius():
    """1 - ln(eps_h d)/ln(eps_a) vanishes at d = eps_a/eps_h; contact just above."""
    coeff = guards.bending_coefficient([0.5 * RADIUS, RADIUS, 2 * RADIUS], 1e-3, 0.1)
    assert coeff[0] < 0 and coeff[1] == pytest.approx(0, abs=1e-12) and coeff[2] > 0
    assert RADIUS < guards.contact_distance(1e-3, 0.1) < 1.01 * RADIUS


def test_hook_passes_well_separated_and_stops_contact():
    eq = BundlingPDE(Scene.two_filaments(30.0))
    state = pair_state(eq, 16, [0.0, 1.0])
    hook, data = eq.make_post_step_hook(state, "numpy")
    sep = np.zeros((2, 16))
    sep[1] = np.linspace(1.0, 1.5 * RADIUS, 16)  # closest 1.5 radii at the tip: fine
    _, data = hook(pair_state(eq, 16, sep).data, 0.1, data)
    sep[1, 12] = 0.5 * RADIUS
    with pytest.raises(guards.ContactError) as err:
        hook(pair_state(eq, 16, sep).data, 0.2, data)
    msg = str(err.value)
    assert "filaments 1 and 2" in msg and f"s = {12.5 / 16:.4g}" in msg
    assert "t = 0.2" in msg and "\n" not in msg
    assert isinstance(err.value, RuntimeError)


def test_hook_detects_passing_through_between_steps():
    """Separation reversed at one point between two accepted states."""
    eq = BundlingPDE(Scene.two_filaments(30.0))
    sep = np.zeros((2, 16))
    sep[1] = 0.5
    hook, data = eq.make_post_step_hook(pair_state(eq, 16, sep), "numpy")
    sep[1, 3] = -0.3  # filament 2 went through filament 1 at s = 3.5/16
    with pytest.raises(guards.CrossingError, match=r"filaments 1 and 2 .* s = 0\.2188"):
        hook(pair_state(eq, 16, sep).data, 0.5, data)


def test_fast_rotation_close_by_is_not_a_crossing():
    """Turning the separation by 80 degrees at 3 radii per step is allowed."""
    eq = BundlingPDE(Scene.two_filaments(30.0))
    angle = np.radians(80)
    old = np.zeros((2, 16))
    old[1] = 3 * RADIUS
    new = 3 * RADIUS * np.array([[-np.sin(angle)], [np.cos(angle)]]) * np.ones(16)
    hook, data = eq.make_post_step_hook(pair_state(eq, 16, old), "numpy")
    new_state = pair_state(eq, 16, new)
    _, recorded = hook(new_state.data, 0.1, data)  # no error, and the new state
    expected = guards.separations(eq.filament_positions(new_state))
    np.testing.assert_allclose(recorded, expected)  # is what the next step checks
    np.testing.assert_allclose(np.hypot(*recorded[0]), 3 * RADIUS)  # turned, not closer


def test_non_finite_state_names_field_and_arclength():
    eq = BundlingPDE(Scene.ring(3, 10.0))
    state = eq.get_initial_state(8)
    hook, data = eq.make_post_step_hook(state, "numpy")
    bad = state.data.copy()
    bad[3, 5] = np.nan  # y2 at s = 5.5/8
    with pytest.raises(guards.NonFiniteStateError, match=r"y2 at s = 0\.6875"):
        hook(bad, 1.25, data)
    assert "closest pair" in eq.describe_instability(bad, 1.25)


def test_ring_hook_checks_expanded_ring():
    """The reduced pair: filament 1 at |r| = d/2, so d < one radius is contact."""
    eq = RingPDE(Scene.two_filaments(30.0))
    state = eq.get_initial_state(8)
    hook, data = eq.make_post_step_hook(state, "numpy")
    close = state.data.copy()
    close[1, -1] = -0.4 * RADIUS  # tip of filament 1 near the axis: d = 0.8 radii
    with pytest.raises(guards.ContactError, match="filaments 1 and 2"):
        hook(close, 0.3, data)
    assert "0.8 radii" in eq.describe_instability(close, 0.3)


def test_numba_backend_has_no_hook_and_guards_can_be_switched_off():
    eq = BundlingPDE(Scene.two_filaments(30.0))
    state = eq.get_initial_state(8)
    with pytest.raises(NotImplementedError):
        eq.make_post_step_hook(state, "numba")
    eq.check_guards = False
    with pytest.raises(NotImplementedError):
        eq.make_post_step_hook(state, "numpy")


@pytest.mark.parametrize("reduce", [None, False])
def test_run_without_repulsion_stops_at_contact(reduce):
    """Bu = 60 without repulsion squeezes the pair to one radius: stop, not stall."""
    scene = Scene.two_filaments(60.0, repulsion=None)
    with pytest.raises(guards.ContactError, match=r"filaments 1 and 2 touch at s ="):
        solve_scene(scene, 1.0, grid_points=32, reduce=reduce)


def test_default_repulsion_keeps_crossing_clear_of_guards():
    """Bu = 30 with the default repulsion crosses over at ~7 radii: no guard fires."""
    run = solve_scene(Scene.two_filaments(30.0), 1.0, grid_points=32, interval=0.5)
    assert run.summary()["regime"] == "crossing"
    assert run.distance.minimum > 3 * RADIUS


def test_explicit_step_far_above_limit_is_stopped():
    """py-pde's Euler at 50x its stability limit h^4/40 diverges: a guard stops it."""
    eq = RingPDE(Scene.two_filaments(30.0))
    state = eq.get_initial_state(16)
    with pytest.raises(guards.IllPosedError):
        eq.solve(
            state,
            0.01,
            dt=50 / 40 / 16**4,
            solver="euler",
            backend="numpy",
            tracker=None,
        )


def test_solver_instability_message_says_where():
    """Step collapse in our solver reports the closest pair (describe_instability)."""
    from bundling_pde.numerics.rosenbrock import SolverInstability

    scene = Scene.two_filaments(60.0, repulsion=Repulsion(strength=3000))
    with pytest.raises(SolverInstability, match="closest pair: filaments 1 and 2"):
        solve_scene(scene, 1.0, grid_points=32, dt=0.5, dt_min=0.1)


def test_cli_contact_is_one_line_exit_1(tmp_path, capsys):
    path = tmp_path / "contact.toml"
    path.write_text(
        "[[filament]]\nbase = [0.0, -0.5]\nbu = 60\n\n"
        "[[filament]]\nbase = [0.0, 0.5]\nbu = 60\n\n"
        "[repulsion]\nstrength = 0\n"
    )
    code = main(["run", str(path), "--t-end", "1", "--grid-points", "32"])
    err = capsys.readouterr().err
    assert code == 1
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "filaments 1 and 2 touch" in err and "t =" in err
