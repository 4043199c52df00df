"""The local model's error map from ``studies/error_map.toml``: the relative
difference of each hydrodynamics form from the local model in the crossing onset
Bu_c, E_b(1), E_b(2) and the tips at Bu = 1 and 2, against eps_h (one colour per
eps_a, one line style per model).

``main`` runs the study into `out` (the missing cases only; or draws what
``bundling-pde study studies/error_map.toml --out output/error_map`` computed) and
draws ``out/error_map.png``. Run::

    python scripts/plot_error_map.py [--out output/error_map] [--study STUDY]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.io.plotting import save_figure
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study
from bundling_pde.study.table import read_results

ROOT = Path(__file__).parents[1]
STUDY = ROOT / "studies" / "error_map.toml"
OUT = ROOT / "output" / "error_map"
QUICK = {  # tests/test_scripts.py
    "overrides": {
        "options": {"grid_points": 16, "bu_max": 3.0},
        "grid": {
            "eps_a": [1e-3],
            "eps_h": [0.1],
            "hydrodynamics.model": ["local", "nonlocal"],
        },
    },
    "workers": 0,
}
STYLES = {"nonlocal": "-", "rotlet": "--", "stokeslet": ":", "straight": "-."}
MEASURES = {  # title: function(row, local row) -> relative difference
    "Bu_c": lambda r, o: r["bu_c"] / o["bu_c"] - 1,
    "E_b(1)": lambda r, o: (
        r["at_bu_1_bending_energy_1"] / o["at_bu_1_bending_energy_1"] - 1
    ),
    "E_b(2)": lambda r, o: (
        r["at_bu_2_bending_energy_1"] / o["at_bu_2_bending_energy_1"] - 1
    ),
    "tip(1)": lambda r, o: _tip_shift(r, o, 1),
    "tip(2)": lambda r, o: _tip_shift(r, o, 2),
}


def _tip_shift(row: dict, local: dict, k: int) -> float:
    """|tip - local tip| / |local tip - base| of filament 1 at report point k."""
    x, y = (f"at_bu_{k}_tip_1_x", f"at_bu_{k}_tip_1_y")
    shift = math.hypot(row[x] - local[x], row[y] - local[y])
    return shift / math.hypot(local[x], local[y] + 0.5)


def relative(rows: list[dict], model: str, measure) -> dict:
    """(eps_a, eps_h) -> relative difference of `model` from the local model."""
    key = lambda r: (r["eps_a"], r["eps_h"])  # noqa: E731
    local = {key(r): r for r in rows if r["hydrodynamics.model"] == "local"}
    out = {}
    for r in rows:
        if r["hydrodynamics.model"] == model and key(r) in local:
            try:
                out[key(r)] = measure(r, local[key(r)])
            except (TypeError, ZeroDivisionError):  # a missing value
                out[key(r)] = math.nan
    return out


def main(
    out: Path = OUT, *, study: Path = STUDY, overrides: dict | None = None, workers=None
) -> dict:
    """Run the study, draw the map; return {(model, eps_a, eps_h): relative Bu_c}."""
    out = Path(out)
    run_study(load_study(study, overrides=overrides), out, workers=workers)
    rows = [r for r in read_results(out / "results.csv") if r["status"] == "done"]
    eps_a = sorted({r["eps_a"] for r in rows})
    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    for ax, (title, measure) in zip(axes.ravel(), MEASURES.items(), strict=False):
        for model, ls in STYLES.items():
            rel = relative(rows, model, measure)
            for k, ea in enumerate(eps_a):
                pts = sorted((eh, v) for (a, eh), v in rel.items() if a == ea)
                if pts:
                    x, y = zip(*pts, strict=True)
                    ax.plot(
                        x,
                        100 * np.array(y),
                        ls,
                        color=f"C{k}",
                        marker=".",
                        label=f"{model}, eps_a={ea:g}",
                    )
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0.09, color="grey", lw=0.5)
        ax.set(xlabel=r"$\epsilon_h = h_0/L$", title=f"{title}: model vs local (%)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    axes[-1, -1].axis("off")
    axes[-1, -1].legend(handles, labels, fontsize=8, loc="center")
    fig.tight_layout()
    save_figure(fig, out / "error_map.png")
    return {
        (m, *k): v
        for m in STYLES
        for k, v in relative(rows, m, MEASURES["Bu_c"]).items()
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--study", type=Path, default=STUDY)
    args = parser.parse_args()
    print(main(args.out, study=args.study))
