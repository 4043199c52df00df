r"""A stored run as a ParaView time series: one ``.vtp`` polyline file per state.

Each stored state becomes a VTK XML PolyData file (``.vtp``, written by VTK through
`pyvista <https://docs.pyvista.org>`_) holding every filament as one polyline of
points :math:`(\epsilon_h x, \epsilon_h y, s)` in units of the filament length
:math:`L`, as in :mod:`bundling_pde.io.html_view`. Point data:

- ``arclength``: :math:`s` in units of :math:`L`;
- ``curvature``: the small-slope curvature :math:`\kappa = \epsilon_h
  |\partial_s^2 \mathbf{r}|` in units of :math:`1/L` (positions :math:`\mathbf{r}`
  in units of :math:`h_0`), so that :math:`\int_0^1 \kappa^2 ds = \epsilon_h^2
  \bar E_b`;
- ``filament``: the filament's number, 1 to N;
- ``bundling_number``: its Bu (negative: reversed).

The field data ``time`` holds the state's time in units of :math:`T_b`. A ``.pvd``
collection lists the files with their times, so ParaView opens the run as one time
series. The ``.pvd`` is a small XML index (a list of file names and times) that
neither meshio nor pyvista writes; it is written with :mod:`xml.etree`. (meshio
writes ``.vtu`` unstructured grids but not ``.vtp`` PolyData.)

Command line::

    bundling-pde play run.h5 --vtk             # run_play/vtk/run.pvd and run_*.vtp
    bundling-pde play run.h5 --vtk paraview/

.. autosummary::
   :nosignatures:

   filament_polydata
   write_vtk
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..model.operators import clamped_free_operators
from ..model.scene import Scene
from .safe_write import atomic_write, check_target
from .trajectory import as_trajectory


def _pyvista():
    try:
        import pyvista
    except ImportError:  # pragma: no cover - pyvista is a dependency of [vtk]
        raise ValueError(
            "the VTK export needs pyvista: pip install 'bundling_pde[vtk]'"
        ) from None
    return pyvista


def filament_polydata(scene: Scene, positions: np.ndarray, time: float = 0.0):
    """Every filament of one state as a polyline of a :class:`pyvista.PolyData`.

    Args:
        scene (:class:`~bundling_pde.model.scene.Scene`): the scene (bases, Bu, eps_h)
        positions (:class:`numpy.ndarray`): shape (N, 2, n) in units of h0
        time (float): stored as the field data ``time``

    Returns:
        :class:`pyvista.PolyData`: N n points (filament by filament, base first),
        N lines, point data ``arclength``, ``curvature``, ``filament``,
        ``bundling_number``
    """
    pv = _pyvista()
    positions = np.asarray(positions, dtype=float)
    nf, _, n = positions.shape
    if nf != scene.num_filaments:
        raise ValueError(
            f"positions hold {nf} filaments, the scene has {scene.num_filaments}"
        )
    eps_h = scene.eps_h
    s = (np.arange(n) + 0.5) / n
    curv = clamped_free_operators(n).second_derivative(positions, scene.bases)
    points = np.empty((nf, n, 3))
    points[..., 0] = eps_h * positions[:, 0]
    points[..., 1] = eps_h * positions[:, 1]
    points[..., 2] = s
    lines = np.hstack(
        [np.r_[n, np.arange(k * n, (k + 1) * n)] for k in range(nf)]
    ).astype(np.int64)
    poly = pv.PolyData(points.reshape(-1, 3), lines=lines)
    poly.point_data["arclength"] = np.tile(s, nf)
    poly.point_data["curvature"] = (eps_h * np.hypot(curv[:, 0], curv[:, 1])).ravel()
    poly.point_data["filament"] = np.repeat(np.arange(1, nf + 1, dtype=np.int32), n)
    poly.point_data["bundling_number"] = np.repeat(scene.bundling_number, n)
    poly.field_data["time"] = np.array([float(time)])
    return poly


def write_pvd(
    path: str | Path, files: list[Path], times, *, overwrite: bool = True, inputs=()
) -> Path:
    """Write the ParaView collection `path` listing `files` at `times` (by the
    rule of :func:`~bundling_pde.io.safe_write.atomic_write`)."""
    path = Path(path)
    root = ET.Element(
        "VTKFile", type="Collection", version="0.1", byte_order="LittleEndian"
    )
    collection = ET.SubElement(root, "Collection")
    for file, t in zip(files, times, strict=True):
        ET.SubElement(
            collection,
            "DataSet",
            timestep=repr(float(t)),
            group="",
            part="0",
            file=Path(file).relative_to(path.parent).as_posix(),
        )
    ET.indent(root)
    with atomic_write(path, overwrite=overwrite, inputs=inputs) as temp:
        ET.ElementTree(root).write(temp, encoding="utf-8", xml_declaration=True)
    return path


def vtk_file_names(
    folder: str | Path, name: str, num_states: int | None = None
) -> list[str]:
    """The files :func:`write_vtk` writes into `folder` for `num_states` states:
    ``NAME.pvd`` and ``NAME_0000.vtp``, ...; without `num_states`, the ``.vtp``
    files of that name already in `folder`."""
    if num_states is None:
        found = sorted(p.name for p in Path(folder).glob(f"{name}_*.vtp"))
        return [f"{name}.pvd", *found]
    digits = max(4, len(str(num_states - 1)))
    return [f"{name}.pvd", *(f"{name}_{k:0{digits}d}.vtp" for k in range(num_states))]


def write_vtk(
    run,
    out_dir: str | Path,
    *,
    name: str | None = None,
    overwrite: bool = True,
    inputs=(),
) -> Path:
    """Write a run as ParaView time series: ``NAME_0000.vtp``, ... and ``NAME.pvd``.

    Every stored state is written (no decimation).

    Args:
        run: a run file written by ``bundling-pde run`` or ``solve_scene``, a
            :class:`~bundling_pde.io.storage.StoredRun`, or a tuple ``(scene, times,
            positions)`` with positions of shape (times, N, 2, n) in units of h0
        out_dir: folder for the files (created)
        name (str): stem of the file names (default: the run file's stem, or
            ``run``)
        overwrite (bool): replace files that exist (else FileExistsError, checked
            for every file before the first is written)
        inputs: files never to replace (the run file read is one already)

    Returns:
        :class:`~pathlib.Path`: the ``.pvd`` collection
    """
    traj = as_trajectory(run)
    if name is None:
        name = Path(traj.source).stem if traj.source else "run"
    out_dir = Path(out_dir)
    sources = [traj.source] if traj.source else []
    rule = {"overwrite": overwrite, "inputs": [*inputs, *sources]}
    names = vtk_file_names(out_dir, name, len(traj.times))
    for file in names:
        check_target(out_dir / file, what="ParaView file", **rule)
    out_dir.mkdir(parents=True, exist_ok=True)
    scene, eps_h = traj.scene, traj.scene.eps_h
    poly = filament_polydata(scene, traj.positions[0], traj.times[0])
    op = clamped_free_operators(traj.positions.shape[-1])
    files = []
    for k, (t, pos) in enumerate(zip(traj.times, traj.positions, strict=True)):
        if k:  # the same polylines: new points, curvature and time
            poly.points[:, :2] = eps_h * pos.transpose(0, 2, 1).reshape(-1, 2)
            curv = op.second_derivative(pos, scene.bases)
            poly.point_data["curvature"] = (
                eps_h * np.hypot(*curv.transpose(1, 0, 2)).ravel()
            )
            poly.field_data["time"] = np.array([float(t)])
        file = out_dir / names[k + 1]
        with atomic_write(file, **rule) as temp:
            poly.save(temp)
        files.append(file)
    return write_pvd(out_dir / names[0], files, traj.times, **rule)
