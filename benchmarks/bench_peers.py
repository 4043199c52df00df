"""The default solve against the stiff solvers a performance-minded user would pick.

The matrix (n = 128, from the straight start to ``t_end``; :data:`CELLS`):

* ``pair2``: the pair at Bu = 2, reduced, to t = 8 (the smooth approach to its
  steady state);
* ``pair30``, ``pair60``: the pair at Bu = 30 and 60, reduced, to t = 3;
* ``pair30_20``: the pair at Bu = 30 and 20, full form, to t = 3;
* ``three``: three filaments at asymmetric bases, Bu = 30, to t = 3;
* ``ring6``: the ring of six at Bu_N = 40 (Bu_j = 8), full form (``reduce=False``),
  to t = 3 (it stays on the symmetric branch; at Bu_N = 60 the full form leaves it
  before t = 1 and runs at rtol 1e-8 and 1e-10 end 0.15 apart at t = 2, so that no
  tip error below that means anything);
* ``n16``: 16 filaments at random bases (:func:`random_bases`), Bu = 10, to t = 2.

The end times of the first three are those of the held-out check; the 30/20 pair,
the three filaments and the ring run to t = 3 as the other Bu = 30 pairs (through
the crossing); N = 16 keeps t = 2, which keeps its reference run within minutes.

Contenders, interleaved in one run (for every tolerance of the ladder each contender
runs in turn, so that load on the shared machine hits all of them alike):

* ``ours``: ``solve_scene(scene, t_end, grid_points=128, rtol=rtol, atol=rtol/100)``,
  the default path of a user: the package's default solver, engine and scheme, the
  guard rails, and the energy and distance trackers at the default interval (0.05:
  what a user gets; the steps end at the tracker times), or with ``--interval end``
  at ``interval=t_end`` (trackers at the end only; not the default path). Only the
  step budget ``max_steps`` is added, which changes nothing until it is spent;
* ``cvode fd-band``: SUNDIALS CVODE (BDF, orders 1-5) through scikit-sundae on our
  compiled rate, with its own finite-difference banded Jacobian, in CVODE's normal
  mode (one call to ``t_end``, no output on the way); the unknowns are handed to it
  point by point (all components at one arclength together), which keeps the band
  narrow (8 N + 6 wide for N filaments);
* ``scipy bdf +jac``: ``scipy.integrate.solve_ivp(method="BDF")`` on our compiled rate
  with our sparse Jacobian;
* ``solver="cvode"``: our registration of CVODE (:mod:`bundling_pde.numerics.cvode`): our
  Jacobian, the guard rails after every internal step;
* ``py-pde scipy``: py-pde's ScipySolver (BDF, SciPy's dense finite-difference
  Jacobian) at rtol 1e-6 only, within a budget of rate evaluations.

Every contender runs on a ladder of rtol, ``atol = rtol / 100``. Its error is the
largest deviation of a filament tip from a tight run of the same discretisation
(CVODE with our Jacobian at rtol 1e-12, atol 1e-14; for N = 16 at rtol 1e-10, atol
1e-12, to keep the reference within minutes; with ``--quick`` CVODE fd-band at rtol
1e-10, atol 1e-12, which takes seconds where the guarded run takes minutes). At a
target error E (1e-6 and 1e-8) a contender's cost is the wall time of its fastest
run that reliably meets E (:func:`cost_at`); the table prints the others' cost over
ours (above 1: ours is faster) and PASS or FAIL against the goal (1.5x CVODE
fd-band, 2x SciPy BDF; :mod:`peers_page`). Wall times: best of three for runs under
0.5 s, after one warm-up run per contender and problem (compilation, caches).

Which runs exist is bounded by steps, not by wall time (:data:`STEP_BUDGETS`): our
step attempts, CVODE fd-band's ``max_num_steps``, the rate evaluations of SciPy's BDF,
of ``solver="cvode"`` and of py-pde's ScipySolver; a run that spends its budget is
"not reached", and the contender's tighter runs are skipped; a contender whose error
is below a tenth of the tightest target in two runs in a row (a lucky loose run does
not end its ladder) stops climbing. The table is
therefore the same on a busy and an idle machine; only the times move. A generous
wall guard per cell (:data:`WALL_GUARD`) is a safety net: when it stops a ladder the
cell says so and its entries are UNDECIDED.

    python benchmarks/bench_peers.py              # the whole matrix
    python benchmarks/bench_peers.py --write      # ... and write docs/peers.md
    python benchmarks/bench_peers.py --quick      # three cells, short ladder, ~1 min
    python benchmarks/bench_peers.py --cells pair60 n16 --interval end
    python benchmarks/bench_peers.py --step-cost  # our cost per step against N, per engine
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import NamedTuple

import numpy as np
import peers_page
from budget import best_of, load
from scipy import sparse
from scipy.integrate import solve_ivp

from bundling_pde.model.factory import make_pde
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.scene import Scene
from bundling_pde.numerics import rosenbrock as _solver  # noqa: F401  (registers "rosenbrock")
from bundling_pde.solve.scene import solve_scene

TARGETS = (1e-6, 1e-8)
LADDER = tuple(10.0 ** (-k / 2) for k in range(4, 19))  # rtol 1e-2 ... 1e-9
QUICK_LADDER = (1e-4, 1e-6, 1e-8)
N_POINTS = 128
STEP_BUDGETS = {
    "ours": 20_000,  # step attempts (solve_scene's max_steps)
    "cvode fd-band": 20_000,  # CVODE's max_num_steps, one call to t_end
    "scipy bdf +jac": 20_000,  # rate evaluations
    'solver="cvode"': 20_000,  # rate evaluations
    "py-pde scipy": 5_000,  # rate evaluations (its Jacobian: one per unknown)
}
"""dict: the budget of one run of each contender, in steps or rate evaluations"""
QUICK_STEP_BUDGETS = {
    **STEP_BUDGETS,
    "scipy bdf +jac": 10_000,
    'solver="cvode"': 10_000,
    "py-pde scipy": 300,
}
"""dict: the budgets of ``--quick``"""
BUDGETS = dict(STEP_BUDGETS)
"""dict: the budgets in force (:data:`STEP_BUDGETS`, or with ``--quick``
:data:`QUICK_STEP_BUDGETS`)"""
WALL_GUARD = 7200.0
"""float: seconds of one cell after which its ladder stops (a safety net, reported)"""
QUICK_WALL_GUARD = 300.0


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


class Cell(NamedTuple):
    """One cell of the matrix: what the table calls it, its scene, the end time and
    ``reduce`` of :func:`~bundling_pde.model.factory.make_pde` (`None`: the default)."""

    label: str
    scene: object
    t_end: float
    reduce: bool | None = None


CELLS = {
    "pair2": Cell("pair Bu 2 (reduced), t = 8", lambda: Scene.two_filaments(2.0), 8.0),
    "pair30": Cell("pair Bu 30 (reduced), t = 3", lambda: Scene.two_filaments(30.0), 3.0),
    "pair60": Cell("pair Bu 60 (reduced), t = 3", lambda: Scene.two_filaments(60.0), 3.0),
    "pair30_20": Cell(
        "pair Bu 30/20 (full), t = 3",
        lambda: Scene(bases=[(0.0, 0.5), (0.0, -0.5)], bundling_number=[30.0, 20.0]),
        3.0,
    ),
    "three": Cell(
        "three asymmetric Bu 30, t = 3",
        lambda: Scene(
            bases=[(0.0, -0.5), (0.6, 0.3), (-0.4, 0.4)], bundling_number=30.0
        ),
        3.0,
    ),
    "ring6": Cell(
        "ring of 6 Bu_N 40 (full), t = 3",
        lambda: Scene.ring(6, 40.0, ring_number=True),
        3.0,
        False,
    ),
    "n16": Cell("N = 16 random Bu 10, t = 2", lambda: Scene(random_bases(16), 10.0), 2.0),
}  # fmt: skip
QUICK_CELLS = ("pair30", "pair60", "pair30_20")


class NotReached(Exception):
    """A run spent its step budget before ``t_end``."""


class _Spent(BaseException):
    """Raised by a counted rate (a BaseException: no solver treats it as NaN)."""


def counted(rate, budget: int):
    """`rate` that raises :class:`_Spent` on its ``budget + 1``-th call."""
    calls = [0]

    def limited(*args):
        calls[0] += 1
        if calls[0] > budget:
            raise _Spent
        return rate(*args)

    return limited


class Problem(NamedTuple):
    """A cell being measured: its scene, ``reduce`` and the PDE the peers solve."""

    scene: Scene
    reduce: bool | None
    eq: object


LOG: list[str] = []
"""list: the lines printed by the matrix (the raw lines of the page)"""


def say(line: str = "") -> None:
    """Print `line` and keep it in :data:`LOG`."""
    print(line, flush=True)
    LOG.append(line)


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


# -- contenders: each returns the final state data and what its run did --------------
INTERVAL: dict = {}
"""dict: ``{}`` for solve_scene's default tracker interval, else ``{"interval": "end"}``"""


