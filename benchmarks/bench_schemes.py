"""The schemes of our Rosenbrock solver against each other and CVODE, by tolerance.

For one scene at n = 128 from the straight start, each rtol of a ladder (atol = rtol /
100) runs ROS34PW2 and Rodas5P on the compiled engine (``eq.solve(...,
solver="rosenbrock", scheme=...)``, no trackers) and CVODE with its own banded
finite-difference Jacobian (``bench_peers.run_cvode_band``), interleaved; it prints
the wall time, the largest tip error against a CVODE run at rtol 1e-11 (atol 1e-13),
and our step, rejection, LU and Jacobian counts. This is the measurement behind
``RODAS5P_RTOL`` (:mod:`bundling_pde.numerics.tableaus`).

    python benchmarks/bench_schemes.py                 # pair2 pair30 full three
    python benchmarks/bench_schemes.py --cells pair60 --rtol 1e-4 1e-6
    python benchmarks/bench_schemes.py --tracked       # tracked states past tracker times

``--tracked`` measures the option ``t_stop`` (:mod:`bundling_pde.numerics.dense_output`):
the pair at Bu = 30 on n = 32 to t = 1, the bending energy at 100 tracker times, its
largest error against a tight run (Rodas5P at rtol 1e-10) when the steps are cut at
every tracker time and when they cross them (interpolated states).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_peers import Problem, random_bases, run_cvode_band, tips
from budget import load

from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene

N_POINTS = 128
SCENES = {  # name: (scene, t_end)
    "pair2": (lambda: Scene.two_filaments(2.0), 8.0),
    "pair30": (lambda: Scene.two_filaments(30.0), 3.0),
    "pair60": (lambda: Scene.two_filaments(60.0), 3.0),
    "full": (
        lambda: Scene(bases=[(0.0, 0.5), (0.0, -0.5)], bundling_number=[30.0, 20.0]),
        2.0,
    ),
    "three": (
        lambda: Scene(
            bases=[(0.0, -0.5), (0.6, 0.3), (-0.4, 0.4)], bundling_number=30.0
        ),
        2.0,
    ),
    "n8": (lambda: Scene(random_bases(8), 10.0), 0.5),
}


def ours(scheme: str):
    """A run of ours with `scheme`; its counts in ``run.info``."""

    def run(eq, t_end, rtol):
        state = eq.get_initial_state(N_POINTS)
        res, info = eq.solve(
            state, t_end, dt=1e-6, solver="rosenbrock", scheme=scheme, tracker=None,
            backend="numpy", rtol=rtol, atol=rtol / 100, ret_info=True,
        )  # fmt: skip
        run.info = info["solver"]
        return res.data

    return run


def cell(name: str, ladder) -> None:
    make_scene, t_end = SCENES[name]
    scene = make_scene()
    eq = make_pde(scene)
    problem = Problem(scene, None, eq)
    eq.check_guards = False  # the reference only
    ref = run_cvode_band(problem, t_end, 1e-11, atol=1e-13, budget=10**6)[0]
    ref = tips(eq, ref)
    eq.check_guards = True
    runs = {"ros34pw2": ours("ros34pw2"), "rodas5p": ours("rodas5p")}

    def cvode(eq, t_end, rtol):
        return run_cvode_band(problem, t_end, rtol)[0]

    runs["cvode fd-band"] = cvode
    for run in runs.values():
        run(eq, 1e-3, 1e-4)  # warm-up
    print(f"\n{name} to t = {t_end}, n = {N_POINTS}; {load()}")
    for rtol in ladder:
        for label, run in runs.items():
            start = time.perf_counter()
            data = run(eq, t_end, rtol)
            wall = time.perf_counter() - start
            err = np.abs(tips(eq, data) - ref).max()
            line = f"  rtol {rtol:.0e} {label:13s} {wall:8.3f} s  tip error {err:.1e}"
            if label != "cvode fd-band":
                i = run.info
                line += (
                    f"  steps {i['steps']} rejected {i['steps_rejected']} "
                    f"LU {i['lu_factorizations']} Jacobians {i['jacobian_evaluations']}"
                )
            print(line, flush=True)


def tracked() -> None:
    from bundling_pde.io.trackers import BendingEnergyTracker
    from bundling_pde.solve.core import solve

    eq = make_pde(Scene.two_filaments(30.0))

    def energies(**options):
        tracker = BendingEnergyTracker(eq, 0.01)
        sol = solve(
            eq, eq.get_initial_state(32), 1.0, interval=0.01, trackers=[tracker],
            **options,
        )  # fmt: skip
        return np.array(tracker.data), sol.info["solver"]["steps"]

    ref, _ = energies(scheme="rodas5p", rtol=1e-10, atol=1e-12)
    print(f"\ntracked bending energy, 100 tracker times; {load()}")
    print(f"  largest energy {np.abs(ref).max():.4g}")
    for scheme in ("rodas5p", "ros34pw2"):
        for rtol in (1e-4, 1e-6, 1e-8):
            tol = dict(scheme=scheme, rtol=rtol, atol=rtol / 100)
            cut, cut_steps = energies(**tol)
            ahead, steps = energies(t_stop=1.0, **tol)
            print(
                f"  {scheme:9s} rtol {rtol:.0e}: cut at tracker times "
                f"{np.abs(cut - ref).max():.1e} ({cut_steps} steps), past them "
                f"{np.abs(ahead - ref).max():.1e} ({steps} steps)"
            )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", nargs="*", choices=list(SCENES), default=None)
    parser.add_argument("--tracked", action="store_true", help="t_stop's accuracy")
    parser.add_argument(
        "--rtol", nargs="*", type=float, default=[1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
    )
    args = parser.parse_args()
    if args.tracked:
        tracked()
        raise SystemExit
    for key in args.cells or ["pair2", "pair30", "full", "three"]:
        cell(key, args.rtol)
