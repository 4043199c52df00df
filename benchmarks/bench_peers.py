"""Our default solver against the stiff solvers a performance-minded user would pick.

Contenders, interleaved in one run (for every tolerance of the ladder each contender
runs in turn, so that load on the shared machine hits all of them alike):

* ``ours``: ``eq.solve(..., solver="rosenbrock", engine="auto")``, the compiled engine
  (:mod:`bundling_pde.numerics.compiled_rosenbrock`) with the solver's other defaults
  (numpy backend, guard rails on);
* ``cvode fd-band``: SUNDIALS CVODE (BDF, orders 1-5) through scikit-sundae on our
  compiled rate, with its own finite-difference banded Jacobian; the unknowns are
  handed to it point by point (all components at one arclength together), which keeps
  the band narrow (8 N + 6 wide for N filaments);
* ``scipy bdf +jac``: ``scipy.integrate.solve_ivp(method="BDF")`` on our compiled rate
  with our sparse Jacobian;
* ``solver="cvode"``: our registration of CVODE (:mod:`bundling_pde.numerics.cvode`): our
  Jacobian, the guard rails after every internal step;
* ``py-pde scipy``: py-pde's ScipySolver (BDF, SciPy's finite-difference Jacobian) at
  one tolerance with a wall-time budget.

Every contender runs from the straight start to ``t_end`` at ``rtol`` on a ladder,
``atol = rtol / 100``. Its error is the largest deviation of a filament tip from a
tight run of the same discretisation (CVODE with our Jacobian at rtol 1e-12, atol
1e-14; for N = 16 at rtol 1e-10, atol 1e-12, to keep the reference within minutes;
with ``--quick`` CVODE fd-band at rtol 1e-10, atol 1e-12, which takes seconds where the
guarded run takes minutes). At a target
error E (1e-6 and 1e-8) a contender's cost is the wall time of its fastest run that
reliably meets E (that run and every tighter one of the ladder have error <= E); the table prints the others' cost over ours (above 1: ours is faster).
Wall times: best of three for runs under 0.5 s, after one warm-up run per contender
and problem (compilation, caches).

    python benchmarks/bench_peers.py              # the whole matrix, ~10-20 min
    python benchmarks/bench_peers.py --quick      # three cells, short ladder, small budgets
    python benchmarks/bench_peers.py --cells pair60 n16 --budget 30
    python benchmarks/bench_peers.py --step-cost  # our cost per step against N, per engine
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from budget import OutOfBudget, best_of, limit
from scipy import sparse
from scipy.integrate import solve_ivp

from bundling_pde.model.factory import make_pde
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.numerics import rosenbrock as _solver  # noqa: F401  (registers "rosenbrock")

TARGETS = (1e-6, 1e-8)
LADDER = tuple(10.0 ** (-k / 2) for k in range(4, 19))  # rtol 1e-2 ... 1e-9
QUICK_LADDER = (1e-4, 1e-6, 1e-8)
N_POINTS = 128


def random_bases(count: int, *, spacing: float = 0.6, seed: int = 1) -> np.ndarray:
    """`count` bases at least `spacing` apart, uniform in a square of side
    ``spacing * sqrt(2 count)`` (rejection sampling, reproducible by `seed`)."""
    rng = np.random.default_rng(seed)
    half = 0.5 * spacing * math.sqrt(2 * count)
    bases: list[np.ndarray] = []
    while len(bases) < count:
        p = rng.uniform(-half, half, 2)
        if all(np.hypot(*(p - q)) >= spacing for q in bases):
            bases.append(p)
    return np.array(bases)


CELLS = {  # name: (description, scene factory, t_end)
    "pair2": ("pair Bu 2 (reduced)", lambda: Scene.two_filaments(2.0), 2.0),
    "pair30": ("pair Bu 30 (reduced)", lambda: Scene.two_filaments(30.0), 2.0),
    "pair60": ("pair Bu 60 (reduced)", lambda: Scene.two_filaments(60.0), 2.0),
    "pair30_20": (
        "pair Bu 30/20 (full)",
        lambda: Scene(bases=[(0.0, 0.5), (0.0, -0.5)], bundling_number=[30.0, 20.0]),
        2.0,
    ),
    "three": (
        "three filaments Bu 30",
        lambda: Scene(
            bases=[(0.0, -0.5), (0.6, 0.3), (-0.4, 0.4)], bundling_number=30.0
        ),
        2.0,
    ),
    "n4": ("N = 4 random Bu 10", lambda: Scene(random_bases(4), 10.0), 2.0),
    "n8": ("N = 8 random Bu 10", lambda: Scene(random_bases(8), 10.0), 2.0),
    "n16": ("N = 16 random Bu 10", lambda: Scene(random_bases(16), 10.0), 2.0),
}
QUICK_CELLS = ("pair30", "pair30_20", "n4")


# -- helpers ---------------------------------------------------------------------------
def compiled_rate(eq, state):
    """Our numba rate on flat arrays (module-level kernel, compiled once, cached)."""
    shape = state.data.shape
    rate = eq.make_evolution_rate(state, "numba")

    def flat(t, y):
        return rate(y.reshape(shape), t).reshape(-1)

    return flat


def point_major(eq, state) -> tuple[np.ndarray, int, int]:
    """Permutation taking our ordering to point-major, and the band (lower, upper)."""
    rows, n = state.data.shape
    perm = np.arange(rows * n).reshape(rows, n).T.ravel()  # new index -> old index
    inverse = np.empty_like(perm)
    inverse[perm] = np.arange(len(perm))
    jac = sparse.coo_matrix(eq.jacobian(state.data))
    diff = inverse[jac.row] - inverse[jac.col]
    return perm, int(max(0, diff.max())), int(max(0, -diff.min()))


def tips(eq, data) -> np.ndarray:
    """Tip positions of all filaments, shape (N, 2)."""
    state = eq.get_initial_state(data.shape[-1])
    state.data[:] = data.reshape(state.data.shape)
    pos = eq.filament_positions(state)
    return clamped_free_operators(pos.shape[-1]).tip_value(pos)


# -- contenders: each returns the final state data ---------------------------------
def run_ours(eq, t_end, rtol):
    state = eq.get_initial_state(N_POINTS)
    res = eq.solve(
        state,
        t_end,
        dt=1e-6,
        solver="rosenbrock",
        engine="auto",
        tracker=None,
        backend="numpy",
        rtol=rtol,
        atol=rtol / 100,
    )
    return res.data


def run_cvode_band(eq, t_end, rtol, atol=None):
    from sksundae.cvode import CVODE

    state = eq.get_initial_state(N_POINTS)
    shape = state.data.shape
    rate = compiled_rate(eq, state)
    perm, lower, upper = point_major(eq, state)
    inverse = np.empty_like(perm)
    inverse[perm] = np.arange(len(perm))
    buf = np.empty(len(perm))

    def rhs(t, y, yp):
        buf[perm] = y
        yp[:] = rate(t, buf)[perm]

    solver = CVODE(
        rhs,
        method="BDF",
        linsolver="band",
        lband=lower,
        uband=upper,
        rtol=rtol,
        atol=rtol / 100 if atol is None else atol,
        max_num_steps=1_000_000,
    )
    sol = solver.solve([0.0, t_end], state.data.ravel()[perm])
    if not sol.success:
        raise RuntimeError(f"CVODE: {sol.message}")
    return sol.y[-1][inverse].reshape(shape)


RUN_BUDGET = 30.0
"""float: wall-time budget of one SciPy BDF run (it crawls at tight tolerances)"""
BUDGETS = {"budget": 300.0, "pypde_budget": 20.0, "run_budget": RUN_BUDGET}
"""dict: wall-time budgets (s) of a cell, of py-pde's ScipySolver, of one SciPy run"""
QUICK_BUDGETS = {"budget": 15.0, "pypde_budget": 2.0, "run_budget": 3.0}
"""dict: the budgets of ``--quick``: the whole run stays near a minute"""