def run_ours(problem: Problem, t_end, rtol):
    """The default path: :func:`~bundling_pde.solve.scene.solve_scene`."""
    interval = {"interval": t_end} if INTERVAL else {}
    run = solve_scene(
        problem.scene, t_end, grid_points=N_POINTS, reduce=problem.reduce,
        rtol=rtol, atol=rtol / 100, max_steps=BUDGETS["ours"], **interval,
    )  # fmt: skip
    if run.stop_reason == "max_steps":
        raise NotReached(f"{BUDGETS['ours']} step attempts spent at t = {run.t:.3g}")
    info = run.info["solver"]
    return run.state.data, f"{info['steps']} steps, {info['steps_rejected']} rejected"


def run_cvode_band(problem: Problem, t_end, rtol, atol=None, *, budget=None):
    """CVODE with its own banded finite-difference Jacobian, in normal mode."""
    from sksundae.cvode import CVODE

    eq = problem.eq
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

    budget = BUDGETS["cvode fd-band"] if budget is None else budget
    solver = CVODE(
        rhs, method="BDF", linsolver="band", lband=lower, uband=upper, rtol=rtol,
        atol=rtol / 100 if atol is None else atol, max_num_steps=budget,
    )  # fmt: skip
    solver.init_step(0.0, state.data.ravel()[perm])
    sol = solver.step(t_end, method="normal", tstop=t_end)
    if sol.status == -1:  # CV_TOO_MUCH_WORK
        raise NotReached(f"max_num_steps {budget} spent at t = {sol.t:.3g}")
    if not sol.success:
        raise RuntimeError(f"CVODE: {sol.message}")
    return sol.y[inverse].reshape(shape), f"{sol.nfev} rate evaluations"


