"""Running a study on Dask: resumable, one record per case, the table kept current.

:func:`run_study` skips every case whose record says ``"done"``, sends the others
to Dask workers (a :class:`distributed.LocalCluster` of processes started here, or
a running scheduler given by its address), and as each case ends writes its record
and rebuilds ``results.csv`` (both atomically, see :mod:`~bundling_pde.study.table`).
A case that raises records its one-line error (status ``"failed"``) and the others go
on; a case whose scene the grid makes invalid (``eps_a >= eps_h``) is recorded as
``"invalid"`` without being sent. Rerunning computes the missing and failed cases
only. Workers need only the installed package: a case travels as plain data (task,
scene table, options, run-file path) and comes back as plain data. Run files are
written by the worker, so on a cluster `DIR` must be on a shared file system.

.. autosummary::
   :nosignatures:

   run_case
   run_study
   run_study_file
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..io.strict_json import strict_json
from .grid import Case
from .spec import Study, load_study
from .table import read_records, write_record, write_table

CASES_DIR = "cases"
"""str: folder of the per-case records inside the study's output folder"""
RUNS_DIR = "runs"
"""str: folder of the per-case run files"""


def run_case(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one case (on a worker); never raises.

    Args:
        payload (dict): ``task``, ``scene`` (scene-file form), ``options``,
            ``run_file`` (str or None)

    Returns:
        dict: ``status`` (``"done"`` or ``"failed"``), ``error`` (one line or None),
        ``summary`` and ``wall_time`` (seconds)
    """
    from ..model.scene import Scene
    from .tasks import TASKS

    start = time.perf_counter()
    try:
        scene = Scene.from_dict(payload["scene"])
        run_file = payload.get("run_file")
        summary = TASKS[payload["task"]](
            scene, payload["options"], Path(run_file) if run_file else None
        )
        status, error = "done", None
    except Exception as err:  # noqa: BLE001 - a failed case is a result
        summary, status = None, "failed"
        error = " ".join(f"{type(err).__name__}: {err}".split())
    return {
        "status": status,
        "error": error,
        "summary": strict_json(summary),
        "wall_time": time.perf_counter() - start,
    }


def _run_file(study: Study, case: Case) -> str | None:
    """The case's run file relative to the study's folder (None: the task stores
    none)."""
    from .tasks import RUN_FILE_SUFFIX

    suffix = RUN_FILE_SUFFIX.get(study.task)
    return f"{RUNS_DIR}/{case.key}{suffix}" if suffix else None


def _payload(study: Study, case: Case, out: Path) -> dict[str, Any]:
    run_file = _run_file(study, case)
    return {
        "task": study.task,
        "scene": case.scene,
        "options": case.options,
        "run_file": str(out.resolve() / run_file) if run_file else None,
    }


def _invalid(case: Case) -> str | None:
    """The error of a case whose scene cannot be built, else None."""
    from ..model.scene import Scene

    try:
        Scene.from_dict(case.scene)
    except (ValueError, TypeError) as err:
        values = ", ".join(f"{k} = {v!r}" for k, v in case.values.items())
        return f"{values}: {err}"
    return None


class _Book:
    """The records of a study: read at the start, written as cases end."""

    def __init__(self, study: Study, out: Path):
        self.study, self.out = study, out
        self.folder = out / CASES_DIR
        self.folder.mkdir(parents=True, exist_ok=True)
        (out / RUNS_DIR).mkdir(exist_ok=True)
        self.records = read_records(self.folder)

    def done(self, case: Case) -> bool:
        rec = self.records.get(case.key)
        return rec is not None and rec.get("status") in ("done", "invalid")

    def add(self, case: Case, result: dict[str, Any]) -> None:
        rec = {"key": case.key, "index": case.index, "values": case.values, **result}
        run_file = _run_file(self.study, case)
        if run_file is not None and result.get("status") == "done":
            rec["run_file"] = run_file
        write_record(self.folder, rec)
        self.records[case.key] = rec
        self.write_table()

    def write_table(self) -> None:
        rows = [self.records[c.key] for c in self.study.cases if c.key in self.records]
        write_table(self.out / "results.csv", self.study.grid_keys, rows)


def _client(workers: int | None, scheduler: str | None):
    """A Dask client: to `scheduler`, or to a new LocalCluster of `workers`."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - depends on the extra
        raise RuntimeError(
            "studies run on Dask: pip install 'dask[distributed]' (extra: .[dask])"
        ) from err
    if scheduler is not None:
        return Client(scheduler, timeout=30), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        host="127.0.0.1",
    )
    return Client(cluster), cluster


