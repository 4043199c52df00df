"""Paper Figs. 11 and 12: unbundling when one or more motors reverse.

From the steady bundled state of identical filaments on the ring, the Bundling number
of some filaments changes sign at t = 0: N = 2 (+50 / -50), N = 3 (+40 / -40), and
N = 6 with the four patterns of Fig. 12 (one; two adjacent; two every-other; two
opposite at -40, the others at +40).

Which Bu the paper's numbers are is not said. ``reading="ring"`` (default) takes them
as the ring number of Sec. N filaments, Bu_N = (N - 1) Bu_j, so each filament has
Bu_j = +-Bu_N / (N - 1); ``reading="filament"`` takes them as Bu_j of the general
equation. (For N = 2 the two agree.) Where the straight start does not bundle at that
Bu (N = 6 at Bu_N = 40 only crosses), the bundled state is made at Bu_N = 60 (Fig.
9) and continued at Bu: it lies on the bundled branch, which persists far below the
bundling threshold (hysteresis, Fig. 7).

Measured, from the largest winding (units of pi, ``bundling_pde.analysis.diagnostics``):
bundling takes ``t_bundle`` (some pair first turns by 3 pi from straight); unbundling
``t_unbundle``, the first moment every pair of a reversed and a co-rotating filament
turns by less than 3 pi (infinite if it never does), and ``t_half``, when the largest
such winding has made half of its change to its final value. Times are resolved to
0.001. With six filaments the winding alone misleads (a reversed filament can unwind
below 3 pi while still touching the bundle, or stay wound while its tip splays out),
so ``t_separate`` is also measured, the paper's "separation": the first moment the
smallest distance (over s) between a reversed and a co-rotating filament exceeds
:data:`SEPARATED`. Writes ``output/unbundling_<reading>.png``: per case the start
state and the shapes at :data:`SNAPSHOTS` after the reversal and at the end. With
``--model nonlocal`` the same cases in the nonlocal model (bundled, prepared and
reversed in it), ``output/unbundling_<reading>_nonlocal.png``; ``--cases`` runs only
the cases named (e.g. ``--cases N=2 N=3``, Fig. 11 alone); with ``--twist`` the
twist-bend term the paper drops is on (``docs/twist.md``; suffix ``_twist``).

Run: ``python scripts/unbundling.py [--grid-points 128] [--reading ring|filament]
[--model local|nonlocal] [--cases NAME ...] [--twist]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from pde import CallbackTracker

from bundling_pde.analysis.diagnostics import (
    classify_regime,
    pair_distances,
    scene_validity,
    winding_angle,
)
from bundling_pde.io.plotting import (
    FIGURE_MODELS,
    model_note,
    model_suffix,
    plot_shapes_3d,
    save_figure,
    shape_limit,
    validity_note,
)
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene

OUT = Path(__file__).parents[1] / "output"
CASES = {  # name: (N, Bu, reversed filaments, 0-based)
    "N=2": (2, 50.0, [0]),
    "N=3": (3, 40.0, [0]),
    "N=6 one": (6, 40.0, [0]),
    "N=6 two adjacent": (6, 40.0, [0, 1]),
    "N=6 two every-other": (6, 40.0, [0, 2]),
    "N=6 two opposite": (6, 40.0, [0, 3]),
}
SNAPSHOTS = (0.003, 0.03, 0.3)  # times after the reversal drawn in the sequence
SEPARATED = 0.2  # h0, 20 radii: measured in contact 0.03-0.12, separated 0.3-1
PREPARE_BU_N = 60.0  # Fig. 9: the ring bundles from straight at Bu_N = 60
QUICK = {"grid_points": 128, "cases": ("N=2",), "t_end": 0.6}  # tests/test_scripts.py


def pair_measures(eq, state, pairs) -> tuple[float, float]:
    """Largest winding (units of pi) and smallest distance (over s) of `pairs`."""
    pos = eq.filament_positions(state)
    wind = max(abs(winding_angle(pos, i, j)) for i, j in pairs) / np.pi
    dists = pair_distances(pos)
    dist = min(dists[pair].min() for pair in pairs)
    return wind, float(dist)


def timed_run(scene, t_end, grid_points, pairs, state=None, snapshots=None):
    """Run and record the largest winding (units of pi) and the smallest distance of
    `pairs` over time, rows (t, winding, distance); with `snapshots` (a list to fill)
    also keep (t, positions) at :data:`SNAPSHOTS`."""
    eq = make_pde(scene, reduce=False if state is not None else None)
    record = []

    def measure(s, t):
        record.append((t, *pair_measures(eq, s, pairs)))
        if snapshots is not None and any(abs(t - ts) < 5e-4 for ts in SNAPSHOTS):
            if not snapshots or snapshots[-1][0] < t - 5e-4:
                snapshots.append((t, eq.filament_positions(s)))

    tracker = CallbackTracker(measure, 0.001)
    run = solve_scene(
        scene,
        t_end,
        grid_points=grid_points,
        state=state,
        interval=0.01,
        steady_tol=1e-5,
        trackers=[tracker],
    )
    return run, np.array(record)


def bundled_ring(scene, pairs, t_end, grid_points):
    """The steady bundled state of the ring `scene`, its bundling time from straight
    (first winding of 3 pi among `pairs`), and the Bu_N at which that was measured
    (the scene's own, or :data:`PREPARE_BU_N`)."""
    num = scene.num_filaments
    run, rec = timed_run(scene, t_end, grid_points, pairs)
    bu_n = (num - 1) * float(scene.bundling_number[0])
    if run.summary()["regime"] != "bundled":  # take it from the bundled branch
        prepared = scene.with_bundling_number(PREPARE_BU_N / (num - 1))
        run, rec = timed_run(prepared, t_end, grid_points, pairs)
        run = solve_scene(
            scene, t_end, grid_points=grid_points, state=run.state, steady_tol=1e-5
        )
        bu_n = PREPARE_BU_N
    bundled = rec[:, 1] >= 3
    t_bundle = rec[np.argmax(bundled), 0] if bundled.any() else np.inf
    return run, float(t_bundle), bu_n


def main(
    grid_points: int = 128,
    cases=tuple(CASES),
    t_end: float = 5.0,
    reading: str = "ring",
    model: str = "local",
    out: Path = OUT,
    report=None,
    *,
    twist: bool = False,
) -> dict:
    """Bundle, reverse, time both in `model` (with the twist-bend term if `twist`);
    draw the final shapes. Returns the times.

    `report(name, result)`, if given, is called as each case finishes (the whole
    study takes minutes; the command line prints a line per case with it).
    """
    if reading not in ("ring", "filament"):
        raise ValueError(f"reading must be 'ring' or 'filament', got {reading!r}")
    unknown = set(cases) - set(CASES)
    if unknown:
        raise ValueError(f"cases must be among {list(CASES)}, got {sorted(unknown)}")
    suffix, in_model = model_suffix(model), model_note(model)
    if twist:
        suffix, in_model = suffix + "_twist", in_model + " (with twist)"
    results = {}
    cols = len(SNAPSHOTS) + 2
    fig = plt.figure(figsize=(2.9 * cols, 3.1 * len(cases)))
    fig.subplots_adjust(wspace=0.05, hspace=0.35, top=1 - 0.7 / (3.1 * len(cases)))
    word = "Bu_N" if reading == "ring" else "Bu_j"
    for k, name in enumerate(cases):
        num, bu_paper, reversed_ids = CASES[name]
        bu = bu_paper / (num - 1) if reading == "ring" else bu_paper
        scene = Scene.ring(num, bu, hydrodynamics_model=model, twist=twist)
        pairs = [(i, j) for i in range(num) for j in range(i + 1, num)]
        bundle, t_bundle, bundled_at = bundled_ring(scene, pairs, t_end, grid_points)
        signs = np.ones(num)
        signs[reversed_ids] = -1
        flipped = scene.with_bundling_number(bu * signs)
        # unbundled: every reversed filament has left every co-rotating one
        mixed = [(i, j) for i, j in pairs if signs[i] != signs[j]]
        start = bundle.eq.expand(bundle.state) if bundle.eq.reduced else bundle.state
        snaps: list = []
        unbundle, rec = timed_run(
            flipped, t_end, grid_points, mixed, state=start, snapshots=snaps
        )
        unbundled, separated = rec[:, 1] < 3, rec[:, 2] > SEPARATED
        w0, w_end = rec[0, 1], rec[-1, 1]
        half = np.abs(rec[:, 1] - w0) >= abs(w_end - w0) / 2
        start_regime = bundle.summary()["regime"]
        final = unbundle.summary()
        results[name] = {
            "bu_filament": bu,
            "t_bundle": t_bundle,
            "bundled_at_bu_n": bundled_at,
            "start_regime": start_regime,
            "t_unbundle": float(rec[np.argmax(unbundled), 0])
            if unbundled.any()
            else np.inf,
            "t_half": float(rec[np.argmax(half), 0]),
            "t_separate": float(rec[np.argmax(separated), 0])
            if separated.any()
            else np.inf,
            "winding_mixed": (float(w0), float(w_end)),
            "distance_mixed": (float(rec[0, 2]), float(rec[-1, 2])),
            "final": final,
        }
        if report is not None:
            report(name, results[name])
        frames = [(0.0, bundle.positions)] + snaps + [(unbundle.t, unbundle.positions)]
        lim = shape_limit(*(pos for _, pos in frames))
        colors = ["C1" if sg < 0 else "C0" for sg in signs]
        prepared = (
            "" if bundled_at == (num - 1) * bu else f", made at Bu_N = {bundled_at:g}"
        )
        for c, (t, pos) in enumerate(frames[:cols]):
            ax = fig.add_subplot(len(cases), cols, k * cols + c + 1, projection="3d")
            if c == 0:
                text = (
                    f"{name}, {word} = +-{bu_paper:g}\nstart: {start_regime}{prepared}"
                )
            else:
                text = f"t = {t:.3g} after reversal, {classify_regime(pos)}"
                note = validity_note(scene_validity(pos, scene))
                text += f"\n{note}" if note else ""
            plot_shapes_3d(
                pos,
                ax,
                title=text,
                lim=lim,
                colors=colors,
                marked=reversed_ids,
                numbers=True,
            )
    fig.suptitle(
        f"Figs. 11 and 12: unbundling, Bu read as {word}; blue co-rotating, orange "
        f"counter-rotating (red dot at the base); x, y at one equal scale per row"
        f"{in_model}",
        fontsize=10,
        y=0.995,
    )
    save_figure(fig, out / f"unbundling_{reading}{suffix}.png")
    return results


def print_case(name: str, r: dict) -> None:
    """One line of the results of case `name`."""
    w0, w1 = r["winding_mixed"]
    print(
        f"{name:20s} Bu_j = {r['bu_filament']:5.3g}: bundles in t = "
        f"{r['t_bundle']:.3f} (at Bu_N = {r['bundled_at_bu_n']:g}), start "
        f"{r['start_regime']}; reversed: winding {w0:.2f} -> {w1:.2f} pi, half "
        f"way at t = {r['t_half']:.3f}, below 3 pi at t = {r['t_unbundle']:.3f}; "
        f"distance {r['distance_mixed'][0]:.3f} -> {r['distance_mixed'][1]:.3f}, "
        f"separated at t = {r['t_separate']:.3f}; final {r['final']['regime']}",
        flush=True,
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--reading", choices=["ring", "filament"], default="ring")
    parser.add_argument("--model", choices=FIGURE_MODELS, default="local")
    parser.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--twist", action="store_true")
    args = parser.parse_args()
    main(
        args.grid_points,
        cases=tuple(args.cases),
        reading=args.reading,
        model=args.model,
        report=print_case,
        twist=args.twist,
    )