def run_scipy_bdf(eq, t_end, rtol):
    state = eq.get_initial_state(N_POINTS)
    rate, deadline = compiled_rate(eq, state), time.perf_counter() + RUN_BUDGET

    def limited(t, y):
        if time.perf_counter() > deadline:
            raise OutOfBudget
        return rate(t, y)

    try:
        sol = _scipy_bdf(eq, limited, state, t_end, rtol)
    except OutOfBudget:
        raise RuntimeError(f"out of the {RUN_BUDGET:.0f} s run budget") from None
    return sol


def _scipy_bdf(eq, rate, state, t_end, rtol):
    shape = state.data.shape
    sol = solve_ivp(
        rate,
        (0.0, t_end),
        state.data.ravel(),
        method="BDF",
        jac=lambda t, y: eq.jacobian(y.reshape(shape), t),
        rtol=rtol,
        atol=rtol / 100,
        t_eval=[t_end],
    )
    if not sol.success:
        raise RuntimeError(f"SciPy BDF: {sol.message}")
    return sol.y[:, -1].reshape(shape)


def run_cvode_ours(eq, t_end, rtol, atol=None):
    """Our registered ``solver="cvode"``: CVODE with our Jacobian and guard rails."""
    state = eq.get_initial_state(N_POINTS)
    res = eq.solve(
        state,
        t_end,
        solver="cvode",
        tracker=None,
        backend="numpy",
        rtol=rtol,
        atol=rtol / 100 if atol is None else atol,
    )
    return res.data


