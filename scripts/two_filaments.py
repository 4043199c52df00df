"""Paper Figs. 4-6: two filaments at Bu = 2, 30, 60 in time, and steady shapes.

Fig. 4/5: shapes at four times and E_b(t) for Bu = 2 (weakly bent), 30 (crossing) and
60 (bundled). Fig. 6: the final shapes for Bu = 2, 10, 30, 45, 60. Writes
``output/two_filaments_dynamics.png`` and ``output/two_filaments_steady.png``.

Run: ``python scripts/two_filaments.py [--grid-points 128] [--t-end 6]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
from pde import CallbackTracker

from bundling_pde.plotting import plot_bending_energy, plot_shapes_3d, save_figure
from bundling_pde.run import make_pde, solve_scene
from bundling_pde.scene import Scene

OUT = Path(__file__).parents[1] / "output"
DYNAMICS = (2.0, 30.0, 60.0)
STEADY = (2.0, 10.0, 30.0, 45.0, 60.0)
SNAPSHOTS = (0.01, 0.03, 0.1)
QUICK = {"grid_points": 64, "t_end": 1.0}  # test resolution (tests/test_scripts.py)


def run(bu: float, t_end: float, grid_points: int):
    """Solve the symmetric pair from straight, keeping snapshots for the figure."""
    scene = Scene.two_filaments(bu)
    eq = make_pde(scene)
    snaps = []

    def keep(state, t):
        snaps.append((t, eq.filament_positions(state)))

    result = solve_scene(
        scene,
        t_end,
        grid_points=grid_points,
        interval=0.01,
        trackers=[CallbackTracker(keep, SNAPSHOTS)],
    )
    return result, snaps


def main(grid_points: int = 128, t_end: float = 6.0, out: Path = OUT) -> dict:
    """Draw both figures; return the final summary for each Bu."""
    results = {bu: run(bu, t_end, grid_points) for bu in sorted(set(DYNAMICS + STEADY))}
    fig = plt.figure(figsize=(13, 9))
    cols = len(SNAPSHOTS) + 2
    for row, bu in enumerate(DYNAMICS):
        result, snaps = results[bu]
        frames = snaps + [(result.t, result.positions)]
        for k, (t, pos) in enumerate(frames):
            ax = fig.add_subplot(
                len(DYNAMICS), cols, row * cols + k + 1, projection="3d"
            )
            plot_shapes_3d(pos, ax, title=f"Bu = {bu:g}, t = {t:.3g}")
        ax = fig.add_subplot(len(DYNAMICS), cols, row * cols + cols)
        plot_bending_energy(result.energy.times, result.energy.data, ax)
        ax.set_title(f"Bu = {bu:g}", fontsize=9)
    save_figure(fig, out / "two_filaments_dynamics.png")
    fig = plt.figure(figsize=(14, 3.2))
    for k, bu in enumerate(STEADY):
        result, _ = results[bu]
        ax = fig.add_subplot(1, len(STEADY), k + 1, projection="3d")
        summary = result.summary()
        plot_shapes_3d(
            result.positions,
            ax,
            title=f"Bu = {bu:g}: {summary['regime']}, t = {result.t:.3g}",
        )
    save_figure(fig, out / "two_filaments_steady.png")
    return {bu: results[bu][0].summary() for bu in results}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--t-end", type=float, default=6.0)
    args = parser.parse_args()
    for bu, summary in main(args.grid_points, args.t_end).items():
        print(
            f"Bu = {bu:5g}: {summary['regime']:9s} E_b = {summary['bending_energy'][0]:8.3f}"
            f"  d_min = {summary['min_distance']:.4f}  residual {summary['residual']:.1e}"
        )
