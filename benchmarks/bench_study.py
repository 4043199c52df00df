"""The study machinery's cost: the error-map study on 1 and 2 local Dask workers,
and the overhead per case of a study against calling the task directly.

1. ``studies/error_map_small.toml`` (6 continuation cases, n = 32) with
   ``--workers 1`` and ``--workers 2`` (a fresh LocalCluster and output folder each;
   the wall time includes starting the cluster, which is also timed alone);
2. 20 cheap cases (steady, Bu = 0.5, n = 16): the task called directly in a loop,
   the study run in this process (``workers=0``: records and table only), and on a
   LocalCluster of one worker; overhead per case = (study - direct) / cases.

Everything is bounded by steps and model time; timings are wall times of one run
each, side by side in this one process. Run: ``python benchmarks/bench_study.py``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from bundling_pde.model.scene import Scene
from bundling_pde.study.execute import run_study
from bundling_pde.study.spec import load_study, parse_study
from bundling_pde.study.tasks import TASKS

ROOT = Path(__file__).parents[1]
ERROR_MAP = ROOT / "studies" / "error_map_small.toml"
CHEAP = {
    "task": "steady",
    "scene": Scene.two_filaments(0.5).to_dict(),
    "options": {"grid_points": 16, "t_max": 5.0},
    "grid": {"repulsion.strength": [3000.0 + k for k in range(20)]},
}


def timed(fn, *args, **kwargs) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - start, out


def cluster_start() -> float:
    """Seconds to start (and close) a LocalCluster of one worker and its client."""
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None)
    client = Client(cluster)
    client.wait_for_workers(1)
    seconds = time.perf_counter() - start
    client.close()
    cluster.close()
    return seconds


def main() -> dict:
    """Run both measurements; return (and print) the numbers."""
    work = Path(tempfile.mkdtemp(prefix="bench_study_"))
    out: dict = {"cpu_count": os.cpu_count(), "load": os.getloadavg()}
    try:
        study = load_study(ERROR_MAP)
        for workers in (1, 2):
            secs, res = timed(
                run_study,
                study,
                work / f"map{workers}",
                workers=workers,
                progress=False,
            )
            out[f"error_map_{workers}_workers_s"] = secs
            assert res["done"] == len(study.cases), res
        out["error_map_speedup"] = (
            out["error_map_1_workers_s"] / out["error_map_2_workers_s"]
        )
        cheap = parse_study(CHEAP)
        scene_opts = [(Scene.from_dict(c.scene), c.options) for c in cheap.cases]
        TASKS["steady"](*scene_opts[0], None)  # warm up imports and caches
        direct, _ = timed(lambda: [TASKS["steady"](s, o, None) for s, o in scene_opts])
        inline, _ = timed(run_study, cheap, work / "inline", workers=0, progress=False)
        dask, _ = timed(run_study, cheap, work / "dask1", workers=1, progress=False)
        start = cluster_start()
        n = len(cheap.cases)
        out.update(
            cases=n,
            direct_per_case_s=direct / n,
            inline_overhead_per_case_s=(inline - direct) / n,
            dask_overhead_per_case_s=(dask - start - direct) / n,
            cluster_start_s=start,
            load_after=os.getloadavg(),
        )
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