def run_scipy_bdf(problem: Problem, t_end, rtol):
    eq = problem.eq
    state = eq.get_initial_state(N_POINTS)
    shape = state.data.shape
    budget = BUDGETS["scipy bdf +jac"]
    try:
        sol = solve_ivp(
            counted(compiled_rate(eq, state), budget), (0.0, t_end),
            state.data.ravel(), method="BDF",
            jac=lambda t, y: eq.jacobian(y.reshape(shape), t), rtol=rtol,
            atol=rtol / 100, t_eval=[t_end],
        )  # fmt: skip
    except _Spent:
        raise NotReached(f"{budget} rate evaluations spent") from None
    if not sol.success:
        raise RuntimeError(f"SciPy BDF: {sol.message}")
    done = f"{sol.nfev} rate evaluations, {sol.nlu} LU"
    return sol.y[:, -1].reshape(shape), done


def run_cvode_ours(problem: Problem, t_end, rtol, atol=None, *, budget=None):
    """Our registered ``solver="cvode"``: CVODE with our Jacobian and guard rails."""
    eq = problem.eq
    budget = BUDGETS['solver="cvode"'] if budget is None else budget
    make_rate = eq.make_evolution_rate
    eq.make_evolution_rate = lambda *a, **k: counted(make_rate(*a, **k), budget)
    state = eq.get_initial_state(N_POINTS)
    try:
        res, info = eq.solve(
            state, t_end, solver="cvode", tracker=None, backend="numpy", rtol=rtol,
            atol=rtol / 100 if atol is None else atol, ret_info=True,
        )  # fmt: skip
    except _Spent:
        raise NotReached(f"{budget} rate evaluations spent") from None
    finally:
        del eq.make_evolution_rate  # the instance attribute set above
    return res.data, f"{info['solver']['steps']} steps"


