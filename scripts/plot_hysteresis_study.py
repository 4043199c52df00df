"""Paper Fig. 7 from the study ``studies/hysteresis.toml``: steady E_b of the
symmetric pair raising (black) and lowering (red) Bu, from each case's run file.

Run::

    bundling-pde study studies/hysteresis.toml --out output/hysteresis
    python scripts/plot_hysteresis_study.py   # output/hysteresis/hysteresis.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.io.plotting import save_figure
from bundling_pde.study.table import read_results

FOLDER = Path(__file__).parents[1] / "output" / "hysteresis"


def main(folder: Path = FOLDER) -> Path:
    """Draw both sweeps; return the picture's path."""
    fig, ax = plt.subplots(figsize=(7, 5))
    for row in read_results(folder / "results.csv"):
        if row["status"] != "done":
            continue
        sweep = read_results(folder / row["run_file"])
        up = row["direction"] == "up"
        ax.plot(
            [r["bu"] for r in sweep],
            [r["bending_energy_1"] for r in sweep],
            "k.-" if up else "r.--",
            lw=0.8,
            label=f"{'increasing' if up else 'decreasing'} Bu "
            f"(transitions at {', '.join(f'{b:.3g}' for b in _jumps(row))})",
        )
    ax.set(xscale="log", yscale="log", xlabel="Bu", ylabel=r"$\bar E_b$")
    ax.set_title("Fig. 7 (study): steady E_b of the symmetric pair", fontsize=9)
    ax.legend(fontsize=8)
    return save_figure(fig, folder / "hysteresis.png")


def _jumps(row: dict) -> list[float]:
    return [row[f"transitions_{k}"] for k in range(1, row["num_transitions"] + 1)]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=FOLDER)
    print(main(parser.parse_args().folder))
