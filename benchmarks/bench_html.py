"""The 3D page and the ParaView files of a long run: time to write, size of the page.

Solves the bundling pair at Bu = 60, n = 128, to t = 10 stored every 0.005 (2001
states, as ``scripts/playback_demo.py`` stores them), then times, each as the best of
three wall times with the CPU time (user + system) of that call beside it, since the
wall time on a shared machine depends on its load (printed):

* ``write_html`` from the run file in this process (loading the file included,
  imports already done), its size and the number of states the page holds;
* the whole command ``bundling-pde play RUN.h5 --html`` in a new process (imports,
  the PNG pictures and the page), and ``bundling-pde play RUN.h5`` without the page;
* ``write_vtk`` of every stored state (once).

    python benchmarks/bench_html.py [--interval 0.005]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bundling_pde.io.html_view import plot_run_3d, write_html
from bundling_pde.io.vtk_export import write_vtk
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed(run, repeats: int = 3) -> tuple[float, float]:
    """Best wall time of `repeats` calls of ``run()`` and the CPU time of that call."""
    best = (float("inf"), float("inf"))
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), _cpu()
        run()
        best = min(best, (time.perf_counter() - wall, _cpu() - cpu))
    return round(best[0], 2), round(best[1], 2)


def main(interval: float = 0.005, t_end: float = 10.0, grid_points: int = 128):
    with tempfile.TemporaryDirectory() as tmp:
        run_file = Path(tmp) / "bu60.h5"
        start = time.perf_counter()
        solve_scene(
            Scene.two_filaments(60.0),
            t_end,
            grid_points=grid_points,
            interval=interval,
            storage_path=run_file,
        )
        solve = time.perf_counter() - start
        page = Path(tmp) / "view.html"
        html = timed(lambda: write_html(run_file, page))
        frames = len(plot_run_3d(run_file).layout.meta["frame_indices"])
        cli = [sys.executable, "-m", "bundling_pde.cli", "play", str(run_file)]
        play = {
            name: timed(
                lambda e=extra: subprocess.run(
                    [*cli, *e], check=True, capture_output=True
                )
            )
            for name, extra in [("play", []), ("play_html", ["--html"])]
        }
        vtk = timed(lambda: write_vtk(run_file, Path(tmp) / "vtk"), 1)
        vtk_bytes = sum(f.stat().st_size for f in (Path(tmp) / "vtk").iterdir())
        stored = len(list((Path(tmp) / "vtk").glob("*.vtp")))
        return {
            "run": f"Bu = 60 pair, n = {grid_points}, t = 0..{t_end:g}, every {interval:g}",
            "solve_seconds": round(solve, 2),
            "stored_states": stored,
            "html_frames": frames,
            "html_megabytes": round(page.stat().st_size / 1e6, 2),
            "write_html_wall_cpu_seconds": html,
            "cli_play_wall_cpu_seconds": play["play"],
            "cli_play_html_wall_cpu_seconds": play["play_html"],
            "write_vtk_wall_cpu_seconds": vtk,
            "vtk_megabytes": round(vtk_bytes / 1e6, 1),
            "load_average": round(os.getloadavg()[0], 1),
        }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interval", type=float, default=0.005)
    args = parser.parse_args()
    json.dump(main(args.interval), sys.stdout, indent=1)
    print()