CONTENDERS = {
    "ours": run_ours,
    "cvode fd-band": run_cvode_band,
    "scipy bdf +jac": run_scipy_bdf,
    'solver="cvode"': run_cvode_ours,
}
OURS = "ours"


def run_pypde(eq, t_end, rtol, budget: int):
    """py-pde's ScipySolver (BDF, finite-difference Jacobian) within `budget` rate
    evaluations: (wall, final data or None, time reached)."""
    rate, reached = eq.rate_array, [0.0]

    def limited(data, t=0):
        reached[0] = max(reached[0], t)
        return rate(data, t)

    eq.rate_array = counted(limited, budget)
    state = eq.get_initial_state(N_POINTS)
    start = time.perf_counter()
    try:
        res = eq.solve(
            state, t_end, solver="scipy", method="BDF", tracker=None,
            backend="numpy", rtol=rtol, atol=rtol / 100,
        )  # fmt: skip
    except _Spent:
        return time.perf_counter() - start, None, reached[0]
    finally:
        del eq.rate_array  # the instance attribute set above
    return time.perf_counter() - start, res.data, t_end


# -- the matrix ------------------------------------------------------------------------
def reference(problem: Problem, t_end: float, *, quick: bool) -> np.ndarray:
    """Tip positions of the tight reference run (see the module docstring)."""
    eq = problem.eq
    rows = eq.get_initial_state(N_POINTS).data.shape[0]
    eq.check_guards = False  # the reference run only
    try:
        if quick:  # CVODE without the guard rails (run after every step): seconds
            data, _ = run_cvode_band(problem, t_end, 1e-10, atol=1e-12, budget=10**9)
        else:
            tol = 1e-12 if rows <= 16 else 1e-10  # N = 16: minutes otherwise
            data, _ = run_cvode_ours(problem, t_end, tol, atol=tol / 100, budget=10**9)
    finally:
        eq.check_guards = True
    return tips(eq, data)


def run_cell(key: str, ladder, *, quick: bool = False) -> dict:
    cell = CELLS[key]
    scene = cell.scene()
    problem = Problem(scene, cell.reduce, make_pde(scene, reduce=cell.reduce))
    eq, t_end = problem.eq, cell.t_end
    rows = eq.get_initial_state(N_POINTS).data.shape[0]
    ref = reference(problem, t_end, quick=quick)
    say(f"\n{cell.label}: {rows} fields x {N_POINTS} points, to t = {t_end}")
    for run in CONTENDERS.values():  # warm-up: compilation, caches, patterns
        run(problem, 1e-3, 1e-4)
    runs: dict[str, list[tuple[float, float, float]]] = {c: [] for c in CONTENDERS}
    done: set[str] = set()
    start, guard = time.perf_counter(), None
    for rtol in ladder:
        for name, run in CONTENDERS.items():
            if name in done:
                continue
            began = time.perf_counter()
            try:
                wall, (data, what) = best_of(
                    lambda run=run, rtol=rtol: run(problem, t_end, rtol), long=0.5
                )
            except NotReached as exc:  # tighter runs would take more steps still
                spent = time.perf_counter() - began
                say(f"  {name:16s} rtol {rtol:.1e}: not reached: {exc} ({spent:.1f} s)")
                done.add(name)
                continue
            except Exception as exc:  # a contender that fails says how, once
                say(f"  {name:16s} rtol {rtol:.1e}: failed: {exc}")
                continue
            err = float(np.abs(tips(eq, data) - ref).max())
            runs[name].append((rtol, wall, err))
            say(
                f"  {name:16s} rtol {rtol:.1e}: {wall:7.3f} s  tip error {err:.1e}  "
                f"({what})"
            )
            if settled(runs[name]):
                done.add(name)  # tighter runs cannot lower its cost at the targets
        if time.perf_counter() - start > (QUICK_WALL_GUARD if quick else WALL_GUARD):
            guard = f"wall guard hit: ladder stopped after rtol {rtol:.1e}"
            say(f"  ({guard}; this cell's entries are UNDECIDED)")
            break
    budget = BUDGETS["py-pde scipy"]
    wall, data, reached = run_pypde(eq, t_end, 1e-6, budget)
    if data is None:
        pypde = (
            f"t = {reached:.3g} of {t_end} in {budget} rate evaluations ({wall:.0f} s)"
        )
    else:
        pypde = f"{wall:.2f} s, tip error {np.abs(tips(eq, data) - ref).max():.1e}"
    say(f"  py-pde scipy BDF rtol 1e-6: {pypde}")
    cost = {name: {e: cost_at(runs[name], e) for e in TARGETS} for name in CONTENDERS}
    return dict(label=cell.label, cost=cost, pypde=pypde, guard=guard)


