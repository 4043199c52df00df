"""Largest relative differences between the model before and after model/terms.py.

The old code is a copy of the package renamed ``bundling_pde_old`` (see
``benchmarks/bench_terms.py``). At random states (seeded): the local models (pair
and ring of three, in full and reduced, with and without coupling and repulsion,
n = 64: numpy rate, compiled rate, Jacobian), the nonlocal model (every combination
of the kernel forms, n = 48: rate, Jacobian), ``pair_flow`` and the operators of
``analysis/stability.py``.

    python benchmarks/terms_roundoff.py --old /tmp/old
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import sys
import warnings

import numpy as np

FORMS = ("off", "local", "straight", "nonlocal")
CHANGES = (
    {},
    {"bending_coupling": False},
    {"repulsion": None},
    {"repulsion": None, "bending_coupling": False},
)


def _rel(new, old):
    new, old = np.asarray(new), np.asarray(old)
    return float(np.abs(new - old).max() / max(np.abs(old).max(), 1e-300))


def local(pkgs, rng):
    worst = np.zeros(3)
    for factory, args, reduce in (
        ("two_filaments", (3.0,), False),
        ("two_filaments", (3.0,), None),
        ("ring", (3, 10.0), False),
        ("ring", (3, 10.0), None),
    ):
        for changes in CHANGES:
            eqs = [
                run.make_pde(
                    dataclasses.replace(getattr(scene, factory)(*args), **changes),
                    reduce=reduce,
                )
                for run, scene in pkgs
            ]
            state = eqs[0].get_initial_state(64)
            data = state.data + 0.05 * rng.standard_normal(state.data.shape)
            out = [
                (
                    eq.rate_array(data, 0.3),
                    eq.make_evolution_rate(state, "numba")(data, 0.3),
                    eq.jacobian(data).toarray(),
                )
                for eq in eqs
            ]
            worst = np.maximum(worst, [_rel(a, b) for a, b in zip(*out, strict=True)])
    print(
        f"local models: rate {worst[0]:.1e}, compiled rate {worst[1]:.1e}, "
        f"Jacobian {worst[2]:.1e}"
    )


def _dense(jac) -> np.ndarray:
    """A Jacobian as a dense array: the nonlocal one is dense already, a sparse one
    (the local forms, or an older copy of the package) is converted."""
    return jac.toarray() if hasattr(jac, "toarray") else np.asarray(jac)


def nonlocal_model(names, rng):
    mods = [importlib.import_module(f"{name}.model.nonlocal_model") for name in names]
    scenes = [importlib.import_module(f"{name}.model.scene").Scene for name in names]
    worst = np.zeros(2)
    for rot in FORMS:
        for stk in FORMS:
            eqs = [
                mod.NonlocalPDE(scene.ring(3, 10.0), rotlet=rot, stokeslet=stk)
                for mod, scene in zip(mods, scenes, strict=True)
            ]
            data = eqs[0].get_initial_state(48).data + 0.05 * rng.standard_normal(
                (6, 48)
            )
            out = [(eq.rate_array(data), _dense(eq.jacobian(data))) for eq in eqs]
            worst = np.maximum(worst, [_rel(a, b) for a, b in zip(*out, strict=True)])
    p = rng.standard_normal((3, 2, 48))
    flows = [mod.pair_flow(p[0], p[1] + 2, p[2], 3.0, 1e-3, 0.1) for mod in mods]
    print(
        f"nonlocal model: rate {worst[0]:.1e}, Jacobian {worst[1]:.1e}; "
        f"pair_flow {_rel(*flows):.1e}"
    )


def stability(names, rng):
    mods = [importlib.import_module(f"{name}.analysis.stability") for name in names]
    for n in (12, 48, 200):
        d4 = [mod.fourth_order_d4(n)[1] for mod in mods]
        print(f"fourth_order_d4, n = {n}: {_rel(*d4):.1e}")
    s, d4 = mods[0].fourth_order_d4(40)
    x, y = 0.1 * rng.random(40), -0.5 + 0.1 * rng.random(40)
    x4, y4 = rng.random(40), rng.random(40)
    ops = [mod.linear_operator(2.0, x, y, x4, y4, d4) for mod in mods]
    print(f"linear_operator: {_rel(*ops):.1e}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", required=True, help="folder holding bundling_pde_old")
    args = parser.parse_args()
    sys.path.insert(0, args.old)
    warnings.filterwarnings("ignore")
    names = ("bundling_pde", "bundling_pde_old")
    pkgs = [
        (
            importlib.import_module(f"{name}.io.run"),
            importlib.import_module(f"{name}.model.scene").Scene,
        )
        for name in names
    ]
    rng = np.random.default_rng(1)
    local(pkgs, rng)
    nonlocal_model(names, rng)
    stability(names, rng)


if __name__ == "__main__":
    main()
