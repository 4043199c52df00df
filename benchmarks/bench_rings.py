"""Symmetric rings: the full N-filament solve against the reduced one-filament solve.

N = 6 evenly on the circle of diameter h0, from straight to the steady state (to
t = 3 with the same solver and tolerances), side by side in one run, on n = 128, 256,
512 and 1024 points. The paper's ring number Bu_N = 40 (per filament 8, a steady
crossing) and the per-filament Bu = 40 (Bu_N = 200, a bundle) are both run. Wall
times are the best of three after a warm-up run (one-time set-up not counted; a full
solve over 2 s is run once). Accuracy: the final bending energies of the two solves;
steadiness: the full solve's final max |rate| (at n = 1024 the round-off floor,
16 eps n^4 |r|, is about 4e-3). Also printed: the accepted steps and the wall time per
step, which show where the ratio comes from (the full solve's cost per step grows
with n through its LU; the reduced one's is mostly a fixed overhead per step).

    python benchmarks/bench_rings.py [--grid-points 128 256 512 1024]
"""

from __future__ import annotations

import argparse

import numpy as np
from budget import best_of

import bundling_pde.numerics.rosenbrock  # noqa: F401
from bundling_pde.analysis.diagnostics import classify_regime
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene


def solve(scene, reduce, n, t_end=3.0):
    eq = make_pde(scene, reduce=reduce)
    state = eq.get_initial_state(n)
    kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy", ret_info=True)
    eq.solve(state, 1e-3, dt=1e-6, **kwargs)  # warm-up
    wall, (out, info) = best_of(
        lambda: eq.solve(state, t_end, dt=1e-6, rtol=1e-4, atol=1e-6, **kwargs)
    )
    return wall, eq, out, info["solver"]["steps"]


def main(grids):
    cases = {
        "Bu_N = 40 (Bu_j = 8)": Scene.ring(6, 40.0, ring_number=True),
        "Bu_j = 40 (Bu_N = 200)": Scene.ring(6, 40.0),
    }
    for n, (name, scene) in ((n, case) for n in grids for case in cases.items()):
        wall_red, eq_red, red, steps_red = solve(scene, True, n)
        wall_full, eq_full, full, steps_full = solve(scene, False, n)
        e_red = eq_red.bending_energy(red)
        e_full = eq_full.bending_energy(full)
        print(
            f"n = {n}, N = 6, {name}: reduced {wall_red:.3f} s, {steps_red} steps "
            f"({1e3 * wall_red / steps_red:.2f} ms each; "
            f"{classify_regime(eq_red.filament_positions(red))}, E_b {e_red[0]:.3f}), "
            f"full {wall_full:.3f} s, {steps_full} steps "
            f"({1e3 * wall_full / steps_full:.2f} ms each; "
            f"{classify_regime(eq_full.filament_positions(full))}, E_b "
            f"{e_full.min():.3f}..{e_full.max():.3f}, max |rate| "
            f"{np.abs(eq_full.rate_array(full.data)).max():.1e}); full / reduced = "
            f"{wall_full / wall_red:.1f}"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--grid-points", type=int, nargs="*", default=[128, 256, 512, 1024]
    )
    main(parser.parse_args().grid_points)
