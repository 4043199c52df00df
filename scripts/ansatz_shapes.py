"""Paper Fig. 14 (label ``comparetoNum``): the analytical ansatz against the numerical
steady shapes.

(a) x(s) and (b) y(s) of filament 1 of the symmetric pair at Bu = 1 and 2: the
numerical steady state (weakly bent branch, Newton on the reduced pair, solid) and the
ansatz of Eq. ``guess`` (:func:`bundling_pde.analysis.stability.ansatz_base_state`, dashed),
the small-Bu shape at Bu = 1 stretched so that its closest-approach point
[s_c, x_c, y_c] is that of the numerical state. eps_a = 1e-3, eps_h = 0.1, k = 3000,
q = 4 (the repulsion is below 1e-6 at these distances). Writes
``output/ansatz_shapes.png``.

Run: ``python scripts/ansatz_shapes.py [--grid-points 128]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.continuation import BundlingFamily
from bundling_pde.analysis.stability import ansatz_base_state, critical_point
from bundling_pde.io.plotting import save_figure
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene

OUT = Path(__file__).parents[1] / "output"
BU = (1.0, 2.0)
QUICK = {"grid_points": 32}  # test resolution (tests/test_scripts.py)


def main(grid_points: int = 128, out: Path = OUT) -> dict:
    """Draw the figure; return per Bu the largest |ansatz - numerical| of x and y
    (units of h0) and the numerical critical point."""
    fam = BundlingFamily(Scene.two_filaments(1.0), grid_points=grid_points)
    s = cell_centres(grid_points)
    fig, (ax_x, ax_y) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    u, result = fam.straight(), {}
    for bu, color in zip(BU, ("k", "C3"), strict=True):
        for b in np.linspace(0.25, bu, 8):  # follow the weakly bent branch
            u, _ = fam.newton(u, b)
        x, y = u.reshape(2, -1)
        crit = critical_point(s, x, y)
        xa, ya, _, _ = ansatz_base_state(bu, s, crit)
        ax_x.plot(s, x, color=color, lw=2, label=f"numerical, Bu = {bu:g}")
        ax_x.plot(s, xa, color=color, ls="--", lw=1.2, label=f"ansatz, Bu = {bu:g}")
        ax_y.plot(s, y, color=color, lw=2, label=f"numerical, Bu = {bu:g}")
        ax_y.plot(s, ya, color=color, ls="--", lw=1.2, label=f"ansatz, Bu = {bu:g}")
        ax_x.plot(crit[0], crit[1], "o", color=color, mfc="none")
        ax_y.plot(crit[0], crit[2], "o", color=color, mfc="none")
        result[bu] = {
            "x_error": float(np.abs(xa - x).max()),
            "y_error": float(np.abs(ya - y).max()),
            "critical": crit,
        }
    ax_x.set(xlabel="arclength s / L", ylabel="x / h0 (filament 1)")
    ax_y.set(xlabel="arclength s / L", ylabel="y / h0 (filament 1, base at -1/2)")
    ax_x.set_title("(a) x(s); circles: closest approach [s_c, x_c]", fontsize=9)
    ax_y.set_title("(b) y(s); circles: closest approach [s_c, y_c]", fontsize=9)
    ax_x.legend(fontsize=8)
    ax_y.legend(fontsize=8)
    fig.suptitle(
        f"Fig. 14: ansatz (dashed) against numerical steady shapes (solid), "
        f"eps_a = 1e-3, eps_h = 0.1, n = {grid_points}",
        fontsize=10,
    )
    save_figure(fig, Path(out) / "ansatz_shapes.png")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    for bu, r in main(parser.parse_args().grid_points).items():
        print(
            f"Bu = {bu:g}: max |ansatz - numerical| x {r['x_error']:.4f} h0, "
            f"y {r['y_error']:.4f} h0; s_c = {r['critical'][0]:.3f}"
        )