def run_study(
    study: Study,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the missing and failed cases of `study`; write ``out/results.csv``.

    Args:
        study (:class:`~bundling_pde.study.spec.Study`): the study
        out: output folder (created)
        workers (int or None): processes of the local cluster (default: the core
            count); 0 runs the cases one by one in this process, without Dask
        scheduler (str or None): address of a running Dask scheduler
            (``tcp://host:port``) instead of a local cluster
        progress (bool): show a progress bar (cases done, running, left)

    Returns:
        dict: ``results`` (path), ``cases``, ``computed``, ``done``, ``failed``,
        ``invalid``, ``wall_time``
    """
    if workers is not None and scheduler is not None:
        raise ValueError("give workers or scheduler, not both")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise ValueError(f"workers must be an integer >= 0, got {workers!r}")
    start = time.perf_counter()
    out = Path(out)
    book = _Book(study, out)
    todo = []
    for case in study.cases:
        if book.done(case):
            continue
        error = _invalid(case)
        if error is None:
            todo.append(case)
        else:
            book.add(case, {"status": "invalid", "error": error, "summary": None})
    book.write_table()
    dask = _client(workers, scheduler) if todo and workers != 0 else None
    bar = _Progress(len(study.cases), len(study.cases) - len(todo), progress)
    try:
        if dask is not None:
            _run_on_dask(study, todo, out, book, bar, dask[0])
        else:
            for case in todo:
                bar.running(1)
                book.add(case, run_case(_payload(study, case, out)))
                bar.finished()
    finally:
        bar.close()
        if dask is not None:
            dask[0].close()
            if dask[1] is not None:
                dask[1].close()
    status = [book.records[c.key]["status"] for c in study.cases]
    return {
        "results": str(out / "results.csv"),
        "cases": len(study.cases),
        "computed": len(todo),
        "done": status.count("done"),
        "failed": status.count("failed"),
        "invalid": status.count("invalid"),
        "wall_time": time.perf_counter() - start,
    }


def _run_on_dask(study, todo: Sequence[Case], out, book, bar, client):
    """Submit `todo` to `client`, record each case as it completes."""
    from distributed import as_completed

    futures = {
        client.submit(
            run_case, _payload(study, c, out), pure=False, key=f"case-{c.key}"
        ): c
        for c in todo
    }
    bar.running(_slots(client))
    for future in as_completed(futures):
        case = futures[future]
        try:
            result = future.result()
        except Exception as err:  # noqa: BLE001 - e.g. the worker died
            result = {
                "status": "failed",
                "error": " ".join(f"{type(err).__name__}: {err}".split()),
                "summary": None,
                "wall_time": None,
            }
        book.add(case, result)
        bar.finished()


def _slots(client) -> int:
    """Number of worker threads of the cluster (cases that run at once)."""
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # noqa: BLE001 - only for the progress display
        return 1


class _Progress:
    """A tqdm bar over cases, its postfix the cases running and left."""

    def __init__(self, total: int, done: int, show: bool):
        self.total, self.done, self.slots = total, done, 1
        self.bar = None
        if show:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, initial=done, unit="case", desc="study")
            self._show()

    def running(self, slots: int) -> None:
        """Set the number of cases that run at once."""
        self.slots = max(1, slots)
        self._show()

    def finished(self) -> None:
        """Count one more case as ended."""
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        self._show()

    def _show(self) -> None:
        if self.bar is not None:
            running = min(self.slots, self.total - self.done)
            left = self.total - self.done - running
            self.bar.set_postfix_str(f"running={running} left={left}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_study_file(
    path: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """:func:`run_study` of the study file `path` (see :func:`load_study`)."""
    study = load_study(path)
    return {
        "study": str(path),
        **run_study(
            study, out, workers=workers, scheduler=scheduler, progress=progress
        ),
    }
