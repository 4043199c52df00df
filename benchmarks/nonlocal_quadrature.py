"""Quadrature error of the nonlocal integrals against an adaptive reference.

A fixed smooth test pair (centre line (0.3 s^2, 0.1 s^3), separation d turning by
3 s^2 radians) with a smooth force density; eps_h = 0.1, eps_a = 1e-3; the rotlet
(Bu = 1) and stokeslet flows at five targets (s = 0.03 ... 0.97) from
``nonlocal_model.pair_flow`` against ``scipy.integrate.quad`` on the exact curves,
at d = 0.8 h0 and d = 0.03 h0 (three filament radii), against n and against the
panel parameters (nodes per panel, largest panel in grid spacings).

    python benchmarks/nonlocal_quadrature.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from test_nonlocal import _force, _geometry, _reference  # noqa: E402

from bundling_pde.model.nonlocal_model import pair_flow  # noqa: E402
from bundling_pde.model.operators import cell_centres  # noqa: E402

EPS_H, EPS_A = 0.1, 1e-3
TARGETS = (0.03, 0.25, 0.5, 0.77, 0.97)


def error(d, n, **kw):
    s = cell_centres(n)
    ri, rj = _geometry(s, d)
    flow = pair_flow(ri, rj, _force(s), 1.0, EPS_A, EPS_H, **kw)
    start = time.perf_counter()
    for _ in range(10):
        pair_flow(ri, rj, _force(s), 1.0, EPS_A, EPS_H, **kw)
    wall = (time.perf_counter() - start) / 10
    err = scale = 0.0
    for t in TARGETS:
        k = int(round(t * n - 0.5))
        ref = _reference(s[k], d, EPS_H, EPS_A)
        err = max(err, np.abs(flow[:, k] - ref).max())
        scale = max(scale, np.abs(ref).max())
    return err / scale, wall


if __name__ == "__main__":
    print("d      n    order max_panel  rel. error   ms per pair")
    for d in (0.8, 0.03):
        for n in (32, 64, 128, 256):
            e, w = error(d, n)
            print(f"{d:<6g} {n:<4d} {8:<5d} {4:<9g} {e:10.2e} {1e3 * w:10.3f}")
        for order, panel in ((4, 4), (4, 2), (8, 8), (8, 16), (16, 16)):
            e, w = error(d, 128, order=order, max_panel=panel)
            print(
                f"{d:<6g} {128:<4d} {order:<5d} {panel:<9g} {e:10.2e} {1e3 * w:10.3f}"
            )
