"""The PDE classes: numba = numpy, Jacobian = finite differences, symmetries."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.model.factory import make_pde
from bundling_pde.model.full import BundlingPDE
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.ring import RingPDE, beta_n
from bundling_pde.model.scene import Repulsion, Scene
from bundling_pde.solve.scene import solve_scene

ASYMMETRIC = Scene([[0, -0.5], [0.1, 0.5], [0.6, 0.1]], [30, 20, -10])


def perturbed(eq, n, rng, amplitude=0.1):
    state = eq.get_initial_state(n)
    s = state.grid.axes_coords[0]
    state.data += amplitude * rng.normal(size=state.data.shape) * s**2
    return state


def fd_jacobian(eq, state, eps=1e-7):
    y = state.data.ravel().copy()
    jac = np.zeros((y.size, y.size))
    for k in range(y.size):
        yp, ym = y.copy(), y.copy()
        yp[k] += eps
        ym[k] -= eps
        fp = eq.rate_array(yp.reshape(state.data.shape), 0)
        fm = eq.rate_array(ym.reshape(state.data.shape), 0)
        jac[:, k] = (fp - fm).ravel() / (2 * eps)
    return jac


@pytest.mark.parametrize(
    "eq",
    [
        BundlingPDE(ASYMMETRIC),
        BundlingPDE(ASYMMETRIC.with_bundling_number([5, 0, 1])),
        RingPDE(Scene.ring(3, 20)),
        RingPDE(Scene.two_filaments(30, bending_coupling=False)),
    ],
)
def test_numba_matches_numpy(eq, rng):
    state = perturbed(eq, 48, rng)
    rhs = eq.make_pde_rhs(state, backend="numba")
    scale = np.abs(eq.evolution_rate(state).data).max()
    eq.check_rhs_consistency(rhs, state, tol=1e-12 * scale)


@pytest.mark.parametrize(
    "scene",
    [
        ASYMMETRIC,
        ASYMMETRIC.with_bundling_number([1, 2, 3]),
        Scene.ring(4, 10, repulsion=Repulsion(6, 1e3)),
        Scene.two_filaments(10, repulsion=None, bending_coupling=False),
    ],
)
@pytest.mark.parametrize("reduce", [False, None])
def test_jacobian_matches_finite_differences(scene, reduce, rng):
    eq = make_pde(scene, reduce=reduce)
    state = perturbed(eq, 12, rng, amplitude=0.05)
    jac = eq.jacobian(state.data).toarray()
    ref = fd_jacobian(eq, state)
    assert np.abs(jac - ref).max() < 1e-6 * np.abs(ref).max()


def test_terms_switched_off_are_absent(rng):
    """Without repulsion and coupling the rate is exactly -d4 r + rotlet."""
    scene = Scene.two_filaments(7.0, repulsion=None, bending_coupling=False)
    eq = BundlingPDE(scene)
    state = perturbed(eq, 24, rng)
    full = BundlingPDE(Scene.two_filaments(7.0))
    pos = eq.filament_positions(state)
    rate = eq.evolution_rate(state).data.reshape(pos.shape)
    assert not np.allclose(full.evolution_rate(state).data.reshape(pos.shape), rate)
    d4 = clamped_free_operators(24).fourth_derivative(pos, scene.bases)
    delta = pos[0] - pos[1]
    d2 = (delta**2).sum(0)
    expected0 = -d4[0] + 7.0 * np.stack([-delta[1], delta[0]]) / d2
    np.testing.assert_allclose(rate[0], expected0, rtol=1e-12, atol=1e-12)


def test_two_identical_filaments_stay_antisymmetric():
    """r1 + r2 = 0 in the plane for two identical filaments, solved in full."""
    run = solve_scene(Scene.two_filaments(30), 0.06, grid_points=48, reduce=False)
    pos = run.positions
    assert np.abs(pos[0]).max() > 0.3  # it moved a lot (into the crossing)
    assert np.abs(pos[0] + pos[1]).max() < 1e-8


def test_reduced_pair_equals_full_solve():
    """The paper's symmetric equation gives the full two-filament result."""
    scene = Scene.two_filaments(2.0)
    full = solve_scene(scene, 0.5, grid_points=48, reduce=False, rtol=1e-6, atol=1e-9)
    red = solve_scene(scene, 0.5, grid_points=48, rtol=1e-6, atol=1e-9)
    assert isinstance(red.eq, RingPDE) and isinstance(full.eq, BundlingPDE)
    np.testing.assert_allclose(red.positions, full.positions, atol=1e-7)


