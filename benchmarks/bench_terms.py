"""The model kernels before and after model/terms.py, side by side in one run.

The old code is a copy of the package renamed ``bundling_pde_old`` (made from any
commit, e.g. the parent of the terms refactor)::

    mkdir -p /tmp/old && git archive <commit> bundling_pde | tar -x -C /tmp/old
    cd /tmp/old && mv bundling_pde bundling_pde_old && grep -rl bundling_pde \\
        bundling_pde_old | xargs sed -i 's/\\bbundling_pde\\b\\([.: ]\\)/bundling_pde_old\\1/g'
    python benchmarks/bench_terms.py --old /tmp/old

Timed in batches, old and new alternating (the best batch of each; compilation not
counted; 10 x repeats batches of the kernel calls, repeats of the runs):

* one compiled rate (``make_evolution_rate(state, "numba")``), one numpy rate
  (``rate_array``) and one Jacobian, n = 128: the pair in full, the pair reduced to
  one filament, a ring of six in full;
* the nonlocal pair (Bu = 2) to model time 0.02 with the Rosenbrock solver, n = 128,
  and its rate and Jacobian;
* the local pair at Bu = 30 to model time 0.5, n = 128, solved in full;
* a fresh process that builds the PDE and calls its compiled rate once (the disk
  cache of numba warm): start-up cost.
"""

from __future__ import annotations

import argparse
import importlib
import subprocess
import sys
import time

import numpy as np

CASES = {
    "pair, full": ("two_filaments", (3.0,), False),
    "pair, reduced": ("two_filaments", (3.0,), None),
    "ring of 6, full": ("ring", (6, 10.0), False),
}


def _modules(name):
    run = importlib.import_module(f"{name}.io.run")
    scene = importlib.import_module(f"{name}.model.scene")
    return run, scene.Scene


def _batch(fn, calls):
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def kernel_calls(name):
    """(key, callable, calls per batch) of the rate paths of every case."""
    run, scene_cls = _modules(name)
    out = []
    for case, (factory, args, reduce) in CASES.items():
        eq = run.make_pde(getattr(scene_cls, factory)(*args), reduce=reduce)
        state = eq.get_initial_state(128)
        data = np.array(state.data) + 0.01 * np.random.default_rng(0).random(
            state.data.shape
        )
        rate = eq.make_evolution_rate(state, "numba")
        out += [
            ((case, "compiled rate"), lambda r=rate, d=data: r(d, 0.0), 200),
            ((case, "numpy rate"), lambda e=eq, d=data: e.rate_array(d), 20),
            ((case, "Jacobian"), lambda e=eq, d=data: e.jacobian(d), 10),
        ]
    nonlocal_scene = scene_cls.two_filaments(2.0, hydrodynamics_model="nonlocal")
    eq = run.make_pde(nonlocal_scene)
    data = np.array(eq.get_initial_state(128).data) + 0.01
    out += [
        (("nonlocal pair", "rate"), lambda: eq.rate_array(data), 1),
        (("nonlocal pair", "Jacobian"), lambda: eq.jacobian(data), 1),
    ]
    return out


def run_calls(name):
    """(key, callable, 1) of the runs to fixed model times (n = 128, in full)."""
    run, scene_cls = _modules(name)
    runs = {
        ("nonlocal pair", "to t = 0.02"): (
            scene_cls.two_filaments(2.0, hydrodynamics_model="nonlocal"),
            0.02,
        ),
        ("local pair Bu = 30, full", "to t = 0.5"): (
            scene_cls.two_filaments(30.0),
            0.5,
        ),
    }
    return [
        (
            key,
            lambda s=scene, t=t_end: run.solve_scene(
                s, t, grid_points=128, reduce=False, interval=t
            ),
            1,
        )
        for key, (scene, t_end) in runs.items()
    ]


def race(make, repeats):
    """Best per-call wall time of old and new, batches alternating."""
    old, new = make("bundling_pde_old"), make("bundling_pde")
    best = {}
    for (key, fn_old, calls), (_, fn_new, _) in zip(old, new, strict=True):
        fn_old(), fn_new()  # warm-up: compile
        walls = [float("inf"), float("inf")]
        for _ in range(repeats):
            for k, fn in enumerate((fn_old, fn_new)):
                walls[k] = min(walls[k], _batch(fn, calls))
        best[key] = walls
    return best


START = """
import time, numpy as np
t0 = time.perf_counter()
from {name}.io.run import make_pde
from {name}.model.scene import Scene
eq = make_pde(Scene.two_filaments(3.0), reduce=False)
state = eq.get_initial_state(128)
eq.make_evolution_rate(state, "numba")(np.array(state.data), 0.0)
print(time.perf_counter() - t0)
"""


def start_up(name, path, repeats):
    """Wall time (s) of a fresh process up to its first compiled rate."""
    best = float("inf")
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, "-c", START.format(name=name)],
            capture_output=True,
            text=True,
            check=True,
            cwd=path,
        )
        best = min(best, float(out.stdout.split()[-1]))
    return {("fresh process", "first compiled rate"): best}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", required=True, help="folder holding bundling_pde_old")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    sys.path.insert(0, args.old)
    best = race(kernel_calls, 10 * args.repeats)
    best.update(race(run_calls, args.repeats))
    for key, wall in start_up("bundling_pde_old", args.old, args.repeats).items():
        best[key] = [wall, start_up("bundling_pde", ".", args.repeats)[key]]
    old = {key: walls[0] for key, walls in best.items()}
    new = {key: walls[1] for key, walls in best.items()}
    print(f"{'case':28s} {'path':22s} {'old':>11s} {'new':>11s} {'new/old':>8s}")
    for key in new:
        print(
            f"{key[0]:28s} {key[1]:22s} {1e6 * old[key]:9.1f}us "
            f"{1e6 * new[key]:9.1f}us {new[key] / old[key]:8.2f}"
        )


if __name__ == "__main__":
    main()
