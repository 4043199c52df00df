"""The regime map (no paper has it): steady regime and E_b of the symmetric pair over
(Bu, eps_h) and of rings over (Bu_j, N), local and nonlocal model side by side, the
validity limit (largest slope eps_h max|dr/ds| = 0.3) drawn as a red line.

Cell colour: E_b per filament (log scale); marker: the regime (circle bent, square
crossing, star bundled); a grey cross: not steady within the case's budget; hatched:
outside the model's assumptions. The nonlocal maps are coarser (smaller grids, fewer
points): the nonlocal model costs about 30x the local one.

``main`` runs the four studies ``studies/regime_map_<panel>.toml`` into
``out/regime_map_<panel>`` (the missing cases only; or draws what the commands below
computed) and draws ``out/regime_map.png``::

    for s in pair_local pair_nonlocal ring_local ring_nonlocal; do
        bundling-pde study studies/regime_map_$s.toml --out output/regime_map_$s
    done
    python scripts/plot_regime_map.py --figure docs/figures/regime_map.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from bundling_pde.analysis.diagnostics import SLOPE_LIMIT
from bundling_pde.io.plotting import save_figure
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study
from bundling_pde.study.table import read_results

ROOT = Path(__file__).parents[1]
OUT = ROOT / "output"
_TINY = {"options": {"grid_points": 16, "max_steps": 400}}
QUICK = {  # tests/test_scripts.py: 2 x 2 cases per panel
    "overrides": {
        "pair_local": {**_TINY, "grid": {"bu": [1.0, 3.0], "eps_h": [0.1, 0.2]}},
        "pair_nonlocal": {**_TINY, "grid": {"bu": [1.0, 3.0], "eps_h": [0.1, 0.2]}},
        "ring_local": {
            **_TINY,
            "grid": {"ring.bu": [1.0, 4.0], "ring.num_filaments": [2, 3]},
        },
        "ring_nonlocal": {
            **_TINY,
            "grid": {"ring.bu": [1.0, 4.0], "ring.num_filaments": [2, 3]},
        },
    },
    "workers": 0,
}
MARKERS = {"bent": "o", "crossing": "s", "bundled": "*"}
PANELS = {  # study: (x key, y key, y label)
    "pair_local": ("bu", "eps_h", r"$\epsilon_h = h_0/L$"),
    "pair_nonlocal": ("bu", "eps_h", r"$\epsilon_h = h_0/L$"),
    "ring_local": ("ring.bu", "ring.num_filaments", "N (ring of diameter $h_0$)"),
    "ring_nonlocal": ("ring.bu", "ring.num_filaments", "N (ring of diameter $h_0$)"),
}


def grid_of(rows, xkey, ykey, value):
    """Sorted x, y values and the (y, x) array of `value(row)` (NaN where missing)."""
    xs = sorted({r[xkey] for r in rows})
    ys = sorted({r[ykey] for r in rows})
    z = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = value(r)
        if v is not None:
            z[ys.index(r[ykey]), xs.index(r[xkey])] = v
    return xs, ys, z


def panel(ax, rows, xkey, ykey, ylabel, norm):
    """One map: E_b colours, regime markers, validity line; returns the mesh."""
    done = [r for r in rows if r["status"] == "done"]
    xs, ys, energy = grid_of(done, xkey, ykey, lambda r: r["bending_energy_1"])
    mesh = ax.pcolormesh(
        np.arange(len(xs) + 1) - 0.5,
        np.arange(len(ys) + 1) - 0.5,
        energy,
        norm=norm,
        cmap="viridis",
    )
    for r in done:
        i, j = xs.index(r[xkey]), ys.index(r[ykey])
        colour = "w" if r["bending_energy_1"] < norm.vmax / 30 else "k"
        ax.plot(i, j, MARKERS[r["regime"]], color=colour, ms=7, mfc="none", mew=1.2)
        if not r["steady"]:
            ax.plot(i, j, "x", color="0.6", ms=12, mew=1.5)
        if not r["validity_within"]:
            ax.add_patch(
                plt.Rectangle(
                    (i - 0.5, j - 0.5), 1, 1, fill=False, hatch="///", ec="r", lw=0
                )
            )
    _, _, slope = grid_of(done, xkey, ykey, lambda r: r["validity_max_slope"])
    if min(slope.shape) >= 2 and np.nanmin(slope) < SLOPE_LIMIT < np.nanmax(slope):
        ax.contour(
            np.arange(len(xs)),
            np.arange(len(ys)),
            slope,
            levels=[SLOPE_LIMIT],
            colors="r",
            linewidths=1.5,
        )
    ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys], fontsize=7)
    ax.set_xlabel("Bu" if xkey == "bu" else "Bu$_j$ (per filament)")
    ax.set_ylabel(ylabel)
    return mesh


def main(
    out: Path = OUT,
    *,
    figure: Path | None = None,
    overrides: dict | None = None,
    workers=None,
) -> dict:
    """Run the four studies into ``out/regime_map_<panel>``, draw the maps into
    `figure` (default ``out/regime_map.png``); return {panel: [(x, y, regime)]}."""
    out = Path(out)
    tables = {}
    for name in PANELS:
        folder = out / f"regime_map_{name}"
        study = load_study(
            ROOT / "studies" / f"regime_map_{name}.toml",
            overrides=(overrides or {}).get(name),
        )
        run_study(study, folder, workers=workers)
        tables[name] = read_results(folder / "results.csv")
    energies = [
        r["bending_energy_1"]
        for t in tables.values()
        for r in t
        if r["status"] == "done"
    ]
    norm = LogNorm(max(min(energies), 1e-3), max(energies))
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), layout="constrained")
    for ax, (name, (xkey, ykey, ylabel)) in zip(
        axes.ravel(), PANELS.items(), strict=True
    ):
        rows = tables[name]
        mesh = panel(ax, rows, xkey, ykey, ylabel, norm)
        n = {r["grid_points"] for r in rows if r["status"] == "done"}
        what, model = name.split("_")
        ax.set_title(
            f"{what}, {model} model (n = {', '.join(map(str, sorted(n)))}, "
            f"{len(rows)} cases)",
            fontsize=9,
        )
    fig.colorbar(mesh, ax=axes, label=r"steady $E_b$ per filament", shrink=0.8)
    handles = [
        plt.Line2D([], [], ls="", marker=m, color="k", mfc="none", label=k)
        for k, m in MARKERS.items()
    ]
    handles += [
        plt.Line2D([], [], ls="", marker="x", color="0.6", label="not steady (budget)"),
        plt.Line2D([], [], color="r", label=f"slope {SLOPE_LIMIT} (validity limit)"),
        plt.Rectangle(
            (0, 0), 1, 1, fill=False, hatch="///", ec="r", label="outside assumptions"
        ),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=6, fontsize=8)
    fig.suptitle(
        "Steady regime and bending energy from straight, eps_a = 1e-3 "
        "(pair: bases h0 apart; rings: eps_h = 0.1)",
        fontsize=10,
    )
    save_figure(fig, figure or out / "regime_map.png")
    return {
        name: [(r[PANELS[name][0]], r[PANELS[name][1]], r["regime"]) for r in rows]
        for name, rows in tables.items()
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args()
    main(args.out, figure=args.figure)
