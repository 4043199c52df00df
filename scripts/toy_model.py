"""Paper Fig. 16 (label ``BeadsModel``): the toy model of two tethered rotating
cylinders.

Cylinder 1 is tethered elastically to (0, -1/2), cylinder 2 sits at (-x, -y) by
symmetry; each is pulled back by the spring, -(x, y + 1/2), and swept round by the
other's rotlet, B/d^2 (-y, x), with d = 2 sqrt(x^2 + y^2)
(:func:`bundling_pde.analysis.toy_model.toy_model_rate`). (a) The geometry and the force balance
at a steady state (B = 0.4, stable branch), with trajectories from the rest position
for B = 0.3, 0.45 (steady) and 0.55 (collapse, no steady state). (b) The balance
B = d sqrt(1 - d^2) of the steady states against d: stable for d > 1/sqrt 2, unstable
below, maximum B = 1/2 at d = 1/sqrt 2 (:data:`~bundling_pde.analysis.toy_model.TOY_MODEL_CRITICAL_B`).
Writes ``output/toy_model.png``.

Run: ``python scripts/toy_model.py``
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.toy_model import (
    TOY_MODEL_CRITICAL_B,
    TOY_MODEL_CRITICAL_DISTANCE,
    toy_model_rate,
    toy_model_steady_states,
    toy_model_trajectory,
)
from bundling_pde.io.plotting import save_figure

OUT = Path(__file__).parents[1] / "output"
B_SHOWN = 0.4
TRAJECTORIES = (0.3, 0.45, 0.55)
QUICK = {"points": 201}  # test resolution (tests/test_scripts.py)


def main(points: int = 2001, out: Path = OUT) -> dict:
    """Draw the figure; return the sampled maximum of B(d) and the trajectories' fates."""
    fig, (ax_g, ax_b) = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    # (a) geometry and forces at a steady state
    x, y, d = toy_model_steady_states(B_SHOWN)[0]
    ax_g.plot([0, 0], [-0.5, 0.5], "k+", ms=10)
    for sign, name in ((1, "1"), (-1, "2")):
        cx, cy = sign * x, sign * y
        ax_g.plot([0, cx], [-sign * 0.5, cy], "k:", lw=1)  # tether
        ax_g.add_patch(plt.Circle((cx, cy), 0.04, color="C0"))
        ax_g.text(
            cx + (0.06 if sign > 0 else -0.36),
            cy + 0.05,
            f"cylinder {name}",
            fontsize=8,
        )
    spring = np.array([-x, -(y + 0.5)])
    swirl = np.array([-y, x]) * B_SHOWN / d**2
    for vec, color, label in (
        (spring, "C2", "elastic restoring force -(x, y + 1/2)"),
        (swirl, "C3", "hydrodynamic force B/d$^2$ (-y, x)"),
    ):
        ax_g.annotate(
            "",
            xy=(x + vec[0], y + vec[1]),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5},
        )
        ax_g.plot([], [], color=color, label=label)
    ax_g.plot([x, -x], [y, -y], "C0-", lw=0.6)
    ax_g.text(0.02, 0.0, "d", fontsize=9, color="C0")
    fates = {}
    for b, ls in zip(TRAJECTORIES, (":", "--", "-"), strict=True):
        traj = toy_model_trajectory(b, t_final=60.0)
        fates[b] = "collapse" if traj.status == 1 else "steady"
        ax_g.plot(
            traj.y[0],
            traj.y[1],
            "k",
            ls=ls,
            lw=0.8,
            label=f"cylinder 1 from rest, B = {b:g}: {fates[b]}",
        )
    ax_g.set_aspect("equal")
    ax_g.set(xlim=(-0.8, 0.8), ylim=(-1.0, 0.7), xlabel="x / h0", ylabel="y / h0")
    ax_g.set_title(
        f"(a) forces at the steady state for B = {B_SHOWN:g}; + : tether points",
        fontsize=9,
    )
    ax_g.legend(fontsize=7, loc="lower left")
    # (b) the force balance B(d)
    dist = np.linspace(0, 1, points)
    bal = dist * np.sqrt(1 - dist**2)
    stable = dist >= TOY_MODEL_CRITICAL_DISTANCE
    ax_b.plot(dist[stable], bal[stable], "k-", label="stable steady states")
    ax_b.plot(dist[~stable], bal[~stable], "k--", label="unstable steady states")
    ax_b.plot(
        [TOY_MODEL_CRITICAL_DISTANCE],
        [TOY_MODEL_CRITICAL_B],
        "ro",
        label=r"maximum B = 1/2 at d = 1/$\sqrt{2}$",
    )
    ax_b.axhline(TOY_MODEL_CRITICAL_B, color="r", lw=0.5, ls=":")
    ax_b.axvline(TOY_MODEL_CRITICAL_DISTANCE, color="r", lw=0.5, ls=":")
    ax_b.set(xlabel="distance d / h0 of the cylinders", ylabel="B", ylim=(0, 0.6))
    ax_b.set_title(
        "(b) force balance B = d sqrt(1 - d$^2$): no steady state above B = 1/2",
        fontsize=9,
    )
    ax_b.legend(fontsize=8, loc="lower center")
    fig.suptitle(
        "Fig. 16: toy model of two elastically tethered rotating cylinders", fontsize=10
    )
    save_figure(fig, Path(out) / "toy_model.png")
    k = int(np.argmax(bal))
    vx, vy = toy_model_rate(x, y, B_SHOWN)
    return {
        "b_max": float(bal[k]),
        "d_at_max": float(dist[k]),
        "residual_shown": float(np.hypot(vx, vy)),
        "fates": fates,
    }


if __name__ == "__main__":
    print(main())
