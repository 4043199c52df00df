"""Predicted critical rotation rates for the experiments of Figs. 19 and 20.

For a critical Bundling number Bu_c, the critical rotation rate

.. math::
    \\omega_0 = \\frac{\\mathrm{Bu}_c h_0^2 A}{\\xi_\\perp a^2 L^4}

is linear in :math:`h_0^2` (Fig. 19, shown dashed beyond the validity limit
:math:`h_0/L < 0.09`) and in :math:`1/L^4` up to the weak :math:`\\ln(L/a)` in
:math:`\\xi_\\perp` (Fig. 20). Run ``python scripts/experiments.py [--bu-critical BU]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from bundling_pde import dimensional as dim

BU_CRITICAL = None  # None: the computed fold of the weakly bent branch (2.108)


def computed_critical_bu(grid_points: int = 128) -> float:
    """The crossing onset: the first fold of the weakly bent branch (continuation)."""
    from bundling_pde.continuation import continue_branch
    from bundling_pde.scene import Scene

    branch = continue_branch(
        Scene.two_filaments(1.0), bu_max=3.0, grid_points=grid_points, max_folds=1
    )
    return branch.folds[0].bu


OUTPUT = Path(__file__).resolve().parents[1] / "output" / "experiments.png"
MATERIAL = {"E": dim.E_POLYSTYRENE, "mu": dim.MU_SILICONE_OIL}


def predict(bu_critical: float) -> dict[str, np.ndarray]:
    """Critical rotation rates (rad/s) for the paper's filaments (SI units)."""
    h0 = np.linspace(*dim.H0_RANGE, 101)
    omega_19 = np.array(
        [
            dim.critical_rotation_rate(bu_critical, a=s.a, L=s.L, h0=h0, **MATERIAL)
            for s in dim.PAPER_FILAMENT_SETS
        ]
    )
    L = np.linspace(*dim.FIG20_L_RANGE, 41)
    omega_20 = dim.critical_rotation_rate(
        bu_critical, a=dim.FIG20_A, L=L, h0=dim.FIG20_H0, **MATERIAL
    )
    return {"h0": h0, "omega_19": omega_19, "L": L, "omega_20": omega_20}


def main(bu_critical: float | None = BU_CRITICAL, out: Path | str = OUTPUT) -> dict:
    """Plot the predictions of :func:`predict` into the image file `out`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if bu_critical is None:
        bu_critical = computed_critical_bu()
    pred = predict(bu_critical)
    fig = Figure(figsize=(10, 4), layout="constrained")
    FigureCanvasAgg(fig)
    ax19, ax20 = fig.subplots(1, 2)
    x = (pred["h0"] * 1e3) ** 2
    for s, omega in zip(dim.PAPER_FILAMENT_SETS, pred["omega_19"], strict=True):
        valid = pred["h0"] / s.L <= dim.EPS_H_VALIDITY
        (line,) = ax19.plot(x[valid], omega[valid], label=s.label)
        ax19.plot(x[~valid], omega[~valid], "--", color=line.get_color())
    ax19.set(xlabel=r"$h_0^2$ [mm$^2$]", ylabel=r"critical $\omega_0$ [rad/s]")
    ax19.set_title(f"Fig. 19: Bu = {bu_critical:g}, dashed: $h_0/L > 0.09$")
    ax19.legend()
    ax20.plot(pred["L"] ** -4, pred["omega_20"], "o-")
    ax20.set(xlabel=r"$1/L^4$ [m$^{-4}$]", ylabel=r"critical $\omega_0$ [rad/s]")
    ax20.set_title(f"Fig. 20: a = {dim.FIG20_A * 1e3:g} mm, h$_0$ = 10 mm")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    return pred


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--bu-critical",
        type=float,
        default=BU_CRITICAL,
        help="critical Bu (default: the computed fold, 2.108)",
    )
    parser.add_argument("--out", type=Path, default=OUTPUT)
    args = parser.parse_args()
    pred = main(bu_critical=args.bu_critical, out=args.out)
    for s, omega in zip(dim.PAPER_FILAMENT_SETS, pred["omega_19"], strict=True):
        print(f"{s.label}: omega_0 = {omega[0]:.3g} rad/s at h0 = 10 mm")
    print(f"wrote {args.out}")
