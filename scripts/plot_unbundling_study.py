"""Paper Fig. 12 study from ``studies/unbundling_n6.toml``: the closest reversed /
co-rotating distance after the reversal, one panel per reversal pattern, one line per
setting, and the table of whether and when the reversed filaments separate.

Run::

    bundling-pde study studies/unbundling_n6.toml --out output/unbundling_n6
    python scripts/plot_unbundling_study.py   # output/unbundling_n6/unbundling.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.io.plotting import COLORS, save_figure
from bundling_pde.study.table import read_results

FOLDER = Path(__file__).parents[1] / "output" / "unbundling_n6"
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


def main(folder: Path = FOLDER) -> Path:
    """Draw the distances, write ``unbundling.md``; return the picture's path."""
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
    return save_figure(fig, folder / "unbundling.png")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=FOLDER)
    print(main(parser.parse_args().folder))
