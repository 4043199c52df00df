"""Cost and check of the error estimates (``error=True``, docs/errors.md).

1. Cost: wall time of a solve with and without ``error=True`` in one process, best of
   three after a warm-up, the two alternated so that both see the same load: steady
   and run on the default scene (n = 128), steady on the nonlocal scene (n = 64),
   continuation of the pair (n = 64, to Bu = 3).
2. Check: the default scene's steady state on n = 128, its two-grid estimate (128,
   256), three-grid estimate (128, 256, 512) and coarse-grid estimate (128, 64),
   against a reference extrapolated from n = 256 and 512.

    python benchmarks/bench_errors.py
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from bundling_pde.analysis import errors
from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene, steady_state

SCENES = Path(__file__).parents[1] / "scenes"


def cost() -> None:
    """Print the wall time with and without ``error=True`` of each case."""
    default = Scene.from_file(SCENES / "two_filaments.toml")
    nonlocal_scene = Scene.from_file(SCENES / "two_filaments_nonlocal.toml")
    pair = default.with_bundling_number(1.0)
    cases = {
        "steady, default scene, n = 128": lambda e: steady_state(
            default, grid_points=128, error=e
        ),
        "run, default scene, n = 128, t_end = 1": lambda e: solve_scene(
            default, 1.0, grid_points=128, error=e
        ),
        "steady, nonlocal scene, n = 64": lambda e: steady_state(
            nonlocal_scene, grid_points=64, error=e
        ),
        "continue, default scene, n = 64, to 3": lambda e: continue_branch(
            pair, bu_start=0.05, bu_max=3, grid_points=64, error=e
        ),
    }
    for name, solve in cases.items():
        solve(False), solve(True)  # warm-up: compiled kernels, caches
        best = {False: np.inf, True: np.inf}
        for _ in range(3):
            for error in (False, True):
                start = time.perf_counter()
                solve(error)
                best[error] = min(best[error], time.perf_counter() - start)
        print(
            f"{name}: {best[False]:.3g} s plain, {best[True]:.3g} s with error=True, "
            f"ratio {best[True] / best[False]:.2f}",
            flush=True,
        )


def check() -> None:
    """Print the estimates of the default scene's steady state and its true error."""
    scene = Scene.from_file(SCENES / "two_filaments.toml")
    run = steady_state(scene, grid_points=128)
    data = np.asarray(run.state.data)
    blocks = {
        "two grids (128, 256)": errors.steady_error(run.eq, run.state),
        "three grids (128, 256, 512)": errors.steady_error(run.eq, run.state, grids=3),
        "coarser grid (128, 64)": errors.steady_error(run.eq, run.state, finer=False),
    }
    fine = errors.steady_near(run.eq, errors.interpolate_state(data, 256), 1e-8)
    reference = errors.steady_error(run.eq, fine)["extrapolated"]
    values = errors.quantities(run.eq, run.state)
    true = errors.difference(values, reference)
    true["min_distance"] = abs(values["min_distance_grid"] - reference["min_distance"])
    print("n = 128:", json.dumps({k: values[k] for k in errors.STATE_KEYS}))
    for name, block in blocks.items():
        keys = ("grid", "extrapolated", "observed_order", "asymptotic", "reason")
        print(f"{name}:", json.dumps({k: block.get(k) for k in keys}))
    print("reference (Richardson of 256, 512):", json.dumps(reference))
    print("true error of n = 128:", json.dumps(true))


if __name__ == "__main__":
    print("load:", " ".join(f"{x:.2f}" for x in os.getloadavg()), flush=True)
    cost()
    check()
    print("load:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
