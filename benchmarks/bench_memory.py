"""Memory estimate of a run (``bundling_pde.solve.scene.estimate_memory``) against its peak.

Each case runs in a fresh process (so peaks do not mix): a line of N filaments 0.5 h0
apart at Bu = 8, stepped for up to 8 s of wall time; the peak resident memory above
the process's size before the solve is compared with the estimate that
``solve_scene`` checks against the available memory before allocating.

    python benchmarks/bench_memory.py
"""

from __future__ import annotations

import resource
import subprocess
import sys

CASES = [(2, 2048), (10, 1024), (20, 1024)]
"""(filaments, grid points)"""


def measure(num: int, grid_points: int) -> None:
    """Run one case in this process and print estimate and peak."""
    import numpy as np

    from bundling_pde.model.scene import Scene
    from bundling_pde.solve.scene import estimate_memory, solve_scene

    scene = Scene(np.c_[0.5 * np.arange(num), np.zeros(num)], 8.0)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    run = solve_scene(scene, 1.0, grid_points=grid_points, max_wall=8.0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before
    est = estimate_memory(scene, grid_points, reduced=False)
    print(
        f"N = {num:3d}, n = {grid_points:5d}: estimate {est / 2**20:6.0f} MiB, "
        f"peak {peak / 2**20:6.0f} MiB above the {before / 2**20:.0f} MiB before "
        f"({run.info['solver']['steps']} steps, "
        f"{run.info['solver'].get('linear_solver')} LU)",
        flush=True,
    )


if __name__ == "__main__":
    if len(sys.argv) == 3:
        measure(int(sys.argv[1]), int(sys.argv[2]))
    else:
        for num, n in CASES:
            subprocess.run([sys.executable, __file__, str(num), str(n)], check=True)
