# SPDX-License-Identifier: Apache-2.0
"""The Python module against the same truths as the C++ tests: exact orders pass the
Embree audit, a centroid order from inside a cheese does not, splats match the
independent reference ray caster, arrays from meshio and PyVista give the file's mesh."""
import json
import os
import threading

import numpy as np
import pytest

import xmpvo

SOURCE = os.environ.get("XMPVO_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SPX = os.path.join(SOURCE, "..", "shared", "meshes", "spx.vtk")
CHEESE = "builtin:cheese,cells=2000"
SPLAT_TOLERANCE = 2e-6  # kSplatTolerance, render/splat_renderer.h


def two_tets():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=float)
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    return points, tets


def test_version_and_no_cli_needed():
    assert xmpvo.__version__.count(".") == 2
    assert os.path.exists(os.path.join(os.path.dirname(xmpvo.__file__), "libxmpvo_image_io.so"))


def test_exact_sort_passes_the_audit_and_centroid_inside_fails():
    mesh = xmpvo.Mesh.load(CHEESE)
    camera = mesh.frame(view="+y", size=(64, 48))
    order, stats = mesh.sort(camera=camera, return_stats=True)
    assert order.dtype == np.uint32
    assert len(order) + stats["skipped_cells"] == mesh.num_cells
    report = mesh.audit(order, camera=camera)
    assert report["rays"] == 64 * 48 and report["rays_hit"] > 0
    assert report["violating_rays"] == 0
    # Inside the cheese nearly every ray crosses many cells: a centroid order is caught.
    lo, hi = np.array(mesh.bounds[0]), np.array(mesh.bounds[1])
    eye = tuple(lo + 0.37 * (hi - lo))
    bad = mesh.sort(eye, method="centroid")
    assert sorted(bad.tolist()) == list(range(mesh.num_cells))
    assert mesh.audit(bad, eye=eye, rays=5000)["violating_rays"] > 0
    assert mesh.audit(mesh.sort(eye), eye=eye, rays=5000)["violating_rays"] == 0


def test_render_matches_the_reference_ray_caster():
    mesh = xmpvo.Mesh.load(CHEESE)
    camera = mesh.frame(size=(48, 32), zoom=1.3)
    tf = {"points": [[0, 0.1, 0.3, 0.9, 0.05], [1, 1.0, 0.3, 0.1, 0.4]]}
    splat = mesh.render(camera, tf=tf, background=(0, 0, 0, 1))
    ref = mesh.render(camera, tf=tf, background=(0, 0, 0, 1), reference=True)
    assert splat.shape == (32, 48, 4) and splat.dtype == np.float32
    assert np.all(splat[..., 3] == pytest.approx(1.0, abs=1e-6))  # opaque background
    assert np.abs(splat - ref).max() <= SPLAT_TOLERANCE
    assert splat[..., :3].max() > 0.05  # something was drawn


def test_arrays_tets_and_input_indices():
    points, tets = two_tets()
    field = np.array([0, 1, 2, 3, 4], dtype=float)
    mesh = xmpvo.Mesh.from_arrays(points, tets, point_data={"f": field})
    assert (mesh.num_cells, mesh.num_points, mesh.fields) == (2, 5, ["f"])
    # From beyond vertex 4 the second tet is in front: it comes last.
    assert mesh.sort((5, 5, 5)).tolist() == [0, 1]
    assert mesh.sort((-5, -5, -5)).tolist() == [1, 0]


def test_meshio_and_pyvista_give_the_files_mesh():
    meshio = pytest.importorskip("meshio")
    m = meshio.read(SPX)
    from_file = xmpvo.Mesh.load(SPX, reorder=False)
    from_meshio = xmpvo.Mesh.from_meshio(m)
    assert from_meshio.num_cells == from_file.num_cells
    eye = (30.0, 20.0, 10.0)
    # Same cells in the same order: the same input indices, the same exact order.
    order = from_meshio.sort(eye)
    assert from_meshio.audit(order, eye=eye, rays=3000)["violating_rays"] == 0
    assert from_file.audit(order, eye=eye, rays=3000)["violating_rays"] == 0

    class Grid:  # what PyVista's UnstructuredGrid offers, without PyVista
        points = m.points
        tets = m.cells_dict["tetra"]
        cells = np.hstack([np.full((len(tets), 1), 4), tets]).reshape(-1)
        celltypes = np.full(len(tets), 10, dtype=np.uint8)
        point_data = {"density": np.arange(len(m.points), dtype=float)}

    grid = xmpvo.Mesh.from_pyvista(Grid())
    assert grid.num_cells == from_file.num_cells and grid.fields == ["density"]
    assert grid.sort(eye).tolist() == order.tolist()


def test_mixed_cells_skip_lower_dimensional_and_split_hexahedra():
    points, tets = two_tets()
    # A triangle (5) between the tets: skipped, and the input indices count it.
    conn = np.concatenate([tets[0], [0, 1, 2], tets[1]])
    mesh = xmpvo.Mesh.from_arrays(points, connectivity=conn, offsets=[0, 4, 7, 11],
                                  celltypes=[10, 5, 10])
    assert mesh.num_cells == 2
    assert sorted(mesh.sort((5, 5, 5)).tolist()) == [0, 2]
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                     [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.float64)
    hexa = xmpvo.Mesh.from_arrays(cube, cells=np.concatenate([[8], np.arange(8)]), celltypes=[12])
    assert hexa.num_cells in (5, 6)  # the tets the hexahedron was split into
    assert sorted(hexa.sort((3, 2, 5)).tolist()) == list(range(hexa.num_cells))
    assert hexa.tet_cells.tolist() == [0] * hexa.num_cells
    with pytest.raises(xmpvo.Error, match=r"polyhedr"):
        xmpvo.Mesh.from_arrays(points, connectivity=conn, offsets=[0, 4, 7, 11],
                               celltypes=[10, 42, 10])


