// SPDX-License-Identifier: Apache-2.0
// The Python module xmpvo._xmpvo: the facade (xmpvo/xmpvo.h) over NumPy arrays. Orders are
// input cell indices (positions in the cells given, or among a file's tetrahedra), as in
// order files. The GIL is released while sorting, auditing, rendering and running jobs;
// every failed Result becomes xmpvo.Error carrying the same message as the CLI.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <optional>

#include "render/image_io.h"
#include "xmpvo/xmpvo.h"

namespace py = pybind11;

namespace xmpvo {
namespace {

PyObject* g_error = nullptr;

[[noreturn]] void Raise(const std::string& message) {
  PyErr_SetString(g_error, message.c_str());
  throw py::error_already_set();
}

template <class T>
T Take(Result<T> r) {
  if (!r.ok()) Raise(r.message());
  return std::move(r).value();
}
void Check(const Status& s) {
  if (!s.ok()) Raise(s.message());
}

// Runs `f` with the GIL released (other Python threads go on meanwhile).
template <class F>
auto WithoutGil(F f) {
  py::gil_scoped_release release;
  return f();
}

using Volumes = std::shared_ptr<Volume>;

Vec3 ToVec3(const py::handle& h, const char* what) {
  std::vector<double> v;
  try {
    v = py::cast<std::vector<double>>(h);
  } catch (const py::cast_error&) {
    Raise(std::string(what) + ": expected three numbers (x, y, z)");
  }
  if (v.size() != 3) Raise(std::string(what) + ": expected three numbers (x, y, z)");
  return {v[0], v[1], v[2]};
}

// A Camera, or a dict {"eye", "target", "up", "fov", "size"} as `xmpvo render --json` prints.
Camera ToCamera(const py::handle& h) {
  if (py::isinstance<Camera>(h)) return py::cast<Camera>(h);
  if (!py::isinstance<py::dict>(h))
    Raise("camera: expected an xmpvo.Camera or a dict with eye, target, up, fov, size");
  py::dict d = py::reinterpret_borrow<py::dict>(h);
  Camera c;
  for (auto item : d) {
    const std::string key = py::cast<std::string>(item.first);
    if (key == "eye")
      c.eye = ToVec3(item.second, "camera eye");
    else if (key == "target")
      c.target = ToVec3(item.second, "camera target");
    else if (key == "up")
      c.up = ToVec3(item.second, "camera up");
    else if (key == "fov")
      c.fov_deg = py::cast<double>(item.second);
    else if (key == "size") {
      auto s = py::cast<std::vector<uint32_t>>(item.second);
      if (s.size() != 2) Raise("camera size: expected (width, height)");
      c.width = s[0], c.height = s[1];
    } else {
      Raise("camera: unknown key '" + key + "' (expected eye, target, up, fov, size)");
    }
  }
  return c;
}

void CheckCamera(const Camera& c) {
  CameraFrame f;
  if (!MakeCameraFrame(c, f))
    Raise(
        "camera: unusable (target equals eye, up parallel to the view direction, fov outside "
        "(0, 180) or an empty image)");
}

SortParams ToSortParams(const std::string& method, const py::object& grid) {
  SortParams p;
  p.method = Take(ParseSortMethod(method));
  if (py::isinstance<py::str>(grid)) {
    if (py::cast<std::string>(grid) != "adaptive") Raise("grid: expected a number or 'adaptive'");
    p.adaptive = true;
  } else {
    const int64_t g = py::cast<int64_t>(grid);
    if (g < 1 || g > 4096) Raise("grid: expected 1 to 4096 boxes per side, or 'adaptive'");
    p.grid = uint32_t(g);
  }
  return p;
}

using IndexArray = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
using PointArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// points (N, 3), VTK-style cells; `fields` maps names to one value per point.
Volumes FromArrays(const PointArray& points, const IndexArray& connectivity,
                   const IndexArray& offsets,
                   const py::array_t<uint8_t, py::array::c_style | py::array::forcecast>& types,
                   const py::dict& fields, const std::string& source,
                   const py::dict& cell_fields) {
  if (points.ndim() != 2 || points.shape(1) != 3)
    Raise(source + ": points must be an (N, 3) array of float64");
  CellArrays a;
  a.source = source;
  a.points = {points.data(), size_t(points.size())};
  a.connectivity = {connectivity.data(), size_t(connectivity.size())};
  a.offsets = {offsets.data(), size_t(offsets.size())};
  a.types = {types.data(), size_t(types.size())};
  for (auto item : fields) {
    ScalarField f;
    f.name = py::cast<std::string>(item.first);
    auto values =
        py::cast<py::array_t<float, py::array::c_style | py::array::forcecast>>(item.second);
    if (values.ndim() != 1)
      Raise(source + ": point field '" + f.name + "' must be one value per point (1-D)");
    f.values.assign(values.data(), values.data() + values.size());
    a.point_fields.push_back(std::move(f));
  }
  for (auto item : cell_fields) {
    ScalarField f;
    f.name = py::cast<std::string>(item.first);
    auto values =
        py::cast<py::array_t<float, py::array::c_style | py::array::forcecast>>(item.second);
    if (values.ndim() != 1)
      Raise(source + ": cell field '" + f.name + "' must be one value per cell (1-D)");
    f.values.assign(values.data(), values.data() + values.size());
    a.cell_fields.push_back(std::move(f));
  }
  Result<Volume> v = WithoutGil([&] { return Volume::FromArrays(a); });
  return std::make_shared<Volume>(Take(std::move(v)));
}

py::array_t<uint32_t> ToArray(const std::vector<uint32_t>& v) {
  py::array_t<uint32_t> out(v.size());
  if (!v.empty()) std::memcpy(out.mutable_data(), v.data(), v.size() * sizeof(uint32_t));
  return out;
}

py::dict SortStatsDict(const SortStats& s) {
  py::dict d;
  d["mpvo_arcs"] = s.mpvo_arcs;
  d["boundary_arcs"] = s.boundary_arcs;
  d["facet_pairs_tested"] = s.facet_pairs_tested;
  d["exact_fallbacks"] = s.exact_fallbacks;
  d["cycles"] = s.cycles;
  d["cycle_cells"] = s.cycle_cells;
  d["skipped_cells"] = s.skipped_cells;
  d["sort_ms"] = s.sort_ms;
  return d;
}

py::array_t<float> ImageArray(const Image& img) {
  py::array_t<float> out({size_t(img.height), size_t(img.width), size_t(4)});
  std::memcpy(out.mutable_data(), img.rgba.data(), img.rgba.size() * sizeof(float));
  return out;
}

Image ArrayImage(const py::array_t<float, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 3 || a.shape(2) != 4) Raise("image: expected an (H, W, 4) float array");
  Image img(uint32_t(a.shape(1)), uint32_t(a.shape(0)));
  std::memcpy(img.rgba.data(), a.data(), img.rgba.size() * sizeof(float));
  return img;
}

// The Python class Camera.
void BindCamera(py::module_& m) {
  py::class_<Camera>(m, "Camera", "A pinhole camera: eye, target, up, vertical fov, image size")
      .def(py::init([](const py::handle& eye, const py::handle& target, const py::handle& up,
                       double fov, std::pair<uint32_t, uint32_t> size) {
             Camera c;
             c.eye = ToVec3(eye, "eye");
             c.target = ToVec3(target, "target");
             c.up = ToVec3(up, "up");
             c.fov_deg = fov;
             c.width = size.first, c.height = size.second;
             CheckCamera(c);
             return c;
           }),
           py::arg("eye"), py::arg("target"), py::arg("up") = std::vector<double>{0, 0, 1},
           py::arg("fov") = 45.0, py::arg("size") = std::make_pair(640u, 360u))
      .def_readwrite("eye", &Camera::eye)
      .def_readwrite("target", &Camera::target)
      .def_readwrite("up", &Camera::up)
      .def_readwrite("fov", &Camera::fov_deg)
      .def_property(
          "size", [](const Camera& c) { return std::make_pair(c.width, c.height); },
          [](Camera& c, std::pair<uint32_t, uint32_t> s) {
            c.width = s.first, c.height = s.second;
          })
      .def("to_dict",
           [](const Camera& c) {
             py::dict d;
             d["eye"] = c.eye, d["target"] = c.target, d["up"] = c.up, d["fov"] = c.fov_deg;
             d["size"] = std::make_pair(c.width, c.height);
             return d;
           })
      .def("__repr__", [](const Camera& c) {
        return "Camera(eye=" + py::repr(py::cast(c.eye)).cast<std::string>() +
               ", target=" + py::repr(py::cast(c.target)).cast<std::string>() +
               ", up=" + py::repr(py::cast(c.up)).cast<std::string>() +
               ", fov=" + std::to_string(c.fov_deg) + ", size=(" + std::to_string(c.width) + ", " +
               std::to_string(c.height) + "))";
      });
}

// The native mesh _Mesh (python/xmpvo/__init__.py wraps it as xmpvo.Mesh).
void BindMesh(py::module_& m) {
  py::class_<Volume, std::shared_ptr<Volume>>(m, "_Mesh")
      .def_static(
          "load",
          [](const std::string& spec, bool reorder) {
            LoadOptions o;
            o.reorder = reorder;
            Result<Volume> v = WithoutGil([&] { return Volume::Load(spec, o); });
            return std::make_shared<Volume>(Take(std::move(v)));
          },
          py::arg("spec"), py::arg("reorder") = true)
      .def_static("from_vtk_arrays", &FromArrays, py::arg("points"), py::arg("connectivity"),
                  py::arg("offsets"), py::arg("celltypes"), py::arg("point_data") = py::dict(),
                  py::arg("source") = "arrays", py::arg("cell_data") = py::dict())
      .def_property_readonly("num_cells", [](const Volume& v) { return v.mesh().num_tets(); })
      .def_property_readonly("num_points", [](const Volume& v) { return v.mesh().num_vertices(); })
      .def_property_readonly(
          "tet_cells",
          [](const Volume& v) {
            // Entry i: the cell given (or read) that order entry i was cut from; 2^32 - 1
            // for a flat piece left out. Identity for a mesh of tetrahedra.
            const TetMesh& mesh = v.mesh();
            std::vector<uint32_t> cells(mesh.input_cells, kNoCell);
            for (uint32_t t = 0; t < mesh.num_tets(); ++t)
              if (mesh.tet_input[t] < mesh.input_cells) cells[mesh.tet_input[t]] = mesh.cell_of(t);
            return ToArray(cells);
          })

      .def_property_readonly("source", [](const Volume& v) { return v.mesh().source; })
      .def_property_readonly("degenerate_cells",
                             [](const Volume& v) { return v.mesh().degenerate_cells.size(); })
      .def_property_readonly("notes", [](const Volume& v) { return v.mesh().notes; })
      .def_property_readonly("fields",
                             [](const Volume& v) {
                               std::vector<std::string> names;
                               for (const ScalarField& f : v.mesh().fields) names.push_back(f.name);
                               return names;
                             })
      .def_property_readonly("cell_fields",
                             [](const Volume& v) {
                               std::vector<std::string> names;
                               for (const ScalarField& f : v.mesh().cell_fields)
                                 names.push_back(f.name);
                               return names;
                             })
      .def_property_readonly("bounds",
                             [](const Volume& v) {
                               const BoundingBox b = VertexBounds(v.mesh());
                               return std::make_pair(b.lo, b.hi);
                             })
      .def(
          "frame",
          [](const Volume& v, const std::string& view, double zoom, double azimuth,
             double elevation, double fov, std::pair<uint32_t, uint32_t> size) {
            CameraFraming f;
            f.view = Take(ParseViewPreset(view));
            f.zoom = zoom, f.azimuth = azimuth, f.elevation = elevation, f.fov_deg = fov;
            f.width = size.first, f.height = size.second;
            return Take(v.Frame(f));
          },
          py::arg("view") = "iso", py::arg("zoom") = 1.0, py::arg("azimuth") = 0.0,
          py::arg("elevation") = 0.0, py::arg("fov") = 45.0,
          py::arg("size") = std::make_pair(640u, 360u))
      .def(
          "_sort",
          [](const Volume& v, const py::object& eye, const py::object& camera,
             const std::string& method, const py::object& grid) {
            View view;
            if (!camera.is_none()) {
              view.camera = ToCamera(camera);
              CheckCamera(*view.camera);
              view.eye = view.camera->eye;
              if (!eye.is_none() && ToVec3(eye, "eye") != view.eye)
                Raise("sort: eye differs from camera.eye; give one of them");
            } else if (!eye.is_none()) {
              view.eye = ToVec3(eye, "eye");
            } else {
              view.camera = Take(v.Frame(CameraFraming{}));
              view.eye = view.camera->eye;
            }
            const SortParams params = ToSortParams(method, grid);
            Result<SortResult> r = WithoutGil([&] { return v.Sort(view, params); });
            SortResult sorted = Take(std::move(r));
            return py::make_tuple(ToArray(v.InputCells(sorted.order)), SortStatsDict(sorted.stats));
          },
          py::arg("eye") = py::none(), py::arg("camera") = py::none(), py::arg("method") = "xmpvo",
          py::arg("grid") = 20)
      .def(
          "audit",
          [](const Volume& v, const py::array_t<int64_t, py::array::forcecast>& order,
             const py::object& camera, const py::object& eye, uint64_t rays) {
            std::vector<uint32_t> cells;
            for (int64_t i = 0; i < order.size(); ++i) {
              const int64_t c = order.data()[i];
              if (c < 0 || c > int64_t(UINT32_MAX))
                Raise("order[" + std::to_string(i) + "] = " + std::to_string(c) +
                      ": not a cell index");
              cells.push_back(uint32_t(c));
            }
            const std::vector<uint32_t> tets = Take(v.TetsOfInputCells(cells));
            AuditRays r;
            if (!camera.is_none()) {
              r = AuditRays::ForCamera(ToCamera(camera));
            } else if (!eye.is_none()) {
              r = AuditRays::Sphere(ToVec3(eye, "eye"), rays);
            } else {
              Raise("audit: give a camera (one ray per pixel) or an eye (rays over the sphere)");
            }
            Result<AuditResult> res = WithoutGil([&] { return v.Audit(tets, r); });
            const AuditResult a = Take(std::move(res));
            py::dict d;
            d["rays"] = a.rays;
            d["rays_hit"] = a.rays_hit;
            d["violating_rays"] = a.violating_rays;
            d["violating_pairs"] = a.violating_pairs;
            d["ambiguous_rays"] = a.ambiguous_rays;
            d["missing_cells"] = a.missing_cells;
            d["walked_rays"] = a.walked_rays;
            d["audit_ms"] = a.audit_ms;
            return d;
          },
          py::arg("order"), py::arg("camera") = py::none(), py::arg("eye") = py::none(),
          py::arg("rays") = 100000)
      .def(
          "_render",
          [](const Volume& v, const py::object& camera, const std::string& tf_json,
             const std::string& field, std::array<float, 4> background, const std::string& method,
             const py::object& grid, bool reference, const std::string& cell_data) {
            const Camera cam = camera.is_none() ? Take(v.Frame(CameraFraming{})) : ToCamera(camera);
            CheckCamera(cam);
            RenderOptions o;
            o.field = field;
            if (!cell_data.empty()) {
              o.cell_data = ParseCellDataMode(cell_data);
              if (!o.cell_data)
                Raise("cell_data '" + cell_data + "': expected 'constant' or 'average'");
            }
            if (!tf_json.empty()) o.transfer = Take(ParseTransferFunction(tf_json, "tf"));
            o.background = background;
            o.sort = ToSortParams(method, grid);
            o.reference = reference;
            Result<Image> img = WithoutGil([&] { return v.Render(cam, o); });
            return ImageArray(Take(std::move(img)));
          },
          py::arg("camera") = py::none(), py::arg("tf_json") = "", py::arg("field") = "",
          py::arg("background") = std::array<float, 4>{0, 0, 0, 0}, py::arg("method") = "xmpvo",
          py::arg("grid") = 20, py::arg("reference") = false, py::arg("cell_data") = "");
}

// The module functions: run_job, write_exr, write_png.
void BindFunctions(py::module_& m) {
  m.def(
      "run_job",
      [](const std::string& path, const std::string& out, uint32_t threads, bool resume,
         bool quiet) {
        JobOptions o;
        o.out_folder = out, o.threads = threads, o.resume = resume, o.quiet = quiet;
        Result<JobOutcome> r = WithoutGil([&] { return RunJob(path, o); });
        const JobOutcome j = Take(std::move(r));
        py::dict d;
        d["exit_status"] = j.exit_status;
        d["manifest"] = j.manifest_path;
        d["frames_ok"] = j.frames_ok;
        d["frames_failed"] = j.frames_failed;
        d["frames_resumed"] = j.frames_resumed;
        return d;
      },
      py::arg("path"), py::arg("out") = "", py::arg("threads") = 0, py::arg("resume") = false,
      py::arg("quiet") = true,
      "Runs a flythrough job file; returns exit_status (as `xmpvo run`), manifest and frame "
      "counts.");
  m.def(
      "write_exr",
      [](const std::string& path,
         const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, bool half) {
        const Image img = ArrayImage(rgba);
        Check(WithoutGil([&] {
          return WriteExr(path, img, half ? ExrPixelType::kHalf : ExrPixelType::kFloat, {});
        }));
      },
      py::arg("path"), py::arg("image"), py::arg("half") = true,
      "Writes an (H, W, 4) premultiplied RGBA image as an EXR (temporary name and rename).");
  m.def(
      "write_png",
      [](const std::string& path,
         const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba) {
        Check(WritePng(path, ArrayImage(rgba)));
      },
      py::arg("path"), py::arg("image"), "Writes an 8-bit sRGB preview (un-premultiplied, clamped to [0, 1]).");
}

}  // namespace
}  // namespace xmpvo

PYBIND11_MODULE(_xmpvo, m) {
  using namespace xmpvo;
  m.doc() = "xmpvo: exact visibility ordering and volume rendering of tetrahedral meshes";
  m.attr("__version__") = LibraryVersion();
  static py::exception<std::runtime_error> error(m, "Error", PyExc_ValueError);
  g_error = error.ptr();

  BindCamera(m);
  BindMesh(m);
  BindFunctions(m);
}
