"""ParaView time series of a run: the .vtp files, read back by VTK, are the HDF5 run."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv  # a test dependency (pip install .[test])

from bundling_pde.cli import main
from bundling_pde.io.storage import load_run
from bundling_pde.io.vtk_export import filament_polydata, write_vtk
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene


@pytest.fixture(scope="module")
def three_run(tmp_path_factory):
    """Three unequal filaments, the third reversed, from straight (6 states)."""
    path = tmp_path_factory.mktemp("three") / "three.h5"
    scene = Scene([[0, -0.5], [0, 0.5], [0.9, 0.1]], [10.0, 10.0, -5.0])
    solve_scene(scene, 0.1, grid_points=32, interval=0.02, storage_path=path)
    stored = load_run(path)
    stored.storage.close()
    return path, stored


def read_pvd(pvd: Path) -> list[tuple[float, Path]]:
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [
        (float(d.get("timestep")), pvd.parent / d.get("file"))
        for d in root.iter("DataSet")
    ]


def test_vtp_files_are_the_run(three_run, tmp_path):
    """Coordinates, point data and times of every file equal the stored run."""
    path, stored = three_run
    pvd = write_vtk(path, tmp_path / "vtk")
    assert pvd == tmp_path / "vtk" / "three.pvd"
    entries = read_pvd(pvd)
    assert len(entries) == len(stored.times) == 6  # one file per stored time
    np.testing.assert_array_equal([t for t, _ in entries], stored.times)
    assert sorted(p.name for p in (tmp_path / "vtk").glob("*.vtp")) == [
        f"three_{k:04d}.vtp" for k in range(6)
    ]
    scene = stored.scene
    eps_h, nf, n = scene.eps_h, 3, 32
    s = cell_centres(n)
    energy = stored.bending_energy
    for k, (t, file) in enumerate(entries):
        head = file.read_text(encoding="latin-1")[:400]
        assert 'type="PolyData"' in head  # VTK XML PolyData
        mesh = pv.read(file)  # VTK's own reader
        assert isinstance(mesh, pv.PolyData)
        assert mesh.n_points == nf * n and mesh.n_lines == nf
        assert mesh.field_data["time"][0] == t
        pts = mesh.points.reshape(nf, n, 3)
        np.testing.assert_allclose(pts[..., 0], eps_h * stored.positions[k, :, 0], rtol=1e-6, atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(pts[..., 1], eps_h * stored.positions[k, :, 1], rtol=1e-6, atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(pts[..., 2], np.broadcast_to(s, (nf, n)), rtol=1e-6)  # fmt: skip
        # each polyline runs along one filament, base first
        cells = mesh.lines.reshape(nf, n + 1)
        np.testing.assert_array_equal(cells[:, 0], n)
        np.testing.assert_array_equal(cells[:, 1:], np.arange(nf * n).reshape(nf, n))
        data = mesh.point_data
        np.testing.assert_allclose(data["arclength"], np.tile(s, nf))
        np.testing.assert_array_equal(data["filament"], np.repeat([1, 2, 3], n))
        np.testing.assert_array_equal(data["bundling_number"], np.repeat([10, 10, -5], n))  # fmt: skip
        # the curvature is that of the model: its square integrates to eps_h^2 E_b
        kappa = np.asarray(data["curvature"]).reshape(nf, n)
        np.testing.assert_allclose((kappa**2).mean(axis=1), eps_h**2 * energy[k], rtol=1e-10, atol=1e-14)  # fmt: skip
    assert np.all(pv.read(entries[0][1]).point_data["curvature"] < 1e-9)  # straight
    # ParaView's collection format, as pyvista reads it
    reader = pv.PVDReader(str(pvd))
    np.testing.assert_allclose(reader.time_values, stored.times)


def test_tuple_input_and_errors(three_run, tmp_path):
    """(scene, times, positions) writes the same files; mismatches are refused."""
    path, stored = three_run
    pvd = write_vtk((stored.scene, stored.times, stored.positions), tmp_path)
    assert pvd.name == "run.pvd" and len(read_pvd(pvd)) == 6
    mesh = pv.read(read_pvd(pvd)[-1][1])
    np.testing.assert_allclose(
        mesh.points[:32, 0], stored.scene.eps_h * stored.positions[-1, 0, 0]
    )
    with pytest.raises(ValueError, match="positions hold 2 filaments"):
        filament_polydata(stored.scene, stored.positions[0, :2])
    with pytest.raises(ValueError, match="does not exist"):
        write_vtk(tmp_path / "missing.h5", tmp_path)


def test_cli_play_vtk(capsys, three_run, tmp_path):
    """`play --vtk` writes the series into the play folder, or the folder given."""
    path, _ = three_run
    code = main(["play", str(path), "--vtk", "--out", str(tmp_path / "p")])
    out = capsys.readouterr()
    assert code == 0, out.err
    data = json.loads(out.out)
    assert Path(data["files"]["vtk"]) == tmp_path / "p" / "vtk" / "three.pvd"
    assert data["vtk_files"] == 6 and "html" not in data["files"]
    code = main(["play", str(path), "--vtk", str(tmp_path / "pv"), "--html"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert len(read_pvd(tmp_path / "pv" / "three.pvd")) == 6
    assert Path(data["files"]["html"]).is_file()