def settled(runs: list[tuple[float, float, float]]) -> bool:
    """Whether the last two runs (rtol, wall, error) both have an error below a tenth
    of the tightest target (one lucky loose run does not end the ladder)."""
    last = runs[-2:]
    return len(last) == 2 and all(err < 0.1 * min(TARGETS) for *_, err in last)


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
    """Markdown table: our cost, each peer's cost over ours, PASS or FAIL."""
    peers = [c for c in CONTENDERS if c != OURS]
    text, found = peers_page.goal_table(results, TARGETS, peers)
    return text + "\n\n" + peers_page.summary(found)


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
    cells, *, quick: bool = False, interval: str = "default", write: bool = False
) -> list[dict]:
    """Run the `cells`; print the table (and with `write` the page docs/peers.md)."""
    BUDGETS.clear()
    BUDGETS.update(QUICK_STEP_BUDGETS if quick else STEP_BUDGETS)
    INTERVAL.clear()
    if interval == "end":
        INTERVAL["interval"] = "end"
    LOG.clear()
    start, before = time.strftime("%H:%M UTC", time.gmtime()), load()
    wall = time.perf_counter()
    say(f"{before}; ours: {_describe_ours()}")
    ladder = QUICK_LADDER if quick else LADDER
    results = []
    for key in cells:  # each cell's rows as soon as it is done
        results.append(run_cell(key, ladder, quick=quick))
        print(table(results[-1:]), flush=True)
    after = load()
    say(f"\n{after}")
    print()
    print(table(results))
    if write:
        meta = dict(
            command="python benchmarks/bench_peers.py " + " ".join(sys.argv[1:]),
            start=start, wall=time.perf_counter() - wall, load_before=before,
            load_after=after, ours=_describe_ours(), targets=TARGETS,
            peers=[c for c in CONTENDERS if c != OURS],
            interval="t_end (`--interval end`, not the default path)"
            if INTERVAL else "solve_scene's default interval, 0.05",
            budgets=_describe_budgets(),
            pypde_budget=f"{BUDGETS['py-pde scipy']} rate evaluations",
        )  # fmt: skip
        print(f"wrote {peers_page.write_page(results, meta, LOG)}")
    elif not quick:
        step_cost()
    return results


def _describe_ours() -> str:
    """What solve_scene runs by default (from the info of a short run)."""
    run = solve_scene(Scene.two_filaments(30.0), 1e-3, grid_points=N_POINTS)
    info = run.info["solver"]
    what = [info.get("class", "?")] + [
        f"{key} {info[key]}"
        for key in ("engine", "scheme", "linear_solver")
        if key in info
    ]
    return ", ".join(what)


def _describe_budgets() -> str:
    """The budgets in force, in words."""
    units = {"ours": "step attempts", "cvode fd-band": "steps"}
    return "; ".join(
        f"{name}: {value} {units.get(name, 'rate evaluations')}"
        for name, value in BUDGETS.items()
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="three cells, 3 tolerances"
    )
    parser.add_argument("--cells", nargs="*", choices=list(CELLS), default=None)
    parser.add_argument(
        "--interval",
        choices=("default", "end"),
        default="default",
        help="ours' tracker interval: solve_scene's default or t_end",
    )
    parser.add_argument("--write", action="store_true", help="write docs/peers.md")
    parser.add_argument("--step-cost", action="store_true", help="only step cost vs N")
    args = parser.parse_args()
    if args.step_cost:
        step_cost()
        raise SystemExit
    chosen = args.cells or (list(QUICK_CELLS) if args.quick else list(CELLS))
    main(chosen, quick=args.quick, interval=args.interval, write=args.write)
