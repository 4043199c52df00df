"""Pictures of runs: filament shapes in 3D (x, y, s) and the bending energy E_b(t).

Functions draw into matplotlib axes they are given (or create), so scripts compose
them into figures. Positions are arrays of shape (N, 2, n) in units of h0.

.. autosummary::
   :nosignatures:

   plot_shapes_3d
   plot_bending_energy
   save_figure
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)  # headless unless the user chose a backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def plot_shapes_3d(positions: np.ndarray, ax=None, *, title: str | None = None):
    """Draw every filament as a curve (x, y, s), the clamped end at the bottom.

    Args:
        positions (:class:`numpy.ndarray`): shape (N, 2, n)
        ax: a 3D matplotlib axis (created if omitted)
        title (str): axis title
    """
    if ax is None:
        ax = plt.figure().add_subplot(projection="3d")
    n = positions.shape[-1]
    s = (np.arange(n) + 0.5) / n
    for k, (x, y) in enumerate(positions):
        color = COLORS[k % len(COLORS)]
        ax.plot(x, y, s, color=color, lw=2)
        ax.scatter([x[0]], [y[0]], [0], color=color, s=12)
    ax.set_xlabel("x / h0")
    ax.set_ylabel("y / h0")
    ax.set_zlabel("s / L")
    ax.set_zlim(0, 1)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_bending_energy(times, energies, ax=None, *, label: str | None = None):
    """Plot E_b(t) of each filament (energies of shape (times, N))."""
    if ax is None:
        ax = plt.figure().add_subplot()
    energies = np.asarray(energies)
    for k in range(energies.shape[1]):
        name = f"{label}, filament {k + 1}" if label else f"filament {k + 1}"
        ax.plot(
            times,
            energies[:, k],
            color=COLORS[k % len(COLORS)],
            label=name,
            ls="-" if k == 0 else "--",
        )
    ax.set_xlabel("t / T_b")
    ax.set_ylabel(r"$\bar E_b$")
    return ax


def save_figure(fig, path: str | Path) -> Path:
    """Save `fig` to `path` (folders created) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
