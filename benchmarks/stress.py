"""Stress suite: every solver on stiff and extreme cases, and the largest stable step.

Each case starts straight and runs to t = 0.2 (numpy backend, guards on). A solver's
outcome is one of: ``stable`` (reached t, finite; regime and closest approach in
filament radii given), ``unstable`` (NaN, step collapse, a failed fixed-point
iteration), ``stopped`` (a guard of :mod:`bundling_pde.model.guards` or a clear error) or
``out of budget`` (stable up to the time reached).

The largest stable fixed step is found by bisection (10 % resolution) on the full
two-filament model at Bu = 30: 500 steps from the straight start, stable if the
state stays finite and no guard fires. It is compared with h^4.

    python benchmarks/stress.py                 # writes docs/stress.md (~10 min)
    python benchmarks/stress.py --quick --out /tmp/stress
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import numpy as np
from budget import OutOfBudget, limit

from bundling_pde.io.run import summarize
from bundling_pde.model.factory import make_pde
from bundling_pde.model.full import BundlingPDE
from bundling_pde.model.guards import IllPosedError
from bundling_pde.model.scene import Repulsion, Scene
from bundling_pde.numerics import rosenbrock as _solver  # noqa: F401  (registers "rosenbrock")

T_END = 0.2


def cases() -> dict[str, tuple[Scene, int]]:
    """Name -> (scene, grid points)."""
    pair = Scene.two_filaments
    return {
        "baseline Bu=30, n=128": (pair(30.0), 128),
        "fine grid n=512, Bu=30": (pair(30.0), 512),
        "large Bu=200": (pair(200.0), 128),
        "negative Bu=-60": (pair(-60.0), 128),
        "near contact d=0.05, Bu=30": (Scene([[0, -0.025], [0, 0.025]], 30.0), 128),
        "Bu=60, repulsion q=4": (pair(60.0, repulsion=Repulsion(q=4)), 128),
        "Bu=60, repulsion q=6": (pair(60.0, repulsion=Repulsion(q=6)), 128),
        "Bu=60, repulsion q=12": (pair(60.0, repulsion=Repulsion(q=12)), 128),
        "eps_a=1e-6, Bu=30": (pair(30.0, eps_a=1e-6), 128),
        "eps_h=0.3, Bu=30": (pair(30.0, eps_h=0.3), 128),
        "Bu=60 without repulsion": (pair(60.0, repulsion=None), 128),
    }


def solvers(n: int) -> dict[str, tuple[str, dict]]:
    """Name -> (py-pde solver, options) on a grid of n points."""
    h4 = 1.0 / n**4
    return {
        "ours ros34pw2": ("rosenbrock", {"rtol": 1e-4, "atol": 1e-6}),
        "ours ros2": ("rosenbrock", {"rtol": 1e-4, "atol": 1e-6, "scheme": "ros2"}),
        "ours ros34pw2 dt=1e-3 fixed": ("rosenbrock", {"adaptive": False, "dt": 1e-3}),
        "scipy BDF +jac": ("scipy", {"method": "BDF", "jac": True}),
        "scipy LSODA": ("scipy", {"method": "LSODA"}),
        "py-pde euler dt=h^4/50": ("euler", {"dt": h4 / 50}),
        "py-pde euler dt=10 h^4": ("euler", {"dt": 10 * h4}),
        "py-pde runge-kutta adaptive": ("runge-kutta", {"adaptive": True}),
        "py-pde implicit dt=h^4/200": ("implicit", {"dt": h4 / 200}),
        "py-pde crank-nicolson dt=10 h^4": ("crank-nicolson", {"dt": 10 * h4}),
    }


def run_case(scene: Scene, n: int, solver: str, options: dict, budget: float) -> dict:
    eq = make_pde(scene)
    state = eq.get_initial_state(n)
    opts = dict(options)
    dt = opts.pop("dt", 1e-6 if solver == "rosenbrock" else 1e-9)
    if opts.pop("jac", False):
        opts["jac"] = eq.make_scipy_jacobian(state)
    if solver == "scipy":
        opts.setdefault("rtol", 1e-4)
        opts.setdefault("atol", 1e-6)
    rate, start = eq.rate_array, time.perf_counter()
    spent = limit(eq, budget)
    if solver == "rosenbrock":  # call the budgeted eq.rate_array, not the kernel
        opts.setdefault("compiled_rate", False)
    try:
        res = eq.solve(
            state, T_END, dt=dt, solver=solver, backend="numpy", tracker=None, **opts
        )
    except OutOfBudget:
        return dict(
            outcome="out of budget", detail=f"stable to t = {spent.reached:.2g}"
        )
    except IllPosedError as err:
        kind = "unstable" if "not finite" in str(err) else "stopped"
        return dict(outcome=kind, detail=_short(err))
    except Exception as err:  # noqa: BLE001  (a solver's own error is an outcome)
        return dict(outcome="unstable", detail=f"{type(err).__name__}: {_short(err)}")
    wall = time.perf_counter() - start
    if not np.all(np.isfinite(res.data)):
        return dict(outcome="unstable", detail="NaN in the final state", wall=wall)
    eq.rate_array = rate
    summ = summarize(eq, res)
    return dict(
        outcome="stable",
        wall=wall,
        detail=f"{summ['regime']}, d_min = "
        f"{summ['min_distance'] / scene.filament_radius:.3g} radii",
    )


def _short(err: Exception, length: int = 110) -> str:
    text = str(err).replace("|", "/").splitlines()[0] if str(err) else ""
    return text if len(text) <= length else text[: length - 3] + "..."


def is_stable(eq, state, solver: str, dt: float, steps: int, **opts) -> bool:
    try:
        res = eq.solve(
            state,
            steps * dt,
            dt=dt,
            solver=solver,
            backend="numpy",
            tracker=None,
            **opts,
        )
    except (IllPosedError, ArithmeticError, RuntimeError):
        return False
    return bool(np.all(np.isfinite(res.data)) and np.abs(res.data).max() < 10)


def largest_stable_step(n: int, solver: str, steps: int = 500, **opts) -> float:
    """Bisection in log(dt / h^4) between 1e-4 and dt = 1 (returns dt / h^4)."""
    eq = BundlingPDE(Scene.two_filaments(30.0))
    state = eq.get_initial_state(n)
    # break the pair's point symmetry, else the stiffer mode r1 + r2 is never seeded
    state.data += 1e-8 * np.random.default_rng(0).standard_normal(state.data.shape)
    h4 = 1.0 / n**4
    lo, hi = 1e-4, 1.0 / h4  # up to dt = 1
    if is_stable(eq, state, solver, hi * h4, steps, **opts):
        return math.inf
    while hi / lo > 1.1:
        mid = math.sqrt(lo * hi)
        if is_stable(eq, state, solver, mid * h4, steps, **opts):
            lo = mid
        else:
            hi = mid
    return lo


def main(out="docs", *, budget: float = 15.0, quick: bool = False) -> list:
    warnings.simplefilter("ignore", RuntimeWarning)  # overflow of diverging runs
    np.seterr(all="ignore")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    all_cases = cases()
    if quick:
        all_cases = {k: (s, min(n, 32)) for k, (s, n) in list(all_cases.items())[:3]}
    for name, (scene, n) in all_cases.items():
        for label, (solver, options) in solvers(n).items():
            slow = solver in ("euler", "runge-kutta", "implicit", "crank-nicolson")
            cell = run_case(scene, n, solver, options, budget / 3 if slow else budget)
            rows.append(dict(case=name, solver=label, **cell))
            print(name, "|", label, "|", cell, flush=True)
    ns = (16, 32) if quick else (16, 32, 64, 128)
    limits = {}
    for label, solver, opts in (
        ("py-pde euler", "euler", {}),
        ("py-pde implicit (maxiter 100)", "implicit", {}),
        ("py-pde crank-nicolson", "crank-nicolson", {}),
        ("ours ros2 fixed", "rosenbrock", {"adaptive": False, "scheme": "ros2"}),
        ("ours ros34pw2 fixed", "rosenbrock", {"adaptive": False}),
    ):
        steps = 20 if solver == "rosenbrock" else 500
        limits[label] = [largest_stable_step(n, solver, steps, **opts) for n in ns]
        print(label, limits[label], flush=True)
    write(out / "stress.md", rows, limits, ns, budget)
    return rows


def write(path, rows, limits, ns, budget):
    lines = [
        "# Stress suite",
        "",
        "Regenerate: `python benchmarks/stress.py` (about 10 minutes). Every case "
        f"starts straight and runs to t = {T_END:g}, numpy backend, guards on; "
        f"budget {budget:g} s for ours and SciPy, {budget / 3:g} s for py-pde's "
        "own solvers. See `docs/numerics.md`.",
        "",
        "| case | solver | outcome | wall [s] | detail |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        wall = f"{r['wall']:.3g}" if "wall" in r else ""
        lines.append(
            f"| {r['case']} | {r['solver']} | {r['outcome']} | {wall} | {r['detail']} |"
        )
    lines += [
        "",
        "## Largest stable fixed step, in units of h^4",
        "",
        "Full two-filament model, Bu = 30, straight start; 500 steps (20 for ours); "
        "the initial state perturbed by 1e-8 noise; bisection to 10 %; `inf` = "
        "stable up to dt = 1. Explicit-Euler theory: 2 / (lambda_max h^4 (1 + c)) "
        "= 2 / (80.1 x 4/3) = 0.0187, with c = ln(eps_h d)/ln(eps_a) = 1/3 the "
        "bending coupling at d = 1 (the mode r1 + r2 has coefficient 1 + c, r1 - r2 "
        "has 1 - c). For ours: the largest step whose 20 steps give a finite, "
        "guard-free state (not a linear stability limit: both schemes are L-stable).",
        "",
        "| solver | " + " | ".join(f"n = {n}" for n in ns) + " |",
        "|---|" + "---|" * len(ns),
    ]
    for label, vals in limits.items():
        cells = " | ".join("inf" if math.isinf(v) else f"{v:.3g}" for v in vals)
        lines.append(f"| {label} | {cells} |")
    Path(path).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs")
    parser.add_argument("--budget", type=float, default=15.0)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    main(args.out, budget=args.budget, quick=args.quick)
