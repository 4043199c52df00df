"""Three ways to compose compiled term functions into one numba kernel, measured.

A toy kernel adds two terms at every point. Each way runs in three fresh processes
sharing one numba disk cache (a temporary folder), so the second and third show
whether the cache hits; each process prints its wall time up to the first result and
the per-call time of the kernel afterwards (best of five batches of 20000 calls):

* ``args``: ``@njit`` term functions passed to the kernel as arguments;
* ``njit closure``: a kernel built by a closure factory over ``@njit`` terms;
* ``jitable closure``: the same over ``register_jitable`` terms (what
  ``bundling_pde.model.terms`` does).

    python benchmarks/numba_composition.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

MODULE = """
import numba as nb
from numba.extending import register_jitable

def _terms(decorate):
    @decorate
    def t_a(out, i, x, p):
        out[i] += p[0] * x

    @decorate
    def t_b(out, i, x, p):
        out[i] += p[1] * x * x

    return t_a, t_b

NJIT_A, NJIT_B = _terms(nb.njit(cache=True))
JIT_A, JIT_B = _terms(register_jitable)

@nb.njit(cache=True)
def args_kernel(data, out, p, f1, f2):
    for i in range(data.shape[0]):
        f1(out, i, data[i], p)
        f2(out, i, data[i], p)

def closure_kernel(f1, f2):
    @nb.njit(cache=True)
    def kernel(data, out, p):
        for i in range(data.shape[0]):
            f1(out, i, data[i], p)
            f2(out, i, data[i], p)
    return kernel
"""

RUN = """
import sys, time
import numpy as np
start = time.perf_counter()
import composition as c
x, o, p = np.ones(10), np.zeros(10), np.array([1.0, 2.0])
way = sys.argv[1]
if way == "args":
    call = lambda: c.args_kernel(x, o, p, c.NJIT_A, c.NJIT_B)
elif way == "njit closure":
    k = c.closure_kernel(c.NJIT_A, c.NJIT_B)
    call = lambda: k(x, o, p)
else:
    k = c.closure_kernel(c.JIT_A, c.JIT_B)
    call = lambda: k(x, o, p)
call()
first = time.perf_counter() - start
best = float("inf")
for _ in range(5):
    t = time.perf_counter()
    for _ in range(20000):
        call()
    best = min(best, (time.perf_counter() - t) / 20000)
print(f"{first:.2f} {1e6 * best:.1f}")
"""


def main():
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "composition.py").write_text(MODULE)
        for way in ("args", "njit closure", "jitable closure"):
            rows = []
            for _ in range(3):
                out = subprocess.run(
                    [sys.executable, "-c", RUN, way],
                    cwd=tmp,
                    capture_output=True,
                    text=True,
                    check=True,
                )
                rows.append(out.stdout.split())
            firsts = ", ".join(f"{float(r[0]):.2f} s" for r in rows)
            calls = ", ".join(f"{float(r[1]):.1f} us" for r in rows)
            cached = len(list((Path(tmp) / "__pycache__").glob("*.nbc")))
            print(f"{way:16s} process to first result: {firsts}; per call: {calls}")
            print(f"{'':16s} cache entries (all ways so far): {cached}")


if __name__ == "__main__":
    main()
