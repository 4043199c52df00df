"""The symmetric ring of the nonlocal model solved as one filament (NonlocalRingPDE).

Filament 1 of the reduced ring must move exactly as filament 1 of the full
NonlocalPDE does at the expanded state: rate, Jacobian (chained through the
rotations), Newton's steady state and a time run.
"""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.analysis.continuation import continue_branch, leading_eigenvalues
from bundling_pde.model import guards
from bundling_pde.model.factory import make_pde
from bundling_pde.model.full import BundlingPDE
from bundling_pde.model.nonlocal_model import NonlocalPDE
from bundling_pde.model.nonlocal_ring import NonlocalRingPDE
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.protocols import RotationProtocol
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.linsolve import as_dense, is_dense
from bundling_pde.numerics.newton import newton_steady_state
from bundling_pde.solve.scene import solve_scene

N_POINTS = 24


def bent(eq, n: int, rng, amplitude: float = 0.08) -> np.ndarray:
    """Filament 1 straight plus a smooth random clamped bend a s^2 + b s^3."""
    s = cell_centres(n)
    data = np.array(eq.get_initial_state(n).data)
    rows = (data.shape[0], 1)
    return data + amplitude * (
        rng.normal(size=rows) * s**2 + rng.normal(size=rows) * s**3
    )


def state_of(eq, data: np.ndarray):
    """The state of `eq` holding `data`."""
    state = eq.get_initial_state(data.shape[-1])
    state.data[:] = data
    return state


def both(scene: Scene) -> tuple[NonlocalRingPDE, NonlocalPDE]:
    reduced, full = make_pde(scene), make_pde(scene, reduce=False)
    assert type(reduced) is NonlocalRingPDE and type(full) is NonlocalPDE
    return reduced, full


def chained(eq: NonlocalRingPDE, jac_full: np.ndarray, n: int) -> np.ndarray:
    r"""d rate_1 / d r_1 of the full Jacobian at a ring state: the sum over j of
    its block (1, j) times :math:`R_j` (r_j = R_j r_1)."""
    rows = jac_full[: 2 * n]
    return sum(
        rows[:, 2 * j * n : 2 * (j + 1) * n] @ np.kron(rot, np.eye(n))
        for j, rot in enumerate(eq._rotations)
    )


def assert_same_model(scene: Scene, rng, n: int = N_POINTS) -> None:
    """Rate and Jacobian of the reduced ring equal the full model's to 1e-12."""
    reduced, full = both(scene)
    data = bent(reduced, n, rng)
    expanded = np.array(reduced.expand(state_of(reduced, data)).data)
    rate_full = full.rate_array(expanded)
    rate = reduced.rate_array(data)
    scale = np.abs(rate_full).max()
    assert np.abs(rate - rate_full[:2]).max() <= 1e-12 * scale
    # the full model is symmetric too: filament j moves as filament 1 turned
    rotated = reduced._rotations @ rate
    assert np.abs(rotated - rate_full.reshape(-1, 2, n)).max() < 1e-8 * scale
    jac = reduced.jacobian(data)
    assert jac.shape == (2 * n, 2 * n)
    want = chained(reduced, as_dense(full.jacobian(expanded)), n)
    assert np.abs(as_dense(jac) - want).max() <= 1e-12 * np.abs(want).max()


@pytest.mark.parametrize("num", [2, 3, 6])
def test_rate_and_jacobian_equal_the_full_model(num, rng):
    scene = Scene.ring(num, 20.0, eps_h=0.1, hydrodynamics_model="nonlocal")
    assert scene.repulsion_active and scene.bending_coupling
    assert_same_model(scene, rng)


@pytest.mark.slow  # each variant compiles its own pair kernels (about 10 s)
@pytest.mark.parametrize(
    "options",
    [
        {"hydrodynamics_model": "rotlet"},
        {"hydrodynamics_model": "stokeslet"},
        {"hydrodynamics_model": "straight"},
        {"hydrodynamics_model": "nonlocal", "bending_coupling": False},
    ],
    ids=["rotlet", "stokeslet", "straight", "no-coupling"],
)
def test_model_variants_equal_the_full_model(options, rng):
    assert_same_model(Scene.ring(3, 20.0, eps_h=0.1, **options), rng)


def test_still_ring_has_no_rotlet(rng):
    """Bu = 0: the images only drag (stokeslet) and repel, so filament 1 (base at
    (0, -1/2)) starts straight outward, with no turn (the rotlet's x velocity)."""
    scene = Scene.ring(4, 0.0, eps_h=0.1, hydrodynamics_model="nonlocal")
    assert_same_model(scene, rng)
    straight = make_pde(scene).get_initial_state(N_POINTS).data
    rate = make_pde(scene).rate_array(straight)
    assert np.abs(rate[0]).max() < 1e-12 and rate[1].max() < 0
    turning = make_pde(scene.with_bundling_number(5.0)).rate_array(straight)
    assert turning[0].max() > 1e-3


def test_straight_kernels_keep_a_banded_jacobian(rng):
    """With no nonlocal kernel the Jacobian keeps the seven bands (as the full
    model's), with a nonlocal one it is the dense 2n x 2n matrix."""
    n = N_POINTS
    straight = make_pde(Scene.ring(3, 20.0, hydrodynamics_model="straight"))
    dense = make_pde(Scene.ring(3, 20.0, hydrodynamics_model="nonlocal"))
    assert straight.jacobian(bent(straight, n, rng)).nnz == 4 * (7 * n - 12)
    assert is_dense(dense.jacobian(bent(dense, n, rng)))


