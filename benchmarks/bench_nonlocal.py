"""The nonlocal model (bundling_pde.model.nonlocal_model) against the local one: cost.

Symmetric pair, eps_h = 0.1, eps_a = 1e-3, n = 128 (the targets of issue 15):

* one right-hand side and one Jacobian (best of five);
* the steady state at Bu = 2 by Newton from straight (target < 2 s);
* Bu = 30 from straight to steady (max |rate| < 1e-5) with the Rosenbrock solver
  (target < 60 s);
* the crossing fold by continuation from Bu = 1 (target < 60 s).

Each is run once after a warm-up (compilation not counted); the machine is shared,
so wall times are noisy.

    python benchmarks/bench_nonlocal.py [--grid-points 128]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bundling_pde.analysis.continuation import continue_branch
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.newton import newton_steady_state
from bundling_pde.solve.scene import steady_state


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def measure(model: str, n: int) -> dict:
    """Wall times and results for one model on `n` points."""
    scene = Scene.two_filaments(2.0, hydrodynamics_model=model)
    eq = make_pde(scene, reduce=False)
    state = eq.get_initial_state(n)
    data = np.array(state.data) + 0.01 * np.sin(np.arange(n) / n)
    eq.rate_array(data)
    eq.jacobian(data)  # warm-up: compile
    rate = min(timed(lambda: eq.rate_array(data))[0] for _ in range(5))
    jac = min(timed(lambda: eq.jacobian(data))[0] for _ in range(5))
    wall_s, (st, info) = timed(lambda: newton_steady_state(eq, state, xtol=1e-9))
    e_b = float(eq.bending_energy(st)[0])
    wall_r, run = timed(
        lambda: steady_state(
            scene.with_bundling_number(30.0), grid_points=n, reduce=False, tol=1e-5
        )
    )
    wall_c, branch = timed(
        lambda: continue_branch(
            scene.with_bundling_number(1.0),
            bu_start=1.0,
            bu_max=4.0,
            max_folds=1,
            grid_points=n,
            reduce=False,
            num_eigenvalues=1,
        )
    )
    summary = run.summary()
    return {
        "rate_ms": 1e3 * rate,
        "jacobian_ms": 1e3 * jac,
        "steady_bu2_s": wall_s,
        "steady_bu2_newton_iterations": info["iterations"],
        "steady_bu2_E_b": e_b,
        "bu30_run_s": wall_r,
        "bu30_t_steady": summary["t"],
        "bu30_regime": summary["regime"],
        "bu30_E_b": summary["bending_energy"][0],
        "fold_s": wall_c,
        "fold_bu": branch.folds[0].bu if branch.folds else float("nan"),
    }


def main(grid_points: int = 128) -> dict:
    return {m: measure(m, grid_points) for m in ("local", "nonlocal")}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    args = parser.parse_args()
    res = main(args.grid_points)
    keys = list(res["local"])
    print(f"{'':32s} {'local':>12s} {'nonlocal':>12s}")
    for k in keys:
        row = [res[m][k] for m in ("local", "nonlocal")]
        cells = [f"{v:12.4g}" if isinstance(v, float) else f"{v!s:>12s}" for v in row]
        print(f"{k:32s} {' '.join(cells)}")
