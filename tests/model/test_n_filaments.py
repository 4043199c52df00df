"""N filaments: asymmetric arrangement, unbundling and run-and-tumble protocols."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.analysis.diagnostics import pair_distances, winding_angle
from bundling_pde.io.trackers import WindingTracker
from bundling_pde.model.factory import make_pde
from bundling_pde.model.full import BundlingPDE
from bundling_pde.model.protocols import RotationProtocol
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene


def test_protocol_is_piecewise_constant_and_validated():
    prot = RotationProtocol.run_and_tumble(
        [50, 40], reversed_filaments=[1], run_time=1.0, tumble_time=0.5, cycles=2
    )
    np.testing.assert_array_equal(prot(0.5), [50, 40])
    np.testing.assert_array_equal(prot(1.2), [50, -40])
    np.testing.assert_array_equal(prot(1.6), [50, 40])
    np.testing.assert_array_equal(prot(2.7), [50, -40])
    np.testing.assert_array_equal(prot(9.0), [50, 40])
    with pytest.raises(ValueError, match="times"):
        RotationProtocol([0.5, 1.0], [[1], [2]])
    with pytest.raises(ValueError, match="cycles"):
        RotationProtocol.run_and_tumble(
            [1], reversed_filaments=[0], run_time=1, tumble_time=1, cycles=0
        )
    with pytest.raises(ValueError, match="protocol drives"):
        BundlingPDE(Scene.ring(3, 1.0), protocol=prot)


def winding_record(eq, scene, t_end, pairs, n=48, state=None):
    """Rows (t, |winding| / pi of each pair) every 0.005 of a run (WindingTracker)."""
    tracker = WindingTracker(eq, 0.005, pairs=pairs)
    solve_scene(
        scene,
        t_end,
        grid_points=n,
        protocol=eq.protocol,  # the PDE make_pde builds: the class of eq
        state=state,
        interval=0.01,
        trackers=[tracker],
    )
    return np.c_[tracker.times, tracker.windings]


@pytest.mark.slow
def test_run_and_tumble_bundles_and_unbundles_repeatedly():
    """Each run bundles (winding >= 3 pi), each tumble unbundles (< 3 pi)."""
    scene = Scene.two_filaments(50.0)
    prot = RotationProtocol.run_and_tumble(
        [50, 50], reversed_filaments=[0], run_time=0.5, tumble_time=0.1, cycles=1
    )
    eq = BundlingPDE(scene, protocol=prot)
    rec = winding_record(eq, scene, 1.1, [(0, 1)], n=48)
    for t_end_of_phase, bundled in [(0.5, True), (0.6, False), (1.1, True)]:
        w = rec[np.argmin(np.abs(rec[:, 0] - t_end_of_phase)), 1]
        assert (w >= 3) == bundled, (t_end_of_phase, w)


@pytest.mark.slow
def test_unbundling_is_faster_than_bundling():
    """N = 2 at Bu = 50: reversing one motor unwraps the bundle far faster than
    the pair bundled from straight (paper Sec. unbundling)."""
    scene = Scene.two_filaments(50.0)
    eq = make_pde(scene)
    rec = winding_record(eq, scene, 0.6, [(0, 1)], n=48)
    t_bundle = rec[np.argmax(rec[:, 1] >= 3), 0]
    assert rec[-1, 1] >= 3 and t_bundle > 0.1
    run = solve_scene(scene, 0.6, grid_points=48)
    start = run.eq.expand(run.state)
    flipped = scene.with_bundling_number([-50, 50])
    rec2 = winding_record(make_pde(flipped), flipped, 0.1, [(0, 1)], n=48, state=start)
    assert rec2[0, 1] >= 3
    t_unbundle = rec2[np.argmax(rec2[:, 1] < 3), 0]
    assert 0 < t_unbundle < t_bundle / 5


def test_one_reversed_filament_of_six_stays_in_the_bundle():
    """N = 6 at Bu_j = 40 with one motor reversed (Fig. 12a): the rotlet on a filament
    carries the source's Bu, so the reversed filament still feels the swirl of the
    five others and ends in a steady state still wound and in contact (measured
    0.038-0.039 h0, 6.9-7.0 pi at n = 64, 96), unlike the pair, which separates."""
    scene = Scene.ring(6, 40.0)
    bundle = solve_scene(scene, 3.0, grid_points=64, steady_tol=1e-5)
    assert bundle.summary()["regime"] == "bundled"
    signs = np.ones(6)
    signs[0] = -1
    run = solve_scene(
        scene.with_bundling_number(40 * signs),
        2.0,
        grid_points=64,
        state=bundle.eq.expand(bundle.state),
        steady_tol=1e-5,
        reduce=False,
    )
    assert run.steady.reached
    pos = run.positions
    dists = pair_distances(pos)
    dist = min(dists[(0, j)].min() for j in range(1, 6))
    wind = max(abs(winding_angle(pos, 0, j)) for j in range(1, 6)) / np.pi
    assert dist < 0.1 and wind > 3


def test_asymmetric_closest_pair_bundles_first_then_with_the_third():
    """Paper Fig. 10, bases [0, -0.05 L], [0, 0.25 L], [0, 0.05 L] at Bu = 30, read
    with eps_h = 0.3 (the largest spacing, h0 = 0.3 L; see scripts/n_filaments.py):
    filaments 1 and 3 (closest) cross and bundle first, then filament 2 bundles with
    both (every pair wound by 3 pi or more)."""
    scene = Scene([[0, -1 / 6], [0, 5 / 6], [0, 1 / 6]], 30.0, eps_h=0.3)
    pairs = [(0, 2), (0, 1), (1, 2)]  # closest pair first
    rec = winding_record(make_pde(scene), scene, 0.1, pairs, n=128)
    cross = [rec[np.argmax(rec[:, k + 1] >= 0.75), 0] for k in range(3)]
    bundle = [rec[np.argmax(rec[:, k + 1] >= 3), 0] for k in range(3)]
    assert all(w >= 3 for w in rec[-1, 1:])  # all three bundled together
    assert cross[0] < min(cross[1:]) and bundle[0] < min(bundle[1:])
