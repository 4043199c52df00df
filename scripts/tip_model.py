"""Paper Fig. 17: Bu against the tip position y in the continuous tip model.

The maximum, Bu about 2 at (x, y) = (0.31, -0.23), d about 0.76, is the model's
crossing threshold. Writes ``output/tip_model.png``.

Run: ``python scripts/tip_model.py``
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.tip_model import (
    tip_model_bundling_number,
    tip_model_critical,
)
from bundling_pde.io.plotting import save_figure

OUT = Path(__file__).parents[1] / "output"
QUICK = {"num": 100}  # test resolution (tests/test_scripts.py)


def main(num: int = 400, out: Path = OUT) -> dict:
    """Draw the figure; return the maximum."""
    y = np.linspace(-0.5, 0, num)[1:-1]
    bu_max, x_c, y_c, d_c = tip_model_critical()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(y, tip_model_bundling_number(y), "k-")
    ax.plot(y_c, bu_max, "ro")
    ax.annotate(
        f"Bu = {bu_max:.3f}\n(x, y) = ({x_c:.2f}, {y_c:.2f}), d = {d_c:.2f}",
        (y_c, bu_max),
        (y_c + 0.05, 0.6 * bu_max),
    )
    ax.set(xlabel="tip position y / h0 (filament 1, base at -1/2)", ylabel="Bu")
    ax.set_title(
        "Fig. 17: tip model, Bu against the tip position y (eps_a = 1e-3, eps_h = 0.1)",
        fontsize=9,
    )
    save_figure(fig, Path(out) / "tip_model.png")
    return {"bu_max": bu_max, "x": x_c, "y": y_c, "d": d_c}


if __name__ == "__main__":
    print(main())
