# SPDX-License-Identifier: Apache-2.0
"""xmpvo: exact visibility ordering (XMPVO) and volume rendering of tetrahedral meshes.

    import xmpvo
    mesh = xmpvo.Mesh.load("spx.vtk")            # or Mesh.from_meshio(m), Mesh.from_pyvista(grid)
    camera = mesh.frame(view="iso", size=(640, 360))
    order = mesh.sort(camera=camera)              # uint32 cell indices, back to front
    report = mesh.audit(order, camera=camera)     # {"violating_rays": 0, ...}
    rgba = mesh.render(camera)                    # (H, W, 4) float32, premultiplied

Orders name input cells: positions in the cells given (or among a file's tetrahedra).
Errors are raised as xmpvo.Error (a ValueError) with the messages of the xmpvo CLI.
"""
import json
import os
import warnings

import numpy as np

from ._xmpvo import Camera, Error, __version__, run_job, write_exr, write_png
from . import _xmpvo

__all__ = ["Mesh", "Camera", "Error", "run_job", "write_exr", "write_png", "VTK_CELL_TYPES",
           "__version__"]

# meshio cell block names -> VTK cell type numbers (vtkCellType.h).
VTK_CELL_TYPES = {
    "vertex": 1, "line": 3, "triangle": 5, "polygon": 7, "pixel": 8, "quad": 9,
    "tetra": 10, "voxel": 11, "hexahedron": 12, "wedge": 13, "pyramid": 14,
    "line3": 21, "triangle6": 22, "quad8": 23, "tetra10": 24, "hexahedron20": 25,
    "wedge15": 26, "pyramid13": 27, "quad9": 28, "hexahedron27": 29, "quad6": 30,
    "wedge12": 31, "wedge18": 32, "hexahedron24": 33, "triangle7": 34, "line4": 35,
    "polyhedron": 42,
}


def _point_data(point_data, num_points, source, kind="point"):
    """1-D numeric arrays, one value per point (or cell); others are skipped with a warning."""
    fields = {}
    for name, values in (point_data or {}).items():
        values = np.asarray(values)
        if values.ndim == 2 and values.shape[1] == 1:
            values = values[:, 0]
        if values.ndim != 1 or values.shape[0] != num_points or values.dtype.kind not in "biuf":
            warnings.warn(f"{source}: {kind} field '{name}' skipped: xmpvo renders scalars "
                          f"(one number per {kind}), this one has shape {values.shape}")
            continue
        fields[str(name)] = values.astype(np.float32)
    return fields


