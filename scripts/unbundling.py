"""Paper Figs. 12 and 13: unbundling when one or more motors reverse.

From the steady bundled state of identical filaments, the Bundling number of some
filaments changes sign at t = 0: N = 2 (+50 / -50), N = 3 (+40 / -40), and N = 6 with
the four patterns of Fig. 13 (one; two adjacent; two every-other; two opposite at -40,
the others at +40). Bu here is the per-filament number of the general equation.
Unbundling is timed as the first moment every pair of a reversed and a co-rotating
filament turns by less than 3 pi (the bundled criterion, see
``bundling_pde.diagnostics``), and compared with the bundling time from the straight
start (first moment some pair turns by 3 pi). Times are resolved to 0.001.
Writes ``output/unbundling.png``.

Run: ``python scripts/unbundling.py [--grid-points 128]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from pde import CallbackTracker

from bundling_pde.diagnostics import winding_angle
from bundling_pde.plotting import plot_shapes_3d, save_figure
from bundling_pde.run import make_pde, solve_scene
from bundling_pde.scene import Scene

OUT = Path(__file__).parents[1] / "output"
CASES = {  # name: (N, Bu, reversed filaments, 0-based)
    "N=2": (2, 50.0, [0]),
    "N=3": (3, 40.0, [0]),
    "N=6 one": (6, 40.0, [0]),
    "N=6 two adjacent": (6, 40.0, [0, 1]),
    "N=6 two every-other": (6, 40.0, [0, 2]),
    "N=6 two opposite": (6, 40.0, [0, 3]),
}
QUICK = {"grid_points": 128, "cases": ("N=2",), "t_end": 0.6}  # tests/test_scripts.py


def max_winding(eq, state, pairs) -> float:
    pos = eq.filament_positions(state)
    return max(abs(winding_angle(pos, i, j)) for i, j in pairs) / np.pi


def timed_run(scene, t_end, grid_points, pairs, state=None):
    """Run and record the largest winding (units of pi) of `pairs` over time."""
    eq = make_pde(scene, reduce=False if state is not None else None)
    record = []
    tracker = CallbackTracker(
        lambda s, t: record.append((t, max_winding(eq, s, pairs))), 0.001
    )
    run = solve_scene(
        scene,
        t_end,
        grid_points=grid_points,
        state=state,
        interval=0.01,
        steady_tol=1e-5,
        trackers=[tracker],
    )
    return run, np.array(record)


def main(
    grid_points: int = 128, cases=tuple(CASES), t_end: float = 5.0, out: Path = OUT
) -> dict:
    """Bundle, reverse, time both; draw the final shapes. Returns the times."""
    results = {}
    fig = plt.figure(figsize=(3 * len(cases), 3.3))
    for k, name in enumerate(cases):
        num, bu, reversed_ids = CASES[name]
        scene = Scene.ring(num, bu)
        pairs = [(i, j) for i in range(num) for j in range(i + 1, num)]
        bundle, rec = timed_run(scene, t_end, grid_points, pairs)
        t_bundle = rec[np.argmax(rec[:, 1] >= 3), 0]
        start = bundle.eq.expand(bundle.state) if num > 1 else bundle.state
        signs = np.ones(num)
        signs[reversed_ids] = -1
        flipped = scene.with_bundling_number(bu * signs)
        # unbundled: every reversed filament has left every co-rotating one
        mixed = [(i, j) for i, j in pairs if signs[i] != signs[j]]
        unbundle, rec = timed_run(flipped, t_end, grid_points, mixed, state=start)
        unbundled = rec[:, 1] < 3
        t_unbundle = rec[np.argmax(unbundled), 0] if unbundled.any() else np.inf
        results[name] = {
            "t_bundle": float(t_bundle),
            "t_unbundle": float(t_unbundle),
            "final": unbundle.summary(),
        }
        ax = fig.add_subplot(1, len(cases), k + 1, projection="3d")
        plot_shapes_3d(unbundle.positions, ax, title=f"{name}: reversed {reversed_ids}")
    save_figure(fig, out / "unbundling.png")
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    args = parser.parse_args()
    for name, r in main(args.grid_points).items():
        print(
            f"{name:20s} bundles in t = {r['t_bundle']:.3f}, unbundles in "
            f"t = {r['t_unbundle']:.3f}; final regime {r['final']['regime']}, "
            f"min distance {r['final']['min_distance']:.3f}"
        )