CONTENDERS = {
    "ours": run_ours,
    "cvode fd-band": run_cvode_band,
    "scipy bdf +jac": run_scipy_bdf,
    'solver="cvode"': run_cvode_ours,
}
OURS = "ours"


def run_pypde(eq, t_end, rtol, budget):
    """py-pde's ScipySolver (BDF, finite-difference Jacobian) within `budget` s."""
    spent = limit(eq, budget)
    state = eq.get_initial_state(N_POINTS)
    start = time.perf_counter()
    try:
        res = eq.solve(
            state,
            t_end,
            solver="scipy",
            method="BDF",
            tracker=None,
            backend="numpy",
            rtol=rtol,
            atol=rtol / 100,
        )
    except OutOfBudget:
        return time.perf_counter() - start, None, spent.reached
    finally:
        del eq.rate_array  # the instance attribute set by limit()
    return time.perf_counter() - start, res.data, t_end


# -- the matrix ------------------------------------------------------------------------
def run_cell(
    key: str, ladder, budget: float, pypde_budget: float, *, quick: bool = False
) -> dict:
    label, make_scene, t_end = CELLS[key]
    eq = make_pde(make_scene())
    eq.check_guards = False  # the reference run only
    rows = eq.get_initial_state(N_POINTS).data.shape[0]
    if quick:  # CVODE without the guard rails (run after every step): seconds
        ref_rtol = 1e-10
        ref_data = run_cvode_band(eq, t_end, ref_rtol, atol=ref_rtol / 100)
    else:
        ref_rtol = 1e-12 if rows <= 16 else 1e-10  # N = 16: minutes otherwise
        ref_data = run_cvode_ours(eq, t_end, ref_rtol, atol=ref_rtol / 100)
    eq.check_guards = True
    ref = tips(eq, ref_data)
    print(f"\n{label}: {rows} fields x {N_POINTS} points, to t = {t_end}")
    for run in CONTENDERS.values():  # warm-up: compilation, caches, patterns
        run(eq, 1e-3, 1e-4)
    runs: dict[str, list[tuple[float, float, float]]] = {c: [] for c in CONTENDERS}
    done: set[str] = set()
    start = time.perf_counter()
    for rtol in ladder:
        for name, run in CONTENDERS.items():
            if name in done:
                continue
            try:
                wall, data = best_of(
                    lambda run=run, rtol=rtol: run(eq, t_end, rtol), long=0.5
                )
                err = float(np.abs(tips(eq, data) - ref).max())
            except Exception as exc:  # a contender that fails says how, once
                print(f"  {name:16s} rtol {rtol:.1e}: failed: {exc}")
                if "budget" in str(exc):
                    done.add(name)  # tighter runs would take longer still
                continue
            runs[name].append((rtol, wall, err))
            print(f"  {name:16s} rtol {rtol:.1e}: {wall:7.3f} s  tip error {err:.1e}")
            if err < 0.1 * min(TARGETS):
                done.add(name)  # tighter runs cannot lower its cost at the targets
        if time.perf_counter() - start > budget:
            print(f"  (cell budget {budget:.0f} s spent: ladder stopped at {rtol:.1e})")
            break
    wall, data, reached = run_pypde(eq, t_end, 1e-6, pypde_budget)
    if data is None:
        pypde = f"t = {reached:.3g} of {t_end} in {wall:.0f} s"
    else:
        pypde = f"{wall:.2f} s, tip error {np.abs(tips(eq, data) - ref).max():.1e}"
    print(f"  py-pde scipy BDF rtol 1e-6: {pypde}")
    cost = {name: {e: cost_at(runs[name], e) for e in TARGETS} for name in CONTENDERS}
    return dict(label=label, cost=cost, pypde=pypde)


def cost_at(runs: list[tuple[float, float, float]], target: float) -> float:
    """Wall time of the fastest run (rtol, wall, error) that reliably meets `target`:
    it and every tighter run of the ladder have an error <= target (the error at a
    fixed time is not monotonic in rtol; a lucky loose run does not count)."""
    runs = sorted(runs, reverse=True)  # loose to tight
    good = [err <= target for _, _, err in runs]
    for k in range(len(runs)):
        if all(good[k:]):
            return min(w for _, w, _ in runs[k:])
    return math.nan


