"""Speed of the stiff solve, ours against py-pde's ScipySolver and SciPy, side by side.

Problem: the paper's symmetric pair on n = 128 points, from the straight start to the
steady state. Each route integrates 0 <= t <= T in one go (one tracker interval, so
py-pde's ScipySolver makes a single solve_ivp call). Score: wall time, after a short
warm-up run of the same route (one-time imports and operator set-up not counted), the
best of three runs for a route that takes under 2 s; and the tip error against the
Newton steady state (Bu = 2) or against our own converged run (Bu = 30, 60). SciPy
routes get a wall-time budget; a route that runs out reports how far in t it got.

    python benchmarks/bench_solvers.py                # Bu = 2, 30, 60; budget 600 s
    python benchmarks/bench_solvers.py --bu 2 --budget 60
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from budget import OutOfBudget, limit
from scipy.integrate import solve_ivp

from bundling_pde.diagnostics import classify_regime, min_distance
from bundling_pde.operators import clamped_free_operators
from bundling_pde.run import make_pde
from bundling_pde.scene import Scene
from bundling_pde.steady import newton_steady_state

T_END = {2.0: 8.0, 30.0: 3.0, 60.0: 3.0}
REPEATS = 3
BACKEND = "numpy"  # our numpy rate on raw arrays, like the SciPy routes


def route_ours(scene, n, t_end, budget):
    eq = make_pde(scene)
    state = eq.get_initial_state(n)
    out = eq.solve(
        state,
        t_end,
        dt=1e-6,
        solver="rosenbrock",
        tracker=None,
        backend=BACKEND,
        rtol=1e-4,
        atol=1e-6,
    )
    return eq, out.data, t_end


def route_pypde_scipy(scene, n, t_end, budget):
    eq = make_pde(scene)
    spent = limit(eq, budget)
    state = eq.get_initial_state(n)
    try:
        out = eq.solve(
            state,
            t_end,
            solver="scipy",
            method="BDF",
            tracker=None,
            backend="numpy",
            rtol=1e-6,
            atol=1e-8,
        )
    except OutOfBudget:
        return eq, None, spent.reached
    return eq, out.data, t_end


def route_scipy_jac(scene, n, t_end, budget, method="BDF"):
    eq = make_pde(scene)
    spent = limit(eq, budget)
    state = eq.get_initial_state(n)
    shape = state.data.shape
    jac = eq.make_scipy_jacobian(state)
    try:
        sol = solve_ivp(
            lambda t, y: eq.rate_array(y.reshape(shape), t).ravel(),
            (0, t_end),
            state.data.ravel(),
            method=method,
            jac=jac,
            rtol=1e-6,
            atol=1e-8,
            t_eval=[t_end],
        )
    except OutOfBudget:
        return eq, None, spent.reached
    return eq, sol.y[:, -1].reshape(shape), t_end


ROUTES = {
    "ours (rosenbrock)": route_ours,
    "py-pde ScipySolver BDF (FD Jacobian)": route_pypde_scipy,
    "SciPy BDF + our sparse Jacobian": route_scipy_jac,
}


def main(bus, n, budget):
    print(f"n = {n}, budget {budget:.0f} s per SciPy route\n")
    for bu in bus:
        scene = Scene.two_filaments(bu)
        t_end = T_END.get(bu, 3.0)
        ref = None
        if bu <= 2.05:
            eq = make_pde(scene)
            ref_state, _ = newton_steady_state(eq, eq.get_initial_state(n))
            ref = eq.filament_positions(ref_state)
        print(f"Bu = {bu:g}: integrate to t = {t_end}")
        times = {}
        for name, route in ROUTES.items():
            route(scene, n, 1e-3, budget)  # warm-up: imports, operators, caches
            wall = np.inf
            for _ in range(REPEATS):  # best of a few runs of a fast route
                start = time.perf_counter()
                eq, data, reached = route(scene, n, t_end, budget)
                wall = min(wall, time.perf_counter() - start)
                if data is None or wall > 2:
                    break
            if data is None:
                print(
                    f"  {name:40s} out of budget after {wall:6.1f} s at t = "
                    f"{reached:.4g} of {t_end}"
                )
                continue
            state = eq.get_initial_state(n)
            state.data[:] = data
            pos = eq.filament_positions(state)
            if ref is None:
                ref = pos  # ours runs first: it is the reference at large Bu
            op = clamped_free_operators(n)
            err = np.abs(op.tip_value(pos) - op.tip_value(ref)).max()
            regime = classify_regime(pos)
            times[name] = wall
            print(
                f"  {name:40s} {wall:7.2f} s  tip error {err:.1e}  regime {regime}"
                f"  d_min {min_distance(pos):.4f}"
            )
        ours = times.get("ours (rosenbrock)")
        for name, wall in times.items():
            if ours and name != "ours (rosenbrock)":
                print(f"  ratio {name} / ours = {wall / ours:.1f}")
        print()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bu", type=float, nargs="*", default=[2.0, 30.0, 60.0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--budget", type=float, default=600.0)
    args = parser.parse_args()
    main(args.bu, args.grid_points, args.budget)
