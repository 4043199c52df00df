"""Paper Fig. 19 inset from ``studies/fig19_inset.toml``: the critical Bu (fold of
the weakly bent branch; open markers where there is no fold and the onset is where
the winding reaches 3 pi/4) against h0/L in the local and the nonlocal model, beside
the paper's measured band 2.15 +- 0.2 and the validity limit h0/L = 0.09.

Run::

    bundling-pde study studies/fig19_inset.toml --out output/fig19_inset
    python scripts/plot_fig19_inset.py   # output/fig19_inset/fig19_inset.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.analysis.dimensional import EPS_H_VALIDITY
from bundling_pde.io.plotting import save_figure
from bundling_pde.study.table import read_results

FOLDER = Path(__file__).parents[1] / "output" / "fig19_inset"


def main(folder: Path = FOLDER) -> Path:
    """Draw Bu_c(h0/L) per model; return the picture's path."""
    rows = [r for r in read_results(folder / "results.csv") if r["status"] == "done"]
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.axhspan(1.95, 2.35, color="0.85", label="measured 2.15 +- 0.2")
    for model, colour, style in (("local", "k", ".-"), ("nonlocal", "C1", "s--")):
        pts = sorted(
            (r["eps_h"], r["bu_c"], r["onset"])
            for r in rows
            if r["hydrodynamics.model"] == model and r["bu_c"] is not None
        )
        if pts:
            eh, bu_c, onset = zip(*pts, strict=True)
            ax.plot(eh, bu_c, style, color=colour, label=f"onset, {model} model")
            cont = [(e, b) for e, b, o in pts if o == "winding"]
            if cont:  # no fold: the winding reaches 3 pi/4 continuously
                ax.plot(*zip(*cont, strict=True), "o", mfc="w", color=colour)
    ax.axvline(EPS_H_VALIDITY, color="r", lw=0.8, ls=":", label="h0/L = 0.09")
    ax.set(xlabel="$h_0/L$", ylabel="critical Bu (crossing onset)")
    ax.legend(fontsize=7)
    ax.set_title("Fig. 19 inset (study): eps_a = 1e-3", fontsize=9)
    return save_figure(fig, folder / "fig19_inset.png")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=FOLDER)
    print(main(parser.parse_args().folder))
