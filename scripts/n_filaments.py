"""Paper Figs. 9 and 10 (labels ``NFilaments_SS3``, ``Asymmetry``): symmetric rings of
N = 3 and 6, and three asymmetric filaments.

Fig. 9: N = 3 and N = 6 evenly on the circle of diameter h0 at the paper's N-filament
number Bu_N = 60 (per filament Bu_N / (N - 1)), solved as one filament (Eq. eq:finalN):
crossing at intermediate times, bundled at the end.

Fig. 10: bases [0, -0.05 L], [0, 0.25 L], [0, 0.05 L] with Bu = 30. The paper's text
is not consistent: it takes eps_h as "the largest ratio between filament-filament
distance and L", calls the spacing 3:1, and then gives eps_h = 0.1, while these bases
are 0.1 L, 0.2 L and 0.3 L apart. We follow the first two statements: h0 = 0.3 L
(eps_h = 0.3, the largest spacing; 0.3 L : 0.1 L is the 3:1 ratio), so the bases are
(0, -1/6), (0, 5/6), (0, 1/6) in units of h0 and Bu = 30 for every filament. Then
the closest pair (1 and 3) crosses and bundles first and filament 2 bundles with the
pair, as the paper describes. The other reading, h0 = 0.1 L (eps_h = 0.1, bases
(0, -0.5), (0, 2.5), (0, 0.5)), is run as well: there the closest pair bundles but
filament 2 only crosses the pair (the pair's Bu = 30 is below the two-filament
bundling threshold, about 40). The script records when each pair crosses (winding
3 pi/4) and bundles (winding 3 pi). Writes ``output/n_filaments.png``; with ``--model
nonlocal`` the same scenes in the nonlocal model, ``output/n_filaments_nonlocal.png``;
with ``--twist`` the twist-bend term the paper drops is on (``docs/twist.md``; suffix
``_twist``).

Run: ``python scripts/n_filaments.py [--grid-points 128] [--model local|nonlocal]
[--twist]``
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt
from pde import CallbackTracker

from bundling_pde.analysis.diagnostics import classify_regime, scene_validity
from bundling_pde.io.plotting import (
    FIGURE_MODELS,
    model_note,
    model_suffix,
    plot_shapes_3d,
    save_figure,
    shape_limit,
    validity_note,
)
from bundling_pde.io.trackers import WindingTracker
from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene

OUT = Path(__file__).parents[1] / "output"
ASYMMETRIC = Scene([[0, -1 / 6], [0, 5 / 6], [0, 1 / 6]], 30.0, eps_h=0.3)
ASYMMETRIC_H01 = Scene([[0, -0.5], [0, 2.5], [0, 0.5]], 30.0)  # the other reading
CASES = {  # the rows of the figure
    "N = 3": Scene.ring(3, 60.0, ring_number=True),
    "N = 6": Scene.ring(6, 60.0, ring_number=True),
    "asymmetric": ASYMMETRIC,
    "asymmetric, eps_h = 0.1": ASYMMETRIC_H01,
}
PAIRS = [(0, 2), (0, 1), (1, 2)]  # closest pair first
QUICK = {"grid_points": 128, "t_end": 0.1}  # tests/test_scripts.py (coarser grids
# under-resolve the tight asymmetric bundle and crawl)


def first_times(scene, t_end, grid_points, snapshots):
    """Run `scene`; return the run, snapshots and when each pair crossed / bundled."""
    eq = make_pde(scene)
    winding = WindingTracker(eq, 0.005, pairs=PAIRS)
    snaps = []

    def keep(state, t):
        if any(abs(t - ts) < 1e-9 for ts in snapshots):
            snaps.append((t, eq.filament_positions(state)))

    run = solve_scene(
        scene,
        t_end,
        grid_points=grid_points,
        interval=0.01,
        steady_tol=1e-5,
        trackers=[winding, CallbackTracker(keep, 0.005)],
    )
    events = {
        f"{name} {pair[0] + 1}-{pair[1] + 1}": winding.first_time(level, k)
        for k, pair in enumerate(PAIRS)
        for name, level in (("cross", 0.75), ("bundle", 3.0))
    }
    return run, snaps, events


def main(
    grid_points: int = 128,
    t_end: float = 3.0,
    model: str = "local",
    cases=None,
    out: Path = OUT,
    *,
    twist: bool = False,
) -> dict:
    """Draw Figs. 9 and 10 in `model` (with the twist-bend term if `twist`); return
    the crossing and bundling times.

    `cases` (default all) names the rows to run, keys of :data:`CASES`."""
    suffix, in_model = model_suffix(model), model_note(model)
    if twist:
        suffix, in_model = suffix + "_twist", in_model + " (with twist)"
    unknown = set(cases or ()) - set(CASES)
    if unknown:
        raise ValueError(f"cases must be among {list(CASES)}, got {sorted(unknown)}")
    cases = {
        name: replace(scene, hydrodynamics_model=model, twist=twist)
        for name, scene in CASES.items()
        if cases is None or name in cases
    }
    labels = {
        "N = 3": "Fig. 9, N = 3: Bu_N = 60\n(Bu_j = 30), eps_h = 0.1",
        "N = 6": "Fig. 9, N = 6: Bu_N = 60\n(Bu_j = 12), eps_h = 0.1",
        "asymmetric": "Fig. 10: Bu_j = 30,\neps_h = 0.3 (3:1 spacing)",
        "asymmetric, eps_h = 0.1": "Fig. 10, other reading:\nBu_j = 30, eps_h = 0.1",
    }
    snapshots = (0.02, 0.05, 0.1)
    fig = plt.figure(figsize=(13, 3.6 * len(cases)))
    fig.subplots_adjust(wspace=0.15, hspace=0.35)
    results = {}
    for row, (name, scene) in enumerate(cases.items()):
        run, snaps, events = first_times(scene, t_end, grid_points, snapshots)
        results[name] = {"events": events, "final": run.summary(), "t": run.t}
        frames = snaps + [(run.t, run.positions)]
        lim = shape_limit(*(pos for _, pos in frames))
        for k, (t, pos) in enumerate(frames):
            ax = fig.add_subplot(len(cases), 4, 4 * row + k + 1, projection="3d")
            text = f"t = {t:.3g}, {classify_regime(pos)}"
            note = validity_note(scene_validity(pos, scene))
            text += f"\n{note}" if note else ""
            if k == 0:
                text = f"{labels[name]}{in_model}\n{text}"
            plot_shapes_3d(pos, ax, title=text, lim=lim, numbers=True)
    save_figure(fig, out / f"n_filaments{suffix}.png")
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-points", type=int, default=128)
    parser.add_argument("--model", choices=FIGURE_MODELS, default="local")
    parser.add_argument("--twist", action="store_true")
    args = parser.parse_args()
    result = main(args.grid_points, model=args.model, twist=args.twist)
    for name, r in result.items():
        print(
            f"{name}: final {r['final']['regime']} at t = {r['t']:.3g}, "
            f"min distance {r['final']['min_distance']:.3f}"
        )
        for event, t in r["events"].items():
            print(f"    {event}: t = {t}")
