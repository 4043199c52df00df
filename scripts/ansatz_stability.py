"""Paper Fig. 15 (label ``EIVs``): leading eigenvalue of the linearised ansatz against Bu.

Beside it, the leading eigenvalue of the numerical steady state (RingPDE Jacobian)
along the weakly bent branch, which vanishes at the fold. Past the fold (Bu = 2.108)
no steady bent state exists, so the ansatz's closest-approach point [s_c, x_c, y_c]
is extrapolated (cubic in Bu fitted on [0.5, 2], :mod:`bundling_pde.analysis.stability`): the
kink at Bu = 2 is where interpolation of the tracked points hands over to that
extrapolation, and the rise, zero, peak and fall beyond it belong to the
extrapolated shapes, not to any steady state. The part past the fold is drawn dashed
and shaded. Writes ``output/ansatz_stability.png``.

Run: ``python scripts/ansatz_stability.py [--grid-points 128] [--intervals 200]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.analysis.stability import (
    ansatz_leading_eigenvalues,
    critical_point_track,
    zero_crossing,
)
from bundling_pde.io.plotting import save_figure
from bundling_pde.model.scene import Scene

OUT = Path(__file__).parents[1] / "output"
QUICK = {"grid_points": 32, "intervals": 40}  # test resolution (tests/test_scripts.py)


def main(grid_points: int = 128, intervals: int = 200, out: Path = OUT) -> dict:
    """Draw the figure; return the zero crossing of the ansatz and the fold."""
    track = critical_point_track(np.linspace(0.1, 2.2, 85), grid_points=grid_points)
    bu = np.linspace(1.0, 3.2, 89)
    sigma = ansatz_leading_eigenvalues(bu, track, intervals=intervals).real
    branch = continue_branch(
        Scene.two_filaments(1.0),
        bu_start=1.0,
        bu_max=3.0,
        grid_points=grid_points,
        max_folds=1,
    )
    ev = np.array([e[0].real for e in branch.eigenvalues])
    fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    fold = branch.folds[0].bu if branch.folds else 2.108
    tracked = bu <= 2.0  # interpolated between tracked steady states
    ax.plot(
        bu[tracked],
        sigma[tracked],
        "k-",
        label="ansatz, shapes from tracked steady states",
    )
    ax.plot(
        bu[~tracked],
        sigma[~tracked],
        "k--",
        label="ansatz, extrapolated shapes (cubic fit on [0.5, 2])",
    )
    ax.plot(branch.bu, ev, "C0-", label="numerical steady state (Jacobian)")
    ax.axvspan(fold, bu.max(), color="0.92", zorder=0)
    ax.text(
        fold + 0.03,
        0.95,
        f"no steady bent state\npast the fold, Bu > {fold:.3f}",
        transform=ax.get_xaxis_transform(),
        va="top",
        fontsize=8,
    )
    crossing = zero_crossing(bu, sigma)
    ax.axhline(0, color="grey", lw=0.5)
    if np.isfinite(crossing):
        ax.axvline(
            crossing,
            color="r",
            ls="-.",
            lw=0.8,
            label=f"ansatz turns unstable, Bu = {crossing:.3f}",
        )
    ax.set(
        xlabel="Bu", ylabel=r"largest real part of the eigenvalue, Re $\sigma_{\max}$"
    )
    ax.set_title(
        "Fig. 15: stability of the linearised ansatz; kink at Bu = 2: "
        "tracked -> extrapolated",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="lower right")
    save_figure(fig, Path(out) / "ansatz_stability.png")
    return {
        "ansatz_zero_crossing": crossing,
        "ansatz_peak": [float(bu[np.argmax(sigma)]), float(sigma.max())],
        "fold": branch.folds[0].bu if branch.folds else None,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--intervals", type=int, default=200)
    args = parser.parse_args()
    print(main(args.grid_points, args.intervals))
