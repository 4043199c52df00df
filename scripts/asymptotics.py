"""Paper Fig. 13 (label ``base``): small-Bu asymptotics against numerical steady states.

(a) x(s) and y(s) + 1/2 of filament 1 for Bu = 1 and 2, numerical (Newton on the
reduced pair) against Bu x1 and Bu^2 y2; (b) the rescaled distance
1 - (d - 1)/(d_min - 1) against s/s_c. Writes ``output/asymptotics.png``.

Run: ``python scripts/asymptotics.py [--grid-points 128]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.asymptotics import small_bu_shape
from bundling_pde.analysis.continuation import BundlingFamily
from bundling_pde.analysis.stability import critical_point
from bundling_pde.io.plotting import save_figure
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene

OUT = Path(__file__).parents[1] / "output"
QUICK = {"grid_points": 32}  # test resolution (tests/test_scripts.py)


def main(grid_points: int = 128, out: Path = OUT) -> dict:
    """Draw the figure; return the largest deviation from the asymptotics per Bu."""
    fam = BundlingFamily(Scene.two_filaments(1.0), grid_points=grid_points)
    s = cell_centres(grid_points)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8), layout="constrained")
    u, result = fam.straight(), {}
    for bu, ls in ((1.0, "-"), (2.0, "--")):
        for b in np.linspace(0.25, bu, 8):  # follow the weakly bent branch
            u, _ = fam.newton(u, b)
        x, y = u.reshape(2, -1)
        xa, ya = small_bu_shape(bu, s)
        ax1.plot(s, x, "k" + ls, lw=2.5, label=f"x numerical, Bu = {bu:g}")
        ax1.plot(s, xa, "r" + ls, lw=1, label=f"x asymptotic Bu x1, Bu = {bu:g}")
        ax1.plot(s, y + 0.5, "C0" + ls, lw=2.5, label=f"y + 1/2 numerical, Bu = {bu:g}")
        ax1.plot(
            s,
            ya + 0.5,
            "C1" + ls,
            lw=1,
            label=f"y + 1/2 asymptotic Bu$^2$ y2, Bu = {bu:g}",
        )
        d = 2 * np.hypot(x, y)
        s_c, _, _ = critical_point(s, x, y)
        ax2.plot(s / s_c, 1 - (d - 1) / (d.min() - 1), "k" + ls, label=f"Bu = {bu:g}")
        result[bu] = {
            "x_error": float(np.abs(x - xa).max() / np.abs(xa).max()),
            "y_error": float(np.abs(y - ya).max() / np.abs(ya + 0.5).max()),
            "s_c": s_c,
        }
    ax1.set(xlabel="arclength s / L", ylabel="deflection of filament 1 / h0")
    ax1.set_title(
        "(a) numerical (thick) and asymptotic (thin); solid Bu = 1, dashed Bu = 2",
        fontsize=9,
    )
    ax1.legend(fontsize=7, ncol=1)
    ax2.set(xlabel="$s/s_c$", ylabel=r"$1 - (d-1)/(d_{\min}-1)$")
    ax2.set_title("(b) distance rescaled by the closest approach at $s_c$", fontsize=9)
    ax2.legend()
    save_figure(fig, Path(out) / "asymptotics.png")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    print(main(parser.parse_args().grid_points))
