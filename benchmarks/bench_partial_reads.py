"""Reading a run file while it is written: how many reads fail.

Starts ``bundling-pde run scenes/two_filaments.toml --bu 60 --t-end 50 --interval
0.01 --out run.h5`` in a temporary folder and, once ``run.h5.partial`` exists, calls
:func:`~bundling_pde.io.storage.load_run` on it a fixed number of times (the code
path of ``bundling-pde play run.h5.partial``), then ends the run with SIGTERM.
Prints the reads, the failures (with the first message) and the stored states seen.

    python benchmarks/bench_partial_reads.py            # 200 reads
    PYTHONPATH=/work/main python benchmarks/bench_partial_reads.py   # another tree
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bundling_pde
from bundling_pde.io.storage import load_run

SCENE = Path(bundling_pde.__file__).parents[1] / "scenes" / "two_filaments.toml"
RUN = ["--bu", "60", "--t-end", "50", "--interval", "0.01"]


def main(reads: int = 200) -> dict:
    """Read the growing ``.partial`` `reads` times; return the counts."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run.h5"
        partial = Path(folder) / "run.h5.partial"
        cmd = [
            sys.executable,
            "-m",
            "bundling_pde",
            "run",
            str(SCENE),
            "--out",
            str(out),
        ]
        proc = subprocess.Popen(
            cmd + RUN, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        while not partial.exists():
            if proc.poll() is not None:
                raise RuntimeError("the run ended before writing")
            time.sleep(0.05)
        seen, failures, first = [], 0, None
        for _ in range(reads):
            try:
                seen.append(len(load_run(partial).times))
            except ValueError as err:
                failures += 1
                first = first or str(err)
        proc.send_signal(signal.SIGTERM)
        proc.wait()
    return {
        "package": str(Path(bundling_pde.__file__).parent),
        "reads": reads,
        "failures": failures,
        "first_failure": first,
        "states_first": seen[0] if seen else None,
        "states_last": seen[-1] if seen else None,
        "never_decreasing": seen == sorted(seen),
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reads", type=int, default=200)
    print(json.dumps(main(parser.parse_args().reads), indent=1))
