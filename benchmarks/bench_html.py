"""The 3D page and the ParaView files of a long run: time to write, size of the page.

Solves the bundling pair at Bu = 60, n = 128, to t = 10 stored every 0.005 (2001
states, as ``scripts/playback_demo.py`` stores them), then times (best of up to
three; a call over 2 s is not repeated):

* ``write_html`` from the run file in this process (loading the file included,
  imports already done), its size and the number of states the page holds;
* the whole command ``bundling-pde play RUN.h5 --html`` in a new process (imports,
  the PNG pictures and the page);
* ``write_vtk`` of every stored state (once).

    python benchmarks/bench_html.py [--interval 0.005]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from budget import best_of

from bundling_pde.html_view import plot_run_3d, write_html
from bundling_pde.run import solve_scene
from bundling_pde.scene import Scene
from bundling_pde.vtk_export import write_vtk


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
        wall_html, _ = best_of(lambda: write_html(run_file, page), 3)
        frames = len(plot_run_3d(run_file).layout.meta["frame_indices"])
        cli = [sys.executable, "-m", "bundling_pde.cli", "play", str(run_file)]
        wall_cli, _ = best_of(
            lambda: subprocess.run([*cli, "--html"], check=True, capture_output=True),
            3,
        )
        wall_vtk, _ = best_of(lambda: write_vtk(run_file, Path(tmp) / "vtk"), 1)
        vtk_bytes = sum(f.stat().st_size for f in (Path(tmp) / "vtk").iterdir())
        stored = len(list((Path(tmp) / "vtk").glob("*.vtp")))
        return {
            "run": f"Bu = 60 pair, n = {grid_points}, t = 0..{t_end:g}, every {interval:g}",
            "solve_seconds": round(solve, 2),
            "stored_states": stored,
            "html_seconds": round(wall_html, 2),
            "html_megabytes": round(page.stat().st_size / 1e6, 2),
            "html_frames": frames,
            "cli_play_html_seconds": round(wall_cli, 2),
            "vtk_seconds": round(wall_vtk, 2),
            "vtk_megabytes": round(vtk_bytes / 1e6, 1),
        }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interval", type=float, default=0.005)
    args = parser.parse_args()
    json.dump(main(args.interval), sys.stdout, indent=1)
    print()
