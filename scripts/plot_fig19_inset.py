"""Paper Fig. 19 inset from ``studies/fig19_inset.toml``: the critical Bu (fold of
the weakly bent branch; open markers where there is no fold and the onset is where
the winding reaches 3 pi/4) against h0/L in the local and the nonlocal model, beside
the paper's measured band 2.15 +- 0.2 and the validity limit h0/L = 0.09.

``main`` runs the study into `out` (the missing cases only) and draws
``out/fig19_inset.png``. Run::

    python scripts/plot_fig19_inset.py [--out output/fig19_inset]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.analysis.dimensional import EPS_H_VALIDITY
from bundling_pde.io.plotting import save_figure
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study
from bundling_pde.study.table import read_results

ROOT = Path(__file__).parents[1]
STUDY = ROOT / "studies" / "fig19_inset.toml"
OUT = ROOT / "output" / "fig19_inset"
QUICK = {  # tests/test_scripts.py
    "overrides": {"options": {"grid_points": 16}, "grid": {"eps_h": [0.1]}},
    "workers": 0,
}


def main(out: Path = OUT, *, overrides: dict | None = None, workers=None) -> dict:
    """Run the study, draw Bu_c(h0/L) per model; return {model: [(eps_h, Bu_c)]}."""
    out = Path(out)
    run_study(load_study(STUDY, overrides=overrides), out, workers=workers)
    rows = [r for r in read_results(out / "results.csv") if r["status"] == "done"]
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.axhspan(1.95, 2.35, color="0.85", label="measured 2.15 +- 0.2")
    result = {}
    for model, colour, style in (("local", "k", ".-"), ("nonlocal", "C1", "s--")):
        pts = sorted(
            (r["eps_h"], r["bu_c"], r["onset"])
            for r in rows
            if r["hydrodynamics.model"] == model and r["bu_c"] is not None
        )
        result[model] = [(e, b) for e, b, _ in pts]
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
    save_figure(fig, out / "fig19_inset.png")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    print(main(parser.parse_args().out))
