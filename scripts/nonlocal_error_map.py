"""The error map of the local model: local against nonlocal for the symmetric pair.

For each (eps_h, eps_a) and each form of the hydrodynamics (``local``, ``rotlet`` and
``stokeslet``: only that kernel nonlocal, ``nonlocal``: both, ``straight``: the
finite-length straight-line integrals), the crossing threshold Bu_c (first fold of the
weakly bent branch, by continuation), and the steady bending energy E_b and tip at
Bu = 1 and 2 (Newton). Rows are appended to ``output/nonlocal_error_map.jsonl`` (a
finished row is not recomputed); the figure ``output/nonlocal_error_map.png`` shows
the relative differences from the local model.

Run: ``python scripts/nonlocal_error_map.py [--grid-points 128]``
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bundling_pde.analysis.continuation import BundlingFamily, continue_branch
from bundling_pde.analysis.diagnostics import winding_angle
from bundling_pde.io.plotting import save_figure
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.newton import SteadyStateNotFound

OUT = Path(__file__).parents[1] / "output"
EPS_H = (0.02, 0.05, 0.1, 0.2, 0.3)
EPS_A = (1e-3, 1e-4, 2.5e-3)
MODELS = ("local", "rotlet", "stokeslet", "nonlocal", "straight")
KEYS = ("bu_c", "E_b(1)", "E_b(2)", "tip(1)", "tip(2)")
QUICK = {
    "eps_h": (0.1,),
    "eps_a": (1e-3,),
    "models": ("local", "nonlocal"),
    "grid_points": 16,
}


def crossing_onset(scene: Scene, grid_points: int, bu_max: float = 8.0) -> dict:
    """The crossing threshold along the weakly bent branch from Bu = 1.

    ``bu_c``: the first fold if it comes before the winding of the pair reaches
    3 pi / 4 (the hysteretic onset of the paper), else the Bu at which it does
    (interpolated; a continuous onset); ``onset``: "fold", "winding" or "none"."""
    branch = continue_branch(
        scene,
        bu_start=1.0,
        bu_max=bu_max,
        max_folds=1,
        step_max=0.25,
        grid_points=grid_points,
        reduce=False,
        num_eigenvalues=1,
    )
    fam = branch.family
    wind = np.array([abs(winding_angle(fam.positions(u))) for u in branch.states])
    over = np.flatnonzero(wind >= 0.75 * np.pi)
    fold = branch.folds[0] if branch.folds else None
    if fold is not None and (not len(over) or fold.index < over[0]):
        return {"bu_c": fold.bu, "onset": "fold"}
    if len(over) and over[0] > 0:
        k = over[0]
        w0, w1 = wind[k - 1], wind[k]
        b0, b1 = branch.bu[k - 1], branch.bu[k]
        bu_c = b0 + (0.75 * np.pi - w0) / (w1 - w0) * (b1 - b0)
        return {"bu_c": float(bu_c), "onset": "winding"}
    return {"bu_c": math.nan, "onset": "none"}


def measure(eps_h: float, eps_a: float, model: str, grid_points: int) -> dict:
    """Bu_c, and E_b and the tip of filament 1 at Bu = 1 and 2, for one model."""
    scene = Scene.two_filaments(
        1.0, eps_h=eps_h, eps_a=eps_a, hydrodynamics_model=model
    )
    fam = BundlingFamily(scene, grid_points=grid_points, reduce=False)
    op = clamped_free_operators(grid_points)
    row: dict = {"eps_h": eps_h, "eps_a": eps_a, "model": model, "n": grid_points}
    start = time.perf_counter()
    u = fam.straight()
    for bu, ladder in ((1.0, (0.5, 1.0)), (2.0, (1.5, 2.0))):
        try:
            for p in ladder:
                u, _ = fam.newton(u, p)
            pos = fam.positions(u)
            row[f"E_b({bu:g})"] = float(fam.eq1.bending_energy(fam.state(u))[0])
            row[f"tip({bu:g})"] = [float(v) for v in op.tip_value(pos[0])]
        except SteadyStateNotFound:
            row[f"E_b({bu:g})"] = math.nan
            row[f"tip({bu:g})"] = [math.nan, math.nan]
    row.update(crossing_onset(scene, grid_points))
    row["seconds"] = time.perf_counter() - start
    return row


def load(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line]


def relative(rows: list[dict], model: str, key: str) -> dict:
    """(eps_a, eps_h) -> relative difference of `key` between `model` and local."""
    table = {(r["eps_a"], r["eps_h"], r["model"]): r for r in rows}
    out = {}
    for (ea, eh, m), r in table.items():
        loc = table.get((ea, eh, "local"))
        if m != model or loc is None:
            continue
        if key.startswith("tip"):
            base = np.array([0.0, -0.5])
            val = np.hypot(*(np.subtract(r[key], loc[key])))
            out[(ea, eh)] = val / np.hypot(*(np.subtract(loc[key], base)))
        else:
            out[(ea, eh)] = r[key] / loc[key] - 1
    return out


def markdown(rows: list[dict]) -> str:
    """Tables of the relative differences (percent) from the local model."""
    models = ("rotlet", "stokeslet", "nonlocal", "straight")
    rel = {(m, k): relative(rows, m, k) for m in models for k in KEYS}
    table = {(r["eps_a"], r["eps_h"], r["model"]): r for r in rows}
    keys = sorted({(a, h) for (a, h, m) in table if m == "local"})
    lines = [
        "| eps_a | eps_h | Bu_c local (onset) | rotlet | stokeslet | both | straight |",
        "|---|---|---|---|---|---|---|",
    ]
    for a, h in keys:
        loc = table[(a, h, "local")]
        cells = [
            f"{100 * rel[(m, 'bu_c')].get((a, h), math.nan):+.1f}%" for m in models
        ]
        lines.append(
            f"| {a:g} | {h:g} | {loc['bu_c']:.3f} ({loc['onset']}) | "
            + " | ".join(cells)
            + " |"
        )
    lines += [
        "",
        "| eps_a | eps_h | E_b(1) both (rot, stk, straight) | E_b(2) both (rot, stk,"
        " straight) | tip(1) both (rot, stk, straight) | tip(2) both |",
        "|---|---|---|---|---|---|",
    ]
    for a, h in keys:
        cells = []
        for k in ("E_b(1)", "E_b(2)", "tip(1)"):
            v = [100 * rel[(m, k)].get((a, h), math.nan) for m in models]
            cells.append(f"{v[2]:+.1f}% ({v[0]:+.1f}, {v[1]:+.1f}, {v[3]:+.1f})")
        cells.append(f"{100 * rel[('nonlocal', 'tip(2)')].get((a, h), math.nan):.1f}%")
        lines.append(f"| {a:g} | {h:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(
    eps_h=EPS_H,
    eps_a=EPS_A,
    models=MODELS,
    grid_points: int = 128,
    out: Path = OUT,
) -> list[dict]:
    """Compute missing rows, draw the map; return all rows."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"nonlocal_error_map_n{grid_points}.jsonl"
    rows = load(path)
    done = {(r["eps_h"], r["eps_a"], r["model"]) for r in rows}
    for ea in eps_a:
        for eh in eps_h:
            if ea >= eh:
                continue
            for model in models:
                if (eh, ea, model) in done:
                    continue
                row = measure(eh, ea, model, grid_points)
                rows.append(row)
                with path.open("a") as fh:
                    fh.write(json.dumps(row) + "\n")
    (out / f"nonlocal_error_map_n{grid_points}.md").write_text(markdown(rows))
    keys = KEYS
    fig, grid = plt.subplots(2, 3, figsize=(13, 8))
    axes = grid.ravel()
    styles = {"nonlocal": "-", "rotlet": "--", "stokeslet": ":", "straight": "-."}
    colours = dict(zip(EPS_A, ("C0", "C1", "C2"), strict=True))
    for ax, key in zip(axes, keys, strict=False):
        for model, ls in styles.items():
            if model not in models:
                continue
            rel = relative(rows, model, key)
            for ea in eps_a:
                pts = sorted((eh, v) for (a, eh), v in rel.items() if a == ea)
                if pts:
                    x, y = zip(*pts, strict=True)
                    label = f"{model}, eps_a={ea:g}" if key == "bu_c" else None
                    ax.plot(
                        x,
                        100 * np.array(y),
                        ls,
                        color=colours.get(ea),
                        marker=".",
                        label=label,
                    )
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0.09, color="grey", lw=0.5)
        what = (
            "|model - local| / |local - base|"
            if key.startswith("tip")
            else "model / local - 1"
        )
        ax.set(xlabel=r"$\epsilon_h = h_0/L$", title=f"{key}: {what} (%)")
    handles, labels = axes[0].get_legend_handles_labels()
    axes[-1].axis("off")
    axes[-1].legend(handles, labels, fontsize=8, loc="center")
    fig.tight_layout()
    save_figure(fig, out / f"nonlocal_error_map_n{grid_points}.png")
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--eps-h", type=float, nargs="+", default=list(EPS_H))
    parser.add_argument("--eps-a", type=float, nargs="+", default=list(EPS_A))
    args = parser.parse_args()
    main(eps_h=args.eps_h, eps_a=args.eps_a, grid_points=args.grid_points)