def test_cell_data_constant_and_averaged():
    points, tets = two_tets()
    # A triangle between the tets: its cell value is given and not used.
    conn = np.concatenate([tets[0], [0, 1, 2], tets[1]])
    mesh = xmpvo.Mesh.from_arrays(points, connectivity=conn, offsets=[0, 4, 7, 11],
                                  celltypes=[10, 5, 10],
                                  cell_data={"stress": np.array([1.0, 99.0, 3.0])})
    assert (mesh.fields, mesh.cell_fields) == ([], ["stress"])
    camera = xmpvo.Camera(eye=(3, -2, 2.5), target=(0.4, 0.4, 0.4), up=(0, 0, 1), fov=50,
                          size=(24, 16))
    tf = {"points": [[0, 0.1, 0.3, 0.9, 0.3], [1, 1.0, 0.3, 0.1, 0.6]]}
    for mode in (None, "constant", "average"):
        splat = mesh.render(camera, tf=tf, field="stress", cell_data=mode)
        ref = mesh.render(camera, tf=tf, field="stress", cell_data=mode, reference=True)
        assert np.abs(splat - ref).max() <= 1e-5, mode
        assert splat[..., 3].max() > 0.1
    constant = mesh.render(camera, tf=tf, cell_data="constant")
    average = mesh.render(camera, tf=tf, cell_data="average")
    assert np.abs(constant - average).max() > 1e-3  # the two are different fields
    with pytest.raises(xmpvo.Error, match=r"expected 'constant' or 'average'"):
        mesh.render(camera, tf=tf, cell_data="mean")
    with pytest.warns(UserWarning, match=r"cell field 'stress' skipped"):
        wrong = xmpvo.Mesh.from_arrays(points, connectivity=conn, offsets=[0, 4, 7, 11],
                                       celltypes=[10, 5, 10], cell_data={"stress": np.ones(5)})
    assert wrong.cell_fields == []


def test_errors_carry_the_cli_messages():
    with pytest.raises(xmpvo.Error, match="/nonexistent/mesh.vtk"):
        xmpvo.Mesh.load("/nonexistent/mesh.vtk")
    points, tets = two_tets()
    with pytest.raises(xmpvo.Error, match=r"point index 9 out of range \(5 points\)"):
        xmpvo.Mesh.from_arrays(points, np.array([[0, 1, 2, 9]]))
    mesh = xmpvo.Mesh.from_arrays(points, tets)
    with pytest.raises(xmpvo.Error, match="unknown view 'sideways'"):
        mesh.frame(view="sideways")
    with pytest.raises(xmpvo.Error, match="xmpvo"):  # the message lists the methods
        mesh.sort((5, 5, 5), method="bogus")
    with pytest.raises(xmpvo.Error, match="listed twice"):
        mesh.audit([0, 0], eye=(5, 5, 5))
    with pytest.raises(xmpvo.Error, match=r"points\[1\]"):
        mesh.render(tf={"points": [[0, 0, 0, 0, 0], [1, 2, 0, 0, 0]]})
    with pytest.raises(xmpvo.Error, match="unusable"):
        xmpvo.Camera(eye=(0, 0, 5), target=(0, 0, 0))  # up parallel to the view


def test_concurrent_sorts_agree():
    mesh = xmpvo.Mesh.load(CHEESE)
    eye = (60.0, 50.0, 40.0)
    expected = mesh.sort(eye)
    results = [None] * 4

    def work(i):
        results[i] = mesh.sort(eye)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert r.tolist() == expected.tolist()


def test_run_job_writes_frames(tmp_path):
    job = {
        "mesh": CHEESE,
        "camera": {"orbit": {"elevation": 30, "turns": 1, "radius": 120}, "frames": 2},
        "render": {"size": [32, 24]},
        "audit": {"every": 1},
        "output": {"folder": str(tmp_path / "out")},
    }
    path = tmp_path / "job.json"
    path.write_text(json.dumps(job))
    outcome = xmpvo.run_job(str(path))
    assert outcome["exit_status"] == 0, outcome
    assert (outcome["frames_ok"], outcome["frames_failed"]) == (2, 0)
    assert os.path.exists(outcome["manifest"])
    assert sorted(os.listdir(tmp_path / "out")) == ["frame_0000.exr", "frame_0001.exr",
                                                     "manifest.json"]
    bad = tmp_path / "bad.json"
    bad.write_text('{"mesh": "builtin:cheese", "camera": {"frames": 0}}')
    with pytest.raises(xmpvo.Error, match="bad.json"):
        xmpvo.run_job(str(bad))


def test_write_exr(tmp_path):
    img = np.zeros((4, 6, 4), dtype=np.float32)
    img[..., 3] = 1
    xmpvo.write_exr(str(tmp_path / "a.exr"), img)
    assert (tmp_path / "a.exr").stat().st_size > 0
    with pytest.raises(xmpvo.Error):
        xmpvo.write_exr(str(tmp_path / "no" / "a.exr"), img)
