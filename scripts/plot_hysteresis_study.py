"""Paper Fig. 7 from the study ``studies/hysteresis.toml``: steady E_b of the
symmetric pair raising (black) and lowering (red) Bu, from each case's run file.

``main`` runs the study into `out` (only the cases not yet there: after
``bundling-pde study studies/hysteresis.toml --out output/hysteresis`` it only
draws) and draws ``out/hysteresis.png``. Run::

    python scripts/plot_hysteresis_study.py [--out output/hysteresis]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from bundling_pde.io.plotting import save_figure
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study
from bundling_pde.study.table import read_results

ROOT = Path(__file__).parents[1]
STUDY = ROOT / "studies" / "hysteresis.toml"
OUT = ROOT / "output" / "hysteresis"
QUICK = {  # tests/test_scripts.py
    "overrides": {
        "options": {"grid_points": 32, "bu_values": [1.0, 1.5, 2.0, 2.5, 3.0]}
    },
    "workers": 0,
}


def main(out: Path = OUT, *, overrides: dict | None = None, workers=None) -> dict:
    """Run the study (missing cases), draw both sweeps; return the transitions."""
    out = Path(out)
    run_study(load_study(STUDY, overrides=overrides), out, workers=workers)
    fig, ax = plt.subplots(figsize=(7, 5))
    result = {}
    for row in read_results(out / "results.csv"):
        if row["status"] != "done":
            continue
        sweep = read_results(out / row["run_file"])
        up = row["direction"] == "up"
        jumps = [row[f"transitions_{k}"] for k in range(1, row["num_transitions"] + 1)]
        result[row["direction"]] = jumps
        ax.plot(
            [r["bu"] for r in sweep],
            [r["bending_energy_1"] for r in sweep],
            "k.-" if up else "r.--",
            lw=0.8,
            label=f"{'increasing' if up else 'decreasing'} Bu "
            f"(transitions at {', '.join(f'{b:.3g}' for b in jumps)})",
        )
    ax.set(xscale="log", yscale="log", xlabel="Bu", ylabel=r"$\bar E_b$")
    ax.set_title("Fig. 7 (study): steady E_b of the symmetric pair", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, out / "hysteresis.png")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    print(main(parser.parse_args().out))
