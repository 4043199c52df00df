"""The band LU of the compiled engine: its own ``dgbtf2`` in numba against LAPACK's
blocked ``dgbtrf``, the measurement behind the size rule ``LAPACK_BANDWIDTH`` of
:mod:`bundling_pde.numerics.compiled_rosenbrock`.

1. Per factorisation, on band matrices of the engine's shape for N filaments (n = 128
   points, half-bandwidths 8 N - 2, m = 256 N unknowns; random entries, a dominant
   diagonal, so that pivoting happens but the matrix stays regular): milliseconds,
   best of a few, for ``band_factor`` (numba ``dgbtf2``), ``dgbtrf`` on one BLAS
   thread and ``dgbtrf`` on OpenBLAS's own threads.
2. Whole runs of the compiled engine with a Jacobian and an LU at every step (fixed
   steps, ``jacobian_reuse=1``), random bases at Bu = 10 (one filament: the reduced
   pair), each band LU forced in turn and interleaved: milliseconds per step, which
   include the engine's round trip to Python for every LAPACK factorisation.

    python benchmarks/bench_band_lu.py
"""

from __future__ import annotations

import time

import numpy as np
from bench_peers import random_bases
from budget import load
from scipy.linalg import lapack
from threadpoolctl import threadpool_limits

from bundling_pde.model.factory import make_pde
from bundling_pde.model.scene import Scene
from bundling_pde.numerics import compiled_rosenbrock
from bundling_pde.numerics.band_lu import band_factor

N_POINTS = 128


def best(work, repeats: int) -> float:
    """Least wall time (ms) of `repeats` calls of `work`."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times)


def per_factorisation(counts=(1, 2, 3, 4, 8, 16)) -> None:
    """Part 1 of the module docstring."""
    rng = np.random.default_rng(0)
    print("per factorisation (ms, best of a few):")
    print("  N   kl      m  dgbtf2 (numba)  dgbtrf 1 thread  dgbtrf threads")
    for count in counts:
        kl = ku = 8 * count - 2
        m = 2 * count * N_POINTS
        matrix = np.zeros((m, 2 * kl + ku + 1))
        matrix[:, kl:] = 0.1 * rng.standard_normal((m, kl + ku + 1))
        matrix[:, kl + ku] += 3.0
        work, piv = matrix.copy(), np.zeros(m, dtype=np.int64)
        repeats = max(3, 200 // count**2)

        def numba(work=work, piv=piv, matrix=matrix, kl=kl, ku=ku):
            work[:] = matrix
            band_factor(work, piv, kl, ku)

        def ours_lapack(work=work, matrix=matrix, kl=kl, ku=ku):
            work[:] = matrix
            lapack.dgbtrf(work.T, kl, ku, overwrite_ab=1)

        numba()  # compile or load
        cost = [best(numba, repeats)]
        with threadpool_limits(1, user_api="blas"):
            cost.append(best(ours_lapack, repeats))
        cost.append(best(ours_lapack, repeats))
        print(f"  {count:2d} {kl:4d} {m:6d} " + "".join(f"{c:16.3f}" for c in cost))


def per_step(counts=(1, 2, 3, 4), t_end=0.02, dt=2e-4) -> None:
    """Part 2 of the module docstring."""
    print("compiled engine, a Jacobian and an LU per step (ms per step):")
    print("  N   kl  dgbtf2 (numba)  dgbtrf")
    rules = (10**9, 0)  # LAPACK_BANDWIDTH: never, always
    default = compiled_rosenbrock.LAPACK_BANDWIDTH
    for count in counts:
        scene = Scene.two_filaments(10.0) if count == 1 else None
        eq = make_pde(scene or Scene(random_bases(count), 10.0))
        state = eq.get_initial_state(N_POINTS)
        kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy")
        kwargs.update(engine="compiled", adaptive=False, dt=dt, jacobian_reuse=1)
        cost = {rule: [] for rule in rules}
        try:
            for _ in range(3):  # interleaved
                for rule in rules:
                    compiled_rosenbrock.LAPACK_BANDWIDTH = rule
                    eq.solve(state, 2 * dt, **kwargs)  # warm-up
                    start = time.perf_counter()
                    _, info = eq.solve(state, t_end, ret_info=True, **kwargs)
                    wall = time.perf_counter() - start
                    cost[rule].append(1e3 * wall / info["solver"]["steps"])
        finally:
            compiled_rosenbrock.LAPACK_BANDWIDTH = default
        kl = info["solver"]["bandwidth"][0]
        print(f"  {count:2d} {kl:4d}" + "".join(f"{min(cost[r]):16.3f}" for r in rules))


if __name__ == "__main__":
    print(load())
    per_factorisation()
    per_step()
    print(load())
