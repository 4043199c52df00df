"""Paper Fig. 12 study from ``studies/unbundling_n6.toml``: the closest reversed /
co-rotating distance after the reversal, one panel per reversal pattern, one line per
setting, and the table of whether and when the reversed filaments separate.

``main`` runs the study into `out` (the missing cases only; or draws what
``bundling-pde study studies/unbundling_n6.toml --out output/unbundling_n6``
computed), draws ``out/unbundling.png`` and writes the table ``out/unbundling.md``.
Run::

    python scripts/plot_unbundling_study.py [--out output/unbundling_n6] [--study S]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.io.plotting import COLORS, save_figure
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study
from bundling_pde.study.table import read_results

ROOT = Path(__file__).parents[1]
STUDY = ROOT / "studies" / "unbundling_n6.toml"
OUT = ROOT / "output" / "unbundling_n6"
QUICK = {  # tests/test_scripts.py: the first setting, one pattern, a short run
    "overrides": {
        "options": {"grid_points": 16, "t_end": 0.02},
        "grid": {"reversed": [[1, 4]]},
        "variant": [{"name": "baseline (Bu_j = 40)"}],
    },
    "workers": 0,
}
PATTERNS = {
    "[1]": "one",
    "[1, 2]": "two adjacent",
    "[1, 3]": "two every-other",
    "[1, 4]": "two opposite",
}
SEPARATED = 0.2  # h0, the study's `separated` option


def table(rows: list[dict]) -> str:
    """Markdown: setting, pattern, separation time, distances, end of the run."""
    lines = [
        "| setting | reversed | start | separates (> 0.2 h0) | distance start / "
        "max / end (h0) | t reached (end) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        pattern = PATTERNS.get(str(r["reversed"]), str(r["reversed"]))
        if r["status"] != "done":
            lines.append(
                f"| {r['variant']} | {pattern} | | {r['status']}: "
                f"{str(r['error'])[:60]} | | |"
            )
            continue
        sep = "no" if r["t_separate"] is None else f"t = {r['t_separate']:.3f}"
        sep += " (rejoins)" if r["rejoins"] else ""
        end = "steady" if r["steady"] else (r["stop_reason"] or "t_end")
        lines.append(
            f"| {r['variant']} | {pattern} | {r['start_regime']} | {sep} | "
            f"{r['distance_start']:.3f} / {r['distance_max']:.3f} / "
            f"{r['distance_end']:.3f} | {r['t']:.2f} ({end}) |"
        )
    return "\n".join(lines) + "\n"


def main(
    out: Path = OUT, *, study: Path = STUDY, overrides: dict | None = None, workers=None
) -> list[dict]:
    """Run the study, draw the distances, write ``unbundling.md``; return the rows."""
    folder = Path(out)
    run_study(load_study(study, overrides=overrides), folder, workers=workers)
    rows = read_results(folder / "results.csv")
    (folder / "unbundling.md").write_text(table(rows))
    fig, axes = plt.subplots(
        1, len(PATTERNS), figsize=(14.4, 3.6), sharey=True, layout="constrained"
    )
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    for ax, (pattern, title) in zip(axes, PATTERNS.items(), strict=True):
        for r in rows:
            if str(r["reversed"]) != pattern or r["status"] != "done":
                continue
            k = variants.index(r["variant"])
            series = [s for s in read_results(folder / r["run_file"]) if s["t"] > 0]
            ax.plot(
                [s["t"] for s in series],
                [s["distance"] for s in series],
                color=COLORS[k % len(COLORS)],
                ls=("-", "--")[k // len(COLORS)],
                lw=1.2,
                label=r["variant"],
            )
        ax.axhline(SEPARATED, color="r", lw=0.8, ls=":")
        ax.set(xscale="log", title=f"{title} reversed", xlabel="t / T_b after reversal")
    axes[0].set_ylabel("closest reversed / co-rotating distance / h0")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside right center")
    save_figure(fig, folder / "unbundling.png")
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--study", type=Path, default=STUDY)
    args = parser.parse_args()
    print(main(args.out, study=args.study)[0])
