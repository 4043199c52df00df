"""Fig. 7 by continuation in both models: the four folds of the symmetric pair.

For each grid and model, ``continue_branch(Scene.two_filaments(1.0, ...), bu_max=60,
grid_points=n, max_folds=4)`` (the nonlocal pair is reduced automatically to one
filament and its image), timed in CPU seconds of this process, side by side. Prints
one table row per run (fold Bu and E_b per filament), the second-order extrapolation
(4 f(2n) - f(n)) / 3 of each fold from the two finest grids when they differ by a
factor 2, and the CPU ratio nonlocal / local per grid.

Run::

    python benchmarks/nonlocal_folds.py [--grid-points 32 64] [--strength 3000]
"""

from __future__ import annotations

import argparse
import time

from budget import load

from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.model.scene import Repulsion, Scene

MODELS = ("local", "nonlocal")


def run(model: str, grid_points: int, strength: float) -> dict:
    """One continuation to Bu = 60 through at most four folds, timed."""
    rep = {} if strength == 3000.0 else {"repulsion": Repulsion(strength=strength)}
    scene = Scene.two_filaments(1.0, hydrodynamics_model=model, **rep)
    cpu = time.process_time()
    branch = continue_branch(scene, bu_max=60, grid_points=grid_points, max_folds=4)
    return {
        "model": model,
        "n": grid_points,
        "cpu": time.process_time() - cpu,
        "points": len(branch.bu),
        "folds": [(f.bu, f.bending_energy[0]) for f in branch.folds],
        "stop": branch.stop_reason,
    }


def extrapolated(rows: list[dict], model: str) -> list[float] | None:
    """(4 f(2n) - f(n)) / 3 per fold from the two finest grids of `model`."""
    mine = sorted((r for r in rows if r["model"] == model), key=lambda r: r["n"])
    if len(mine) < 2 or mine[-1]["n"] != 2 * mine[-2]["n"]:
        return None
    fine, coarse = mine[-1]["folds"], mine[-2]["folds"]
    if len(fine) != len(coarse):
        return None
    return [(4 * f[0] - c[0]) / 3 for f, c in zip(fine, coarse, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, nargs="+", default=[32, 64])
    parser.add_argument("--strength", type=float, default=3000.0)
    parser.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    args = parser.parse_args()
    print(f"load before: {load()}; repulsion k = {args.strength:g}")
    rows = []
    print("| model | n | folds: Bu (E_b) | points | CPU s | stop |")
    print("|---|---:|---|---:|---:|---|")
    for n in args.grid_points:
        for model in args.models:
            r = run(model, n, args.strength)
            rows.append(r)
            folds = ", ".join(f"{b:.6g} ({e:.4g})" for b, e in r["folds"])
            print(
                f"| {model} | {n} | {folds} | {r['points']} | {r['cpu']:.1f} "
                f"| {r['stop']} |",
                flush=True,
            )
    for model in args.models:
        ext = extrapolated(rows, model)
        if ext is not None:
            print(f"{model} extrapolated: " + ", ".join(f"{b:.5g}" for b in ext))
    for n in args.grid_points:
        cpu = {r["model"]: r["cpu"] for r in rows if r["n"] == n}
        if len(cpu) == 2 and cpu["local"] > 0:
            print(
                f"n = {n}: CPU nonlocal / local = {cpu['nonlocal'] / cpu['local']:.1f}"
            )
    print(f"load after: {load()}")


if __name__ == "__main__":
    main()