class Mesh:
    """A tetrahedral mesh ready to sort, audit and render (thread-safe; the topology, the
    sorters and the ray-casting scenes are built on first need and kept)."""

    def __init__(self, native):
        self._m = native

    # --- construction ---
    @classmethod
    def load(cls, path, reorder=True):
        """A mesh file (.vtk, .vtu, .msh, .inp, .node/.ele) or 'builtin:SCENE[,key=value]'."""
        return cls(_xmpvo._Mesh.load(os.fspath(path), reorder))

    @classmethod
    def from_arrays(cls, points, tets=None, *, connectivity=None, offsets=None, celltypes=None,
                    cells=None, point_data=None, source="arrays", cell_data=None):
        """From NumPy arrays: points (N, 3) float64 and either tets (M, 4), or VTK-style
        connectivity + offsets (M + 1) + celltypes, or legacy padded cells
        ([n, i0, ..., n, ...], as PyVista's grid.cells) + celltypes. point_data and
        cell_data map names to one value per point or per cell given."""
        points = np.ascontiguousarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise Error(f"{source}: points must be an (N, 3) array, got shape {points.shape}")
        given = [x is not None for x in (tets, connectivity, cells)]
        if sum(given) != 1:
            raise Error(f"{source}: give exactly one of tets, connectivity (with offsets and "
                        "celltypes) or cells (padded, with celltypes)")
        if tets is not None:
            tets = np.asarray(tets, dtype=np.int64)
            if tets.ndim != 2 or tets.shape[1] != 4:
                raise Error(f"{source}: tets must be an (M, 4) array, got shape {tets.shape}")
            connectivity = tets.reshape(-1)
            offsets = np.arange(0, 4 * tets.shape[0] + 1, 4, dtype=np.int64)
            celltypes = np.full(tets.shape[0], 10, dtype=np.uint8)
        elif cells is not None:
            if celltypes is None:
                raise Error(f"{source}: padded cells need celltypes")
            connectivity, offsets = _unpad(np.asarray(cells, dtype=np.int64), len(celltypes),
                                           source)
        elif offsets is None or celltypes is None:
            raise Error(f"{source}: connectivity needs offsets and celltypes")
        celltypes = np.asarray(celltypes)
        if celltypes.size and (celltypes.min() < 0 or celltypes.max() > 255):
            raise Error(f"{source}: celltypes must be VTK cell type numbers (0 to 255)")
        return cls(_xmpvo._Mesh.from_vtk_arrays(
            points, np.asarray(connectivity, dtype=np.int64), np.asarray(offsets, dtype=np.int64),
            celltypes.astype(np.uint8), _point_data(point_data, len(points), source), source,
            _point_data(cell_data, len(celltypes), source, "cell")))

    @classmethod
    def from_meshio(cls, m, source="meshio"):
        """From a meshio.Mesh: its cell blocks in order, its 1-D point_data as fields."""
        conn, offs, types = [], [np.zeros(1, dtype=np.int64)], []
        end = 0
        for block in m.cells:
            name = block.type
            if name not in VTK_CELL_TYPES:
                raise Error(f"{source}: meshio cell type '{name}' has no VTK type xmpvo knows")
            data = np.asarray(block.data, dtype=np.int64)
            if data.ndim != 2:
                raise Error(f"{source}: meshio cell block '{name}' is not a 2-D array")
            n, k = data.shape
            conn.append(data.reshape(-1))
            offs.append(end + k * np.arange(1, n + 1, dtype=np.int64))
            end += n * k
            types.append(np.full(n, VTK_CELL_TYPES[name], dtype=np.uint8))
        cat = lambda xs, t: np.concatenate(xs) if xs else np.zeros(0, dtype=t)
        return cls.from_arrays(np.asarray(m.points, dtype=np.float64)[:, :3] if len(m.points)
                               else np.zeros((0, 3)),
                               connectivity=cat(conn, np.int64), offsets=cat(offs, np.int64),
                               celltypes=cat(types, np.uint8), point_data=m.point_data,
                               source=source)

    @classmethod
    def from_pyvista(cls, grid, source="pyvista"):
        """From a PyVista UnstructuredGrid (duck-typed: points, cells, celltypes, point_data)."""
        for attr in ("points", "cells", "celltypes"):
            if not hasattr(grid, attr):
                raise Error(f"{source}: expected an unstructured grid with '{attr}'")
        point_data = getattr(grid, "point_data", None)
        cell_data = getattr(grid, "cell_data", None)
        return cls.from_arrays(grid.points, cells=grid.cells, celltypes=grid.celltypes,
                               point_data=dict(point_data) if point_data is not None else None,
                               cell_data=dict(cell_data) if cell_data is not None else None,
                               source=source)

    # --- what it holds ---
    num_cells = property(lambda self: self._m.num_cells, doc="tetrahedra (degenerate ones excluded)")
    num_points = property(lambda self: self._m.num_points)
    tet_cells = property(lambda self: self._m.tet_cells,
                         doc="per order entry (tet index) the cell given or read it was cut from")
    fields = property(lambda self: self._m.fields, doc="names of the per-point fields")
    cell_fields = property(lambda self: self._m.cell_fields,
                           doc="names of the per-cell fields (cell data)")
    bounds = property(lambda self: self._m.bounds, doc="((xmin, ymin, zmin), (xmax, ymax, zmax))")
    source = property(lambda self: self._m.source)
    notes = property(lambda self: self._m.notes)

    def __repr__(self):
        return f"xmpvo.Mesh({self.source!r}, {self.num_cells} cells, {self.num_points} points)"

    # --- views ---
    def frame(self, view="iso", zoom=1.0, azimuth=0.0, elevation=0.0, fov=45.0, size=(640, 360)):
        """A camera that frames the whole mesh, like ParaView's reset camera: view is one
        of +x, -x, +y, -y, +z, -z, iso (the direction the camera looks)."""
        return self._m.frame(view, zoom, azimuth, elevation, fov, tuple(size))

    def sort(self, eye=None, method="xmpvo", camera=None, grid=20, return_stats=False):
        """The visibility order (back to front) as uint32 input cell indices. With only
        `eye` it is exact for every ray from it; with a camera, for the rays in its
        frustum (cells outside are left out); with neither, for mesh.frame()."""
        order, stats = self._m._sort(eye, camera, method, grid)
        return (order, stats) if return_stats else order

    def audit(self, order, camera=None, eye=None, rays=100000):
        """Ray-casting check of an order (Embree, independent of the sorters): one ray per
        pixel of `camera`, or `rays` directions around `eye`. Returns a dict."""
        return self._m.audit(np.asarray(order), camera, eye, rays)

    def render(self, camera=None, tf=None, field=None, background=(0, 0, 0, 0), method="xmpvo",
               grid=20, reference=False, cell_data=None):
        """One frame as an (H, W, 4) float32 array, premultiplied RGBA, row 0 at the top.
        tf: None (the built-in ramp), a dict as in a job's transfer_function, or a path to
        such a JSON file. camera: an xmpvo.Camera, a dict, or None for mesh.frame().
        cell_data: None, 'constant' or 'average': how a cell field is rendered (as the
        CLI's --cell-data)."""
        if tf is None:
            tf_json = ""
        elif isinstance(tf, (str, os.PathLike)):
            try:
                with open(tf, encoding="utf-8") as f:
                    tf_json = f.read()
            except OSError as e:
                raise Error(f"tf {os.fspath(tf)}: cannot read ({e.strerror})") from None
        else:
            tf_json = json.dumps(tf)
        return self._m._render(camera, tf_json, field or "", tuple(float(x) for x in background),
                               method, grid, reference, cell_data or "")


def _unpad(cells, num_cells, source):
    """Legacy VTK cells [n, i0, ..., n, ...] -> connectivity and offsets."""
    counts, starts = np.empty(num_cells, dtype=np.int64), np.empty(num_cells, dtype=np.int64)
    pos = 0
    # Uniform cells (all tets, the common case) without a Python loop.
    if num_cells and cells.size == num_cells * (cells[0] + 1) and \
            np.all(cells[::cells[0] + 1] == cells[0]):
        k = int(cells[0])
        conn = cells.reshape(num_cells, k + 1)[:, 1:].reshape(-1)
        return conn, np.arange(0, k * num_cells + 1, k, dtype=np.int64)
    for c in range(num_cells):
        if pos >= cells.size:
            raise Error(f"{source}: padded cells end before cell {c} of {num_cells}")
        counts[c], starts[c] = cells[pos], pos + 1
        pos += 1 + int(cells[pos])
    if pos != cells.size:
        raise Error(f"{source}: padded cells hold {cells.size} numbers, {pos} expected")
    conn = np.concatenate([cells[s:s + n] for s, n in zip(starts, counts)]) if num_cells \
        else np.zeros(0, dtype=np.int64)
    return conn, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