@pytest.mark.parametrize("num", [3, 4, 6])
def test_reduced_ring_rate_equals_full_rate(num, rng):
    """Eq. eq:finalN equals the full N-filament rate on a symmetric state."""
    scene = Scene.ring(num, 12.0)
    ring, full = RingPDE(scene), BundlingPDE(scene)
    state = perturbed(ring, 24, rng)
    expanded = ring.expand(state)
    rate_full = full.evolution_rate(expanded).data.reshape(num, 2, -1)
    rate_ring = ring.evolution_rate(state).data
    np.testing.assert_allclose(rate_full[0], rate_ring, rtol=1e-9, atol=1e-9)


def test_beta_n_values():
    assert beta_n(2) == pytest.approx(-np.log(2))
    # N = 3: two neighbours at 120 degrees, cos = -1/2, distance sqrt(3)
    assert beta_n(3) == pytest.approx(-np.log(np.sqrt(3)))


def test_make_pde_reduces_only_symmetric_scenes():
    assert isinstance(make_pde(Scene.two_filaments(3)), RingPDE)
    assert isinstance(make_pde(Scene.ring(5, 3)), RingPDE)
    assert isinstance(make_pde(ASYMMETRIC), BundlingPDE)
    assert isinstance(
        make_pde(Scene.two_filaments(3).with_bundling_number([3, -3])), BundlingPDE
    )
    with pytest.raises(ValueError, match="ring"):
        make_pde(ASYMMETRIC, reduce=True)


@pytest.mark.parametrize("num", [3, 4, 6])
def test_reduced_ring_solve_equals_full_solve(num):
    """Eq. eq:finalN solved as one filament gives the full N-filament solve."""
    scene = Scene.ring(num, 60.0, ring_number=True)
    kwargs = {"grid_points": 32, "rtol": 1e-7, "atol": 1e-9}
    red = solve_scene(scene, 0.05, **kwargs)
    full = solve_scene(scene, 0.05, reduce=False, **kwargs)
    assert isinstance(red.eq, RingPDE) and isinstance(full.eq, BundlingPDE)
    assert np.abs(red.positions[0] - scene.bases[0][:, None]).max() > 0.1  # it moved
    np.testing.assert_allclose(red.positions, full.positions, atol=1e-6)


def test_time_dependence_reaches_every_path(rng):
    """A protocol's Bu(t) is seen by the numpy rate, the compiled rate and the
    Jacobian alike: in the tumble the rotlet of the reversed filament flips."""
    from bundling_pde.model.protocols import RotationProtocol

    prot = RotationProtocol.run_and_tumble(
        [30, 20, -10], reversed_filaments=[0], run_time=0.5, tumble_time=0.2, cycles=1
    )
    eq = BundlingPDE(ASYMMETRIC, protocol=prot)
    assert eq.explicit_time_dependence
    state = perturbed(eq, 24, rng)
    compiled = eq.make_pde_rhs(state, backend="numba")
    steady_eq = BundlingPDE(ASYMMETRIC.with_bundling_number([-30, 20, -10]))
    for t in (0.1, 0.6):
        ref = eq.rate_array(state.data, t)
        np.testing.assert_allclose(compiled(state.data, t), ref, rtol=1e-12, atol=1e-9)
    # in the tumble the protocol PDE is the scene with filament 1 reversed
    np.testing.assert_allclose(
        eq.rate_array(state.data, 0.6), steady_eq.rate_array(state.data, 0)
    )
    np.testing.assert_allclose(
        eq.jacobian(state.data, 0.6).toarray(),
        steady_eq.jacobian(state.data, 0).toarray(),
    )
    assert not np.allclose(
        eq.rate_array(state.data, 0.1), steady_eq.rate_array(state.data, 0)
    )


def test_a_subclass_cannot_override_the_bundling_numbers():
    with pytest.raises(TypeError, match="protocol="):

        class Wrong(BundlingPDE):  # noqa: F841
            def bundling_numbers(self, t):
                return np.zeros(3)
