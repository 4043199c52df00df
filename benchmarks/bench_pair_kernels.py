"""The nonlocal pair kernels (bundling_pde.model.nonlocal_kernels): cost and accuracy.

Each package copy named on the command line (a directory holding ``bundling_pde``;
``.`` is this worktree) is measured in its own process, the copies in turn, in CPU
seconds (``time.process_time``); with ``--rounds R`` the turns are repeated R times
and each time is the least of the R (the machine is shared):

* the first-call compile time of the nonlocal rate kernel and of its Jacobian kernel;
* per call at n = 128, for the symmetric pair (Bu = 30), three asymmetric filaments
  (Bu = 2) and the N = 6 ring (Bu_j = 40), on a bent state whose tips come within
  0.2 of their base separation (so that eps_h d spans the grid spacing): the rate's
  pair kernels (every ordered pair) and their Jacobian kernels;
* one whole run: the pair at Bu = 30 from straight to steady (full form, tol 1e-5);
* with ``--tips``: the steady tips (Newton) of the pair at Bu = 2 and of the three
  filaments, eps_a = 1e-2, on n = 64, 128, 256, printed to compare across copies.

    git archive main bundling_pde | tar -x -C /tmp/main-copy
    python benchmarks/bench_pair_kernels.py /tmp/main-copy . [--rounds 2] [--tips]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

THREE_BASES = [[0.0, -0.5], [0.15, 0.5], [0.8, 0.05]]


def scenes(eps_a: float = 1e-3) -> dict:
    from bundling_pde.model.scene import Scene

    nl = dict(hydrodynamics_model="nonlocal", eps_a=eps_a)
    return {
        "pair": Scene.two_filaments(30.0, **nl),
        "three": Scene(THREE_BASES, 2.0, **nl),
        "ring6": Scene.ring(6, 40.0, **nl),
    }


def bent_state(scene, n: int) -> np.ndarray:
    """Each filament bent toward the centroid (tips at 0.2 of the base offset)."""
    from bundling_pde.model.operators import cell_centres

    s = cell_centres(n)
    w = s**2 * (6 - 4 * s + s**2) / 3  # 0 at the base, 1 at the tip
    centre = scene.bases.mean(axis=0)
    out = np.empty((scene.num_filaments, 2, n))
    for i, base in enumerate(scene.bases):
        off = base - centre
        twist = 0.1 * np.array([-off[1], off[0]])
        out[i] = base[:, None] - (0.8 * off - twist)[:, None] * w
    return out.reshape(-1, n)


def use_copy(path: str) -> None:
    """Import ``bundling_pde`` from `path`, not from the editable install."""
    sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in repr(f)]
    sys.path.insert(0, path)
    import bundling_pde

    assert os.path.dirname(os.path.dirname(bundling_pde.__file__)) == path


def per_call(fn, repeat: int) -> float:
    fn()
    start = time.process_time()
    for _ in range(repeat):
        fn()
    return (time.process_time() - start) / repeat


def worker(tips: bool) -> dict:
    from bundling_pde.model.nonlocal_model import NonlocalPDE
    from bundling_pde.model.operators import clamped_free_operators
    from bundling_pde.solve.scene import steady_state

    out = {}
    n = 128
    cases = scenes()
    for name, scene in cases.items():
        eq = NonlocalPDE(scene)
        pos = bent_state(scene, n).reshape(scene.num_filaments, 2, n)
        force = -clamped_free_operators(n).fourth_derivative(pos, scene.bases)
        bu = np.asarray(eq.bundling_numbers(0.0), dtype=float)
        if name == "pair":
            start = time.process_time()
            eq._pair_terms(pos, force, bu, jac=False)
            out["compile rate kernel (s)"] = time.process_time() - start
            start = time.process_time()
            eq._pair_terms(pos, force, bu, jac=True)
            out["compile Jacobian kernel (s)"] = time.process_time() - start
        rep = 20 if name == "pair" else 4
        out[f"{name}: rate kernels (ms)"] = 1e3 * per_call(
            lambda eq=eq, pos=pos, f=force, bu=bu: eq._pair_terms(
                pos, f, bu, jac=False
            ),
            rep,
        )
        out[f"{name}: Jacobian kernels (ms)"] = 1e3 * per_call(
            lambda eq=eq, pos=pos, f=force, bu=bu: eq._pair_terms(pos, f, bu, jac=True),
            max(1, rep // 4),
        )
    start = time.process_time()
    run = steady_state(cases["pair"], grid_points=n, reduce=False, tol=1e-5)
    out["pair Bu = 30 to steady (s)"] = time.process_time() - start
    out["pair Bu = 30: t steady"] = float(run.summary()["t"])
    if tips:
        out.update(steady_tips())
    return out


def steady_tips() -> dict:
    from bundling_pde.model.nonlocal_model import NonlocalPDE
    from bundling_pde.model.operators import clamped_free_operators
    from bundling_pde.model.scene import Scene
    from bundling_pde.numerics.newton import newton_steady_state

    nl = dict(hydrodynamics_model="nonlocal", eps_a=1e-2)
    cases = {
        "pair Bu = 2": Scene.two_filaments(2.0, **nl),
        "three Bu = 2": Scene(THREE_BASES, 2.0, **nl),
    }
    out = {}
    for name, scene in cases.items():
        eq = NonlocalPDE(scene)
        for n in (64, 128, 256):
            state, _ = newton_steady_state(eq, eq.get_initial_state(n), xtol=1e-10)
            pos = np.asarray(state.data).reshape(scene.num_filaments, 2, n)
            tips = clamped_free_operators(n).tip_value(pos)
            out[f"tips {name}, n = {n}"] = tips.ravel().tolist()
    return out


def main(copies: list[str], tips: bool, rounds: int) -> None:
    """Run the copies in turn, `rounds` times; each time is the least over rounds."""
    results = {}
    for r in range(rounds):
        for path in copies:
            cmd = [sys.executable, __file__, "--worker", os.path.abspath(path)]
            cmd += ["--tips"] if tips and r == 0 else []
            proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
            new = json.loads(proc.stdout.splitlines()[-1])
            old = results.setdefault(path, new)
            for k, v in new.items():
                if not k.startswith("tips") and k.endswith("s)"):
                    old[k] = min(old[k], v)
    keys = [k for k in results[copies[0]] if not k.startswith("tips")]
    print(f"{'':38s}" + "".join(f"{c[-14:]:>16s}" for c in copies))
    for k in keys:
        print(f"{k:38s}" + "".join(f"{results[c][k]:16.4g}" for c in copies))
    if tips:
        tip_report(results, copies)


def tip_report(results: dict, copies: list[str]) -> None:
    """Largest tip change between the first copy and each other one, and the
    Richardson error estimate (second order) of the first copy."""
    first = results[copies[0]]
    for name in ("pair Bu = 2", "three Bu = 2"):
        t = {n: np.array(first[f"tips {name}, n = {n}"]) for n in (64, 128, 256)}
        err128 = np.abs(t[128] - t[256]).max() * 4 / 3
        err64 = np.abs(t[64] - t[128]).max() * 4 / 3
        print(f"{name}: error estimate n = 64: {err64:.2e}, n = 128: {err128:.2e}")
        for c in copies[1:]:
            for n in (64, 128, 256):
                other = np.array(results[c][f"tips {name}, n = {n}"])
                change = np.abs(other - t[n]).max()
                print(f"  {name}, n = {n}: tip change {c}: {change:.2e}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("copies", nargs="*", default=["."])
    parser.add_argument("--tips", action="store_true")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--worker", metavar="PATH", help="measure the copy at PATH")
    args = parser.parse_args()
    if args.worker:
        use_copy(args.worker)
        print(json.dumps(worker(args.tips)))
    else:
        main(args.copies, args.tips, args.rounds)
