"""Paper Fig. 12 (label ``UnBu6``): does the N = 6 bundle unbundle under any setting?

The paper shows "steady unbundled states" for six filaments on a ring after the
motors of one or two of them reverse (four patterns, Bu = +-40). What the paper
leaves open is varied here, one or two factors at a time around a baseline:

- the reading of Bu = 40: per filament (Bu_j = 40) or as the ring number
  (Bu_N = (N - 1) Bu_j = 40, Bu_j = 8);
- the repulsion prefactor k (1, 100, 3000; 3000 is our calibration) and exponent q
  (4, 12);
- the grid (n = 64, 128);
- the start state: the steady bundle formed from straight at Bu = 40 ("steady"), or
  a bundle formed at Bu = 60 and then lowered to 40 ("60 -> 40"), both in the same
  reading;
- the time horizon (each run is followed to `t_end`, stopping early once steady).

For each of the four reversal patterns (``scripts/unbundling.py``) it records whether
and when the reversed filaments separate: the smallest in-plane distance (over s)
between a reversed and a co-rotating filament first exceeds :data:`SEPARATED` =
0.2 h0. A separation that does not last (distance back below 0.2 h0 at the end) is
reported as such. Runs are bounded in wall time (:data:`WALL_LIMIT` seconds each);
a run stopped by it reports the time it reached.

Run: ``python scripts/unbundling_study.py [--grid-points 128]`` (up to an hour on
one core); the table it prints is quoted in the README.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from pde import CallbackTracker
from pde.trackers.base import FinishedSimulation

from bundling_pde.analysis.diagnostics import pair_distances
from bundling_pde.io.plotting import COLORS, save_figure
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Repulsion, Scene
from bundling_pde.solve.scene import solve_scene

sys.path.insert(0, str(Path(__file__).parent))
from unbundling import CASES, SEPARATED  # noqa: E402

OUT = Path(__file__).parents[1] / "output"
PATTERNS = tuple(name for name in CASES if name.startswith("N=6"))
BASE = {
    "reading": "filament",
    "strength": 3000.0,
    "q": 4.0,
    "grid_points": 128,
    "start": "steady",
    "t_end": 5.0,
}
SETTINGS = {  # name: changes to BASE
    "baseline (Bu_j = 40)": {},
    "Bu_N = 40": {"reading": "ring"},
    "k = 100": {"strength": 100.0},
    "k = 1": {"strength": 1.0},
    "q = 12": {"q": 12.0},
    "q = 12, k = 100": {"q": 12.0, "strength": 100.0},
    "q = 12, k = 1": {"q": 12.0, "strength": 1.0},
    "n = 64": {"grid_points": 64},
    "start 60 -> 40": {"start": "prepared"},
    "Bu_N, start 60 -> 40": {"reading": "ring", "start": "prepared"},
    "Bu_N, k = 100": {"reading": "ring", "strength": 100.0},
    "horizon t = 20": {"t_end": 20.0},
}
WALL_LIMIT = 120.0  # seconds of wall time per run
PREPARE_BU = 60.0
QUICK = {
    "settings": ("Bu_N = 40",),
    "patterns": ("N=6 two opposite",),
    "grid_points": 32,
    "t_end": 0.6,
}


def _wall_stop(limit: float):
    """A tracker that ends the run after `limit` seconds of wall time."""
    start = time.perf_counter()

    def check(state, t):
        if time.perf_counter() - start > limit:
            raise FinishedSimulation(f"wall-time limit {limit:g} s at t = {t:.3g}")

    return CallbackTracker(check, 0.001)


def bundle(setting: dict, grid_points: int, t_end: float):
    """The bundled start of the ring in `setting`, as a full (unreduced) state."""
    scale = 1 / 5 if setting["reading"] == "ring" else 1.0  # Bu_j = Bu_N / (N - 1)
    rep = Repulsion(q=setting["q"], strength=setting["strength"])
    scene = Scene.ring(6, 40.0 * scale, repulsion=rep)
    kw = {"grid_points": grid_points, "steady_tol": 1e-5, "interval": 0.01}
    kw["trackers"] = [_wall_stop(WALL_LIMIT)]
    if setting["start"] == "prepared":
        run = solve_scene(scene.with_bundling_number(PREPARE_BU * scale), t_end, **kw)
        kw["trackers"] = [_wall_stop(WALL_LIMIT)]
        run = solve_scene(scene, t_end, state=run.state, **kw)
    else:
        run = solve_scene(scene, t_end, **kw)
    return scene, run


def unbundle(scene: Scene, run, reversed_ids, grid_points: int, t_end: float) -> dict:
    """Reverse `reversed_ids` and follow the closest reversed/co-rotating distance."""
    signs = np.ones(6)
    signs[list(reversed_ids)] = -1
    flipped = replace(scene, bundling_number=scene.bundling_number * signs)
    mixed = [(i, j) for i in range(6) for j in range(i + 1, 6) if signs[i] != signs[j]]
    record = []

    def measure(state, t):
        dists = pair_distances(eq.filament_positions(state))
        record.append((t, min(dists[p].min() for p in mixed)))

    eq = make_pde(flipped, reduce=False)
    wall = time.perf_counter()
    result = solve_scene(
        flipped,
        t_end,
        grid_points=grid_points,
        state=run.eq.expand(run.state),
        reduce=False,
        interval=0.01,
        steady_tol=1e-5,
        trackers=[CallbackTracker(measure, 0.001), _wall_stop(WALL_LIMIT)],
    )
    rec = np.array(record)
    apart = rec[:, 1] > SEPARATED
    stop = result.info.get("controller", {}).get("stop_reason", "")
    return {
        "t_separate": float(rec[np.argmax(apart), 0]) if apart.any() else np.inf,
        "distance": (float(rec[0, 1]), float(rec[:, 1].max()), float(rec[-1, 1])),
        "t_reached": result.t,
        "steady": bool(result.steady and result.steady.reached),
        "wall_limited": "wall-time" in str(stop),
        "wall_s": time.perf_counter() - wall,
        "series": rec,
    }


def plot_study(results: dict, patterns, path: Path) -> None:
    """Closest reversed/co-rotating distance against time, one panel per pattern."""
    fig, axes = plt.subplots(
        1,
        len(patterns),
        figsize=(3.6 * len(patterns), 3.6),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    handles = {}
    for ax, pattern in zip(axes[0], patterns, strict=True):
        for k, (name, by) in enumerate(results.items()):
            rec = by.get(pattern, {}).get("series")
            if rec is None or len(rec) < 2:
                continue
            keep = rec[:, 0] > 0
            (line,) = ax.plot(
                rec[keep, 0],
                rec[keep, 1],
                color=COLORS[k % len(COLORS)],
                ls=("-", "--", ":")[(k // len(COLORS)) % 3],
                lw=1.2 if k < len(COLORS) else 1.6,
            )
            handles.setdefault(name, line)
        ax.axhline(SEPARATED, color="r", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_title(f"{pattern[4:]} reversed", fontsize=9)
        ax.set_xlabel("t / T_b after the reversal")
    axes[0, 0].set_ylabel("closest reversed / co-rotating distance / h0")
    fig.legend(
        list(handles.values()), list(handles), fontsize=7, loc="outside right center"
    )
    fig.suptitle(
        "Fig. 12 study: N = 6 at Bu = +-40; red dotted: separated (0.2 h0)", fontsize=10
    )
    save_figure(fig, path)


def main(
    settings=tuple(SETTINGS),
    patterns=PATTERNS,
    grid_points: int | None = None,
    t_end: float | None = None,
    out: Path = OUT,
) -> dict:
    """Run every setting and pattern; return {setting: {pattern: result}}.

    `grid_points` and `t_end`, when given, override those of every setting.
    """
    results = {}
    for name in settings:
        setting = {**BASE, **SETTINGS[name]}
        n = grid_points or setting["grid_points"]
        horizon = t_end or setting["t_end"]
        try:
            scene, start = bundle(setting, n, horizon)
        except Exception as err:  # noqa: BLE001  (no bundle to start from is a result)
            results[name] = {"start_regime": f"failed: {type(err).__name__}: {err}"}
            print(name, results[name], flush=True)
            continue
        results[name] = {"start_regime": start.summary()["regime"]}
        for pattern in patterns:
            ids = CASES[pattern][2]
            try:
                results[name][pattern] = unbundle(scene, start, ids, n, horizon)
            except Exception as err:  # noqa: BLE001  (a failed run is a result)
                results[name][pattern] = {"error": f"{type(err).__name__}: {err}"}
            print(
                _row(
                    f"{name} [{results[name]['start_regime']}]",
                    pattern,
                    results[name][pattern],
                ),
                flush=True,
            )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plot_study(results, patterns, out / "unbundling_study.png")
    np.savez(  # the distance series, to redraw without rerunning
        out / "unbundling_study.npz",
        **{
            f"{name} | {p}": r["series"]
            for name, by in results.items()
            for p, r in by.items()
            if isinstance(r, dict) and "series" in r
        },
    )
    plain = {
        name: {
            p: {k: v for k, v in r.items() if k != "series"}
            if isinstance(r, dict)
            else r
            for p, r in by.items()
        }
        for name, by in results.items()
    }
    (out / "unbundling_study.json").write_text(json.dumps(plain, indent=1))
    return results


def _row(name: str, pattern: str, r: dict) -> str:
    if "error" in r:
        return f"| {name} | {pattern[4:]} | failed: {r['error'][:60]} | | | |"
    d0, dmax, d1 = r["distance"]
    if np.isfinite(r["t_separate"]):
        sep = f"t = {r['t_separate']:.3f}" + ("" if d1 > SEPARATED else " (rejoins)")
    else:
        sep = "no"
    end = "steady" if r["steady"] else ("wall limit" if r["wall_limited"] else "t_end")
    return (
        f"| {name} | {pattern[4:]} | {sep} | {d0:.3f} / {dmax:.3f} / {d1:.3f} | "
        f"{r['t_reached']:.2f} ({end}) | {r['wall_s']:.0f} s |"
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=None)
    parser.add_argument("--settings", nargs="*", default=list(SETTINGS))
    args = parser.parse_args()
    res = main(args.settings, grid_points=args.grid_points)
    print(
        "| setting | pattern | separates (> 0.2 h0) | distance start / max / end "
        "(h0) | t reached | wall |"
    )
    print("|---|---|---|---|---|---|")
    for name, by_pattern in res.items():
        for pattern, r in by_pattern.items():
            if pattern != "start_regime":
                print(_row(f"{name} [{by_pattern['start_regime']}]", pattern, r))