def table(results: list[dict]) -> str:
    """Markdown table: our cost, and each peer's cost over ours, at every target."""
    peers = [c for c in CONTENDERS if c != OURS]
    head = ["cell"]
    for e in TARGETS:
        head += [f"ours @{e:.0e}"] + [f"{p} / ours @{e:.0e}" for p in peers]
    head.append("py-pde ScipySolver (rtol 1e-6)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for res in results:
        row = [res["label"]]
        for e in TARGETS:
            ours = res["cost"][OURS][e]
            row.append(f"{ours:.3f} s" if math.isfinite(ours) else "not reached")
            for p in peers:
                other = res["cost"][p][e]
                if math.isfinite(ours) and math.isfinite(other):
                    row.append(f"{other / ours:.2f} ({other:.3f} s)")
                else:
                    row.append("not reached" if math.isnan(other) else f"{other:.3f} s")
        row.append(res["pypde"])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def step_cost(counts=(2, 4, 8, 16), t_end=0.1, rtol=1e-4) -> None:
    """Our wall time per step attempt against the number of filaments (random bases,
    Bu 10, n = 128), for each engine and factorisation, the LU factorisations per
    attempt and the fitted exponent of the cost."""
    from budget import load

    print(f"\ncost per step attempt, ours, to t = {t_end}, rtol {rtol:g}; {load()}:")
    for engine, method in (
        ("compiled", "auto"),
        ("python", "auto"),
        ("python", "splu"),
    ):
        costs = []
        for count in counts:
            eq = make_pde(Scene(random_bases(count), 10.0))
            state = eq.get_initial_state(N_POINTS)
            kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy")
            kwargs.update(
                rtol=rtol, atol=rtol / 100, linear_solver=method, engine=engine
            )
            eq.solve(state, 1e-4, **kwargs)  # warm-up
            start = time.perf_counter()
            _, info = eq.solve(state, t_end, ret_info=True, **kwargs)
            wall = time.perf_counter() - start
            solver = info["solver"]
            steps = solver["steps"] + solver["steps_rejected"]
            costs.append(wall / steps)
            lu = solver["lu_factorizations"]
            band = f", {solver['band_lu']}" if "band_lu" in solver else ""
            print(
                f"  {engine:8s} {method:6s} N = {count:2d}: {steps:4d} attempts, "
                f"{lu:4d} LUs ({lu / steps:.2f} per attempt), "
                f"{1e3 * wall / steps:7.2f} ms per attempt "
                f"({solver['linear_solver']}{band})"
            )
        fit = np.polyfit(np.log(counts), np.log(costs), 1)[0]
        print(f"  {engine:8s} {method:6s} cost per attempt ~ N^{fit:.2f}; {load()}")


def main(
    cells, *, quick: bool = False, budget=None, pypde_budget=None, run_budget=None
):
    global RUN_BUDGET
    ladder = QUICK_LADDER if quick else LADDER
    defaults = QUICK_BUDGETS if quick else BUDGETS
    budget = defaults["budget"] if budget is None else budget
    pypde_budget = defaults["pypde_budget"] if pypde_budget is None else pypde_budget
    RUN_BUDGET = defaults["run_budget"] if run_budget is None else run_budget
    results = [
        run_cell(key, ladder, budget, pypde_budget, quick=quick) for key in cells
    ]
    print()
    print(table(results))
    if not quick:
        step_cost()
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="three cells, 3 tolerances"
    )
    parser.add_argument("--cells", nargs="*", choices=sorted(CELLS), default=None)
    parser.add_argument(
        "--budget", type=float, default=None, help="s per cell (300, quick 15)"
    )
    parser.add_argument(
        "--pypde-budget", type=float, default=None, help="s (20, quick 2)"
    )
    parser.add_argument(
        "--run-budget", type=float, default=None, help="s per SciPy run (30, quick 3)"
    )
    parser.add_argument("--step-cost", action="store_true", help="only step cost vs N")
    args = parser.parse_args()
    if args.step_cost:
        step_cost()
        raise SystemExit
    chosen = args.cells or (list(QUICK_CELLS) if args.quick else list(CELLS))
    main(
        chosen,
        quick=args.quick,
        budget=args.budget,
        pypde_budget=args.pypde_budget,
        run_budget=args.run_budget,
    )