def test_jacobian_matches_finite_differences(rng):
    """The six-filament ring (all five images) against central differences."""
    scene = Scene.ring(6, 40.0, eps_h=0.1, hydrodynamics_model="nonlocal")
    eq = make_pde(scene)
    n = 12
    data = bent(eq, n, rng, amplitude=0.05)
    y = data.ravel()
    jac = as_dense(eq.jacobian(data))
    eps = 1e-7
    fd = np.empty_like(jac)
    for k in range(y.size):
        step = np.zeros_like(y)
        step[k] = eps
        up = eq.rate_array((y + step).reshape(data.shape))
        down = eq.rate_array((y - step).reshape(data.shape))
        fd[:, k] = (up - down).ravel() / (2 * eps)
    assert np.abs(jac - fd).max() < 1e-6 * np.abs(fd).max()


def test_newton_steady_pair_equals_the_full_pair():
    scene = Scene.two_filaments(2.0, hydrodynamics_model="nonlocal")
    reduced, full = both(scene)
    n = 16
    red, info = newton_steady_state(reduced, reduced.get_initial_state(n))
    whole, info_full = newton_steady_state(full, full.get_initial_state(n))
    assert info["residual"] < 1e-7 and info_full["residual"] < 1e-7
    expanded = reduced.expand(red).data
    assert np.abs(whole.data - expanded).max() < 1e-9
    assert np.abs(expanded - full.get_initial_state(n).data).max() > 0.01  # bent


def test_time_run_equals_the_full_run():
    """The N = 3 ring from straight with the Rosenbrock solver, reduced and full,
    to t = 0.05: the same state to the solver's tolerance."""
    scene = Scene.ring(3, 20.0, hydrodynamics_model="nonlocal")
    opts = dict(
        grid_points=16, interval=0.05, solver="rosenbrock", rtol=1e-7, atol=1e-9
    )
    red = solve_scene(scene, 0.05, **opts)
    full = solve_scene(scene, 0.05, reduce=False, **opts)
    assert red.eq.reduced and not full.eq.reduced
    moved = np.abs(full.positions - scene.bases[:, :, None]).max()
    assert moved > 0.01
    assert np.abs(red.positions - full.positions).max() < 1e-6 * moved
    np.testing.assert_allclose(
        red.energy.energies[-1], full.energy.energies[-1], rtol=1e-6
    )


def test_make_pde_reduces_nonlocal_rings():
    ring = Scene.ring(3, 20.0, hydrodynamics_model="nonlocal")
    assert type(make_pde(ring)) is NonlocalRingPDE
    assert type(make_pde(ring, reduce=True)) is NonlocalRingPDE
    assert type(make_pde(ring, reduce=False)) is NonlocalPDE
    eq = make_pde(ring)
    assert eq.reduced and eq.labels == ["x1", "y1"] and eq.num_filaments == 3
    uneven = ring.with_bundling_number([20.0, 20.0, -20.0])
    assert type(make_pde(uneven)) is NonlocalPDE
    with pytest.raises(ValueError, match="^reduce=True needs a symmetric ring"):
        make_pde(uneven, reduce=True)
    protocol = RotationProtocol([0.0, 1.0], [[20.0] * 3, [10.0] * 3])
    with pytest.raises(ValueError, match="^protocol: the nonlocal model"):
        make_pde(ring, protocol=protocol)


def test_ring_state_and_diagnostics(rng):
    """expand, filament positions, bending energy and the guards see the ring."""
    scene = Scene.ring(3, 20.0, eps_h=0.1, hydrodynamics_model="nonlocal")
    reduced, full = both(scene)
    n = N_POINTS
    state = state_of(reduced, bent(reduced, n, rng))
    whole = reduced.expand(state)
    assert [f.label for f in whole] == scene.labels
    np.testing.assert_array_equal(reduced.filament_positions(state)[0], state.data)
    np.testing.assert_allclose(
        reduced.bending_energy(state), full.bending_energy(whole), rtol=1e-12
    )
    energy = reduced.bending_energy(state)
    assert np.ptp(energy) < 1e-12 * energy.max() and energy.max() > 0
    np.testing.assert_allclose(
        reduced.hydrodynamic_rate(state.data),
        full.hydrodynamic_rate(whole.data),
        rtol=0,
        atol=1e-10 * np.abs(full.hydrodynamic_rate(whole.data)).max(),
    )
    bad = np.array(state.data)
    bad[0, 4] = np.nan
    assert reduced.describe_instability(bad, 0.5).startswith(
        "the state is not finite at t = 0.5: 1 NaN/Inf entries, first in x1"
    )
    hook, sep = reduced.make_post_step_hook(state, "numpy")
    with pytest.raises(guards.NonFiniteStateError):
        hook(bad, 0.5, sep)


@pytest.mark.slow  # compiles the kernels without a rotlet (the family at Bu = 0)
def test_full_spectrum_of_a_nonlocal_branch_is_the_nonlocal_one():
    """Continuing the nonlocal pair reduces it; full_spectrum takes the eigenvalues
    of the full nonlocal PDE at the expanded state (not of the local model)."""
    scene = Scene.two_filaments(1.0, hydrodynamics_model="nonlocal")
    branch = continue_branch(
        scene, bu_start=1.0, bu_max=1.2, grid_points=16, full_spectrum=True,
        num_eigenvalues=2, max_steps=3,
    )  # fmt: skip
    fam = branch.family
    assert fam.reduced and type(fam.eq1) is NonlocalRingPDE
    state = fam.eq1.expand(fam.state(branch.states[-1]))
    at = fam.scene_at(branch.bu[-1])
    want = leading_eigenvalues(NonlocalPDE(at).jacobian(state.data), 2)
    np.testing.assert_allclose(branch.eigenvalues[-1], want, rtol=1e-8)
    local = leading_eigenvalues(BundlingPDE(at).jacobian(state.data), 2)
    assert np.abs(local - want).max() > 1e-3 * np.abs(want).max()
