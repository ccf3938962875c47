// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/tradeoff_benchmark.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"
#include "engine/geometry/camera_path.h"
#include "engine/geometry/predicates.h"
#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/order_file.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/bench/bench_util.h"
#include "jobs/bench/svg_chart.h"
#include "render/image_diff.h"
#include "render/json_reader.h"
#include "render/reference_renderer.h"
#include "render/scalar_source.h"
#include "render/splat_renderer.h"
#include "render/transfer_function.h"

namespace fs = std::filesystem;

namespace xmpvo {
namespace {

// Frame 0's azimuth: off the axes, so no view lies in a symmetry plane of a grid scene.
constexpr double kOrbitStartDeg = 12.5;

std::string Num(double x, const char* format = "%.6g") {
  char b[40];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

std::string ResolvePath(const std::string& base_dir, const std::string& path) {
  if (path.rfind("builtin:", 0) == 0) return path;
  fs::path p(path);
  if (p.is_absolute() || base_dir.empty()) return p.lexically_normal().string();
  return (fs::path(base_dir) / p).lexically_normal().string();
}

bool MeshFileExists(const std::string& path) {
  std::error_code ec;
  // TetGen meshes may be named by their common prefix, PLOT3D grids carry options.
  return fs::exists(path, ec) || fs::exists(path + ".node", ec) ||
         fs::exists(path.substr(0, path.find(',')), ec);
}

void ReadMethods(const nlohmann::json& v, const std::string& path, JsonErrors* errors,
                 std::vector<BenchMethod>* out) {
  if (!v.is_array() || v.empty()) {
    errors->Add(path, "expected a non-empty array of method names, e.g. [\"centroid\", \"xmpvo\"]");
    return;
  }
  out->clear();
  for (size_t i = 0; i < v.size(); ++i) {
    std::string name;
    if (!errors->String(v[i], JsonElement(path, i), &name)) continue;
    Result<BenchMethod> m = ParseBenchMethod(name);
    if (!m.ok()) {
      errors->Add(JsonElement(path, i), m.message());
      continue;
    }
    for (const BenchMethod& other : *out)
      if (other.label == m->label) errors->Add(JsonElement(path, i), "method listed twice");
    out->push_back(m.value());
  }
}

template <class T>
void ReadUint(JsonObject& obj, JsonErrors* errors, const std::string& key, int64_t lo, int64_t hi,
              T* out) {
  if (const nlohmann::json* v = obj.Get(key)) {
    int64_t x = 0;
    if (errors->Integer(*v, obj.Path(key), lo, hi, &x)) *out = static_cast<T>(x);
  }
}

void ReadStability(const nlohmann::json& v, const std::string& path, const std::string& job_dir,
                   JsonErrors* errors, StabilityOptions* out) {
  JsonObject obj(v, path, errors);
  if (const nlohmann::json* c = obj.Get("cases")) {
    if (!c->is_array()) {
      errors->Add(obj.Path("cases"), "expected an array of case names");
    } else {
      for (size_t i = 0; i < c->size(); ++i) {
        std::string name;
        if (!errors->String((*c)[i], JsonElement(obj.Path("cases"), i), &name)) continue;
        bool known = false;
        for (const StabilityCase& sc : StabilityCases()) known = known || sc.name == name;
        if (!known) {
          std::string list;
          for (const StabilityCase& sc : StabilityCases())
            list += (list.empty() ? "" : ", ") + sc.name;
          errors->Add(JsonElement(obj.Path("cases"), i),
                      "unknown case \"" + name + "\" (cases: " + list + ")");
          continue;
        }
        out->cases.push_back(name);
      }
    }
  }
  if (const nlohmann::json* m = obj.Get("methods")) {
    ReadMethods(*m, obj.Path("methods"), errors, &out->methods);
    for (size_t i = 0; i < out->methods.size(); ++i)
      if (out->methods[i].vtk)
        errors->Add(obj.Path("methods"), "\"vtk\" is for the trade-off bench, not stability");
  }
  ReadUint(obj, errors, "width", 1, 4096, &out->width);
  ReadUint(obj, errors, "height", 1, 4096, &out->height);
  ReadUint(obj, errors, "sphere_rays", 1, 10000000, &out->sphere_rays);
  ReadUint(obj, errors, "brute_limit", 0, 10000000, &out->brute_limit);
  if (const nlohmann::json* s = obj.Get("shared_meshes")) {
    std::string dir;
    if (errors->String(*s, obj.Path("shared_meshes"), &dir)) {
      out->shared_meshes = ResolvePath(job_dir, dir);
      std::error_code ec;
      if (!fs::is_directory(out->shared_meshes, ec))
        errors->Add(obj.Path("shared_meshes"), "folder " + out->shared_meshes +
                                                   " does not exist (taken from the job file's "
                                                   "folder)");
    }
  }
  obj.Finish();
}

}  // namespace

std::vector<TradeoffTransferFunction> DefaultTradeoffTransferFunctions() {
  auto preset = [](const char* json) { return ParseTransferFunction(json, "built-in").value(); };
  return {{"translucent", preset(R"({"colormap": "turbo", "opacity": "constant:0.3"})")},
          {"iso",
           preset(R"({"colormap": "turbo", "opacity": "peaks:0.2,0.45,0.7,0.95:0.08:0.9:0.1"})")},
          {"opaque", preset(R"({"colormap": "turbo", "opacity": "ramp:0.6,0.99"})")}};
}

const char* TruthName(TradeoffTruth truth) {
  return truth == TradeoffTruth::kXmpvo ? "xmpvo" : "reference";
}

std::string TruthDescription(TradeoffTruth truth) {
  if (truth == TradeoffTruth::kXmpvo)
    return "truth \"xmpvo\": the splat of the exact xmpvo-g20 order, within " +
           Num(kSplatTolerance, "%.2g") +
           " per channel of the reference ray caster (tested), far below 1/255";
  return "truth \"reference\": the Embree reference ray caster, its own adaptive integration "
         "(estimated error <= 1e-8 per fragment and channel)";
}

TradeoffTruth TruthFor(const TradeoffJob& job, uint32_t cells) {
  return cells > job.reference_limit ? TradeoffTruth::kXmpvo : job.truth;
}

Result<TradeoffJob> ParseTradeoffJob(const std::string& text, const std::string& job_file) {
  Result<nlohmann::json> parsed = ParseJsonText(text, job_file);
  if (!parsed.ok()) return parsed.status();
  TradeoffJob job;
  job.job_file = job_file;
  job.job_dir = fs::path(job_file).parent_path().string();
  JsonErrors errors(job_file);
  JsonObject root(parsed.value(), "", &errors);
  if (const nlohmann::json* d = root.Get("description"))
    errors.String(*d, "description", &job.description);
  if (const nlohmann::json* m = root.Get("meshes")) {
    if (!m->is_array() || m->empty()) {
      errors.Add("meshes",
                 "expected a non-empty array of meshes, e.g. [\"builtin:cheese,cells=100k\", "
                 "\"../../shared/meshes/spx.inp\"]");
    } else {
      for (size_t i = 0; i < m->size(); ++i) {
        std::string spec;
        if (!errors.String((*m)[i], JsonElement("meshes", i), &spec)) continue;
        const std::string resolved = ResolvePath(job.job_dir, spec);
        if (resolved.rfind("builtin:", 0) != 0 && !MeshFileExists(resolved))
          errors.Add(JsonElement("meshes", i), "mesh file " + resolved +
                                                   " does not exist (paths are taken from the job "
                                                   "file's folder)");
        job.meshes.push_back(spec);
        job.meshes_resolved.push_back(resolved);
      }
    }
  }
  if (const nlohmann::json* m = root.Get("methods"))
    ReadMethods(*m, "methods", &errors, &job.methods);
  ReadUint(root, &errors, "brute_limit", 0, 100000000, &job.brute_limit);
  if (const nlohmann::json* v = root.Get("views")) {
    JsonObject views(*v, "views", &errors);
    ReadUint(views, &errors, "count", 1, 10000, &job.views.count);
    ReadUint(views, &errors, "width", 1, 8192, &job.views.width);
    ReadUint(views, &errors, "height", 1, 8192, &job.views.height);
    if (const nlohmann::json* f = views.Get("fov"))
      errors.NumberIn(*f, views.Path("fov"), 0, 180, true, true, &job.views.fov_deg);
    if (const nlohmann::json* r = views.Get("radius"))
      errors.NumberIn(*r, views.Path("radius"), 0, 1e6, true, false, &job.views.radius);
    if (const nlohmann::json* e = views.Get("elevation"))
      errors.NumberIn(*e, views.Path("elevation"), -90, 90, true, true, &job.views.elevation_deg);
    views.Finish();
  }
  ReadUint(root, &errors, "repeats", 1, 100000, &job.repeats);
  ReadUint(root, &errors, "threads", 0, 4096, &job.threads);
  if (const nlohmann::json* r = root.Get("rmse")) errors.Bool(*r, "rmse", &job.rmse);
  if (const nlohmann::json* t = root.Get("truth")) {
    std::string name;
    if (errors.String(*t, "truth", &name)) {
      if (name == "reference")
        job.truth = TradeoffTruth::kReference;
      else if (name == "xmpvo")
        job.truth = TradeoffTruth::kXmpvo;
      else
        errors.Add("truth", "unknown truth \"" + name +
                                "\": \"reference\" (the reference ray caster) or \"xmpvo\" (the "
                                "splat of the exact order)");
    }
  }
  ReadUint(root, &errors, "reference_limit", 0, UINT32_MAX, &job.reference_limit);
  if (const nlohmann::json* t = root.Get("transfer_functions")) {
    if (!t->is_array() || t->empty()) {
      errors.Add("transfer_functions",
                 "expected a non-empty array of {\"name\": ..., \"transfer_function\": ...}");
    } else {
      job.transfer_functions.clear();
      for (size_t i = 0; i < t->size(); ++i) {
        const std::string path = JsonElement("transfer_functions", i);
        JsonObject item((*t)[i], path, &errors);
        TradeoffTransferFunction tf;
        if (const nlohmann::json* n = item.Get("name")) {
          if (errors.String(*n, item.Path("name"), &tf.name) &&
              (tf.name.empty() ||
               tf.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789_-") != std::string::npos))
            errors.Add(item.Path("name"),
                       "expected letters, digits, '_' or '-' (it names CSV columns and a file)");
        } else if (item.valid()) {
          errors.Add(item.Path("name"), "missing (names the CSV columns and the chart rows)");
        }
        if (const nlohmann::json* v = item.Get("transfer_function")) {
          const nlohmann::json object =
              v->is_string() ? nlohmann::json{{"colormap", v->get<std::string>()}} : *v;
          Result<TransferFunctionSpec> spec = ParseTransferFunction(
              object.dump(), job_file + ": " + item.Path("transfer_function"));
          if (spec.ok())
            tf.spec = spec.value();
          else
            errors.Add(item.Path("transfer_function"), spec.message());
        } else if (item.valid()) {
          errors.Add(item.Path("transfer_function"), "missing (an object or a colour-map name)");
        }
        item.Finish();
        for (const TradeoffTransferFunction& other : job.transfer_functions)
          if (!tf.name.empty() && other.name == tf.name)
            errors.Add(item.Path("name"), "\"" + tf.name + "\" is listed twice");
        job.transfer_functions.push_back(std::move(tf));
      }
    }
  }
  if (const nlohmann::json* v = root.Get("vtk_bench")) {
    std::string path;
    if (errors.String(*v, "vtk_bench", &path)) job.vtk_bench = ResolvePath(job.job_dir, path);
  }
  if (const nlohmann::json* o = root.Get("output")) {
    JsonObject out(*o, "output", &errors);
    if (const nlohmann::json* f = out.Get("folder")) {
      if (errors.String(*f, out.Path("folder"), &job.output_folder) && job.output_folder.empty())
        errors.Add(out.Path("folder"), "expected a folder name, got \"\"");
    }
    out.Finish();
  }
  if (const nlohmann::json* s = root.Get("stability")) {
    StabilityOptions options;
    options.progress = true;
    ReadStability(*s, "stability", job.job_dir, &errors, &options);
    job.stability = options;
  }
  root.Finish();
  if (errors.ok() && parsed->is_object() && job.meshes.empty() && !job.stability)
    errors.Add("", "nothing to run: give \"meshes\" (the trade-off chart), \"stability\" or both");
  if (!errors.ok()) return errors.status();
  if (job.output_folder.empty())
    job.output_folder = (fs::path("out") / fs::path(job_file).stem()).string();
  return job;
}

Result<TradeoffJob> LoadTradeoffJob(const std::string& job_file) {
  Result<std::string> text = ReadFileBytes(job_file);
  if (!text.ok()) return text.status();
  return ParseTradeoffJob(text.value(), job_file);
}

namespace {

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double one = 0;
  if (!(in >> one)) return "unknown";
  return Num(one, "%.1f");
}

std::string DefaultVtkBench() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "xmpvo_vtk_bench";
  return (self.parent_path() / "xmpvo_vtk_bench").string();
}

struct VtkView {
  std::vector<uint32_t> order;
  std::vector<double> samples;
};

// Runs `xmpvo_vtk_bench --orders REQUEST` for one mesh and reads its orders back.
Result<std::vector<VtkView>> RunVtkBench(const std::string& exe, const std::string& spec,
                                         const TetMesh& mesh, const std::vector<Camera>& cameras,
                                         uint32_t repeats) {
  char dir_template[] = "/tmp/xmpvo_vtk_XXXXXX";
  if (!mkdtemp(dir_template)) return Status::Error("vtk: cannot create a temporary folder");
  const std::string dir = dir_template;
  nlohmann::json request = {{"mesh", spec}, {"repeats", repeats}, {"out", dir}};
  request["views"] = nlohmann::json::array();
  for (const Camera& c : cameras)
    request["views"].push_back({{"eye", c.eye}, {"target", c.target}, {"up", c.up}});
  const std::string request_path = dir + "/request.json";
  auto cleanup = [&] {
    std::error_code ec;
    fs::remove_all(dir, ec);
  };
  if (Status w = WriteFileAtomic(request_path, request.dump()); !w.ok()) {
    cleanup();
    return w;
  }
  const std::string command = "'" + exe + "' --orders '" + request_path + "'";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) {
    cleanup();
    return Status::Error("vtk: cannot run " + exe);
  }
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  std::vector<VtkView> views(cameras.size());
  std::istringstream lines(out);
  std::string line;
  size_t seen = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.contains("view") || !j.contains("samples")) continue;
    const size_t v = j["view"].get<size_t>();
    if (v >= views.size()) continue;
    views[v].samples = j["samples"].get<std::vector<double>>();
    Result<std::vector<uint32_t>> order =
        ReadOrderFile(mesh, dir + "/vtk_order_" + std::to_string(v) + ".txt");
    if (!order.ok()) {
      cleanup();
      return order.status();
    }
    views[v].order = std::move(order.value());
    ++seen;
  }
  cleanup();
  if (status != 0 || seen != cameras.size())
    return Status::Error("vtk: " + exe + " failed (exit status " + std::to_string(status) + ", " +
                         std::to_string(seen) + " of " + std::to_string(cameras.size()) +
                         " views)");
  return views;
}

// The orbit of `views` around the bounding box of `mesh`.
std::vector<Camera> OrbitCameras(const TetMesh& mesh, const TradeoffViews& views) {
  Vec3 lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
  for (uint32_t v : mesh.tet_vertex)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], mesh.position(v)[k]);
      hi[k] = std::max(hi[k], mesh.position(v)[k]);
    }
  CameraPathSpec path;
  path.orbit.centre = Scale(Add(lo, hi), 0.5);
  path.orbit.radius = views.radius * Length(Sub(hi, lo));
  path.orbit.elevation_deg = views.elevation_deg;
  path.orbit.start_deg = kOrbitStartDeg;
  path.orbit.turns = 1;
  path.frames = views.count;
  return SampleCameraPath(path, views.fov_deg, views.width, views.height);
}

// What one view of one method measured, into `row`.
// `settings` and `references`: one per transfer function (empty: no images).
Status Measure(const TetMesh& mesh, const OrderAudit& audit, const Camera& camera,
               const std::vector<uint32_t>& order, const std::vector<RenderSettings>& settings,
               const std::vector<Image>& references, TradeoffRow* row) {
  Result<AuditResult> a = audit.Run(order, AuditRays::ForCamera(camera));
  if (!a.ok()) return Status::Error(mesh.source + ", " + row->method + ": audit: " + a.message());
  row->rays = a->rays;
  row->rays_hit = a->rays_hit;
  row->violating_rays = a->violating_rays;
  row->ambiguous_rays = a->ambiguous_rays;
  for (size_t t = 0; t < settings.size(); ++t) {
    RenderStats stats;
    Result<Image> splat = RenderSplat(mesh, order, settings[t], &stats);
    if (!splat.ok()) return Status::Error(mesh.source + ": splat render: " + splat.message());
    Result<ImageDiff> d = CompareImages(splat.value(), references[t], 1.0 / 255);
    if (!d.ok()) return Status::Error(mesh.source + ": image diff: " + d.message());
    if (t == 0) {
      row->rmse = d->rmse;
      row->max_abs_error = d->max_abs_error;
      row->render_ms = stats.render_ms;
    }
    row->tf_rmse.push_back(d->rmse);
    row->tf_share_above.push_back(
        stats.covered_pixels ? double(d->pixels_above) / double(stats.covered_pixels) : 0);
  }
  return Status::Ok();
}

void FillTimes(const std::vector<double>& samples, TradeoffRow* row) {
  row->samples = samples;
  row->sort_ms = Median(samples);
  row->sort_ms_min = *std::min_element(samples.begin(), samples.end());
  row->sort_ms_max = *std::max_element(samples.begin(), samples.end());
}

Status RunMesh(const TradeoffJob& job, size_t index, bool quiet, TradeoffResult* result,
               bool* input_error) {
  Timer timer;
  const std::string& spec = job.meshes[index];
  Result<TetMesh> loaded = LoadMesh(job.meshes_resolved[index]);
  Result<Topology> topo =
      loaded.ok() ? BuildTopology(loaded.value()) : Result<Topology>(loaded.status());
  if (!topo.ok()) {
    *input_error = true;
    return Status::Error(job.job_file + ": meshes[" + std::to_string(index) +
                         "]: " + topo.message());
  }
  const TetMesh& mesh = loaded.value();
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  if (!audit.ok()) return audit.status();
  const std::vector<Camera> cameras = OrbitCameras(mesh, job.views);
  for (const Camera& c : cameras) {
    for (double x : c.eye)  // a mesh near the edge of the exact domain, orbited from afar
      if (!InExactRange(x)) {
        *input_error = true;
        return Status::Error(spec + ": an orbit eye at " + FormatCoordinate(x) + " " +
                             ExactRangeProblem(x) + " (views.radius times the mesh's diagonal)");
      }
    CameraFrame frame;
    if (!MakeCameraFrame(c, frame))
      return Status::Error(spec + ": the orbit gives an unusable camera (check views.fov)");
  }
  const uint32_t nonhull = topo->num_boundary_facets() - topo->num_hull_facets;
  const TradeoffTruth truth = TruthFor(job, mesh.num_tets());
  if (job.rmse) {
    const std::string used = TruthDescription(truth);
    if (result->truth.find(used) == std::string::npos)
      result->truth += (result->truth.empty() ? "" : "; ") + used;
    if (truth != job.truth)
      result->notes.push_back(spec + ": " + std::to_string(mesh.num_tets()) +
                              " cells > reference_limit " + std::to_string(job.reference_limit) +
                              ", so its truth is \"xmpvo\"");
  }

  // Rendering inputs and the reference image of every view, once per mesh.
  std::optional<ReferenceRenderer> reference_renderer;
  std::optional<ScalarSource> scalar;
  std::vector<TransferFunction> transfers;
  std::vector<std::vector<Image>> references(cameras.size());  // [view][transfer function]
  auto settings_for = [&](const Camera& c) {
    std::vector<RenderSettings> all;
    for (const TransferFunction& tf : transfers) {
      RenderSettings s;
      s.camera = c;
      s.scalar = &*scalar;
      s.transfer = &tf;
      all.push_back(s);
    }
    return all;
  };
  if (job.rmse) {
    Result<ScalarSource> s = ResolveScalar(mesh, "");
    if (!s.ok()) return s.status();
    scalar = std::move(s.value());
    for (const TradeoffTransferFunction& t : job.transfer_functions) {
      Result<TransferFunction> tf =
          TransferFunction::Create(t.spec, scalar->lo, scalar->hi, BoundingDiagonal(mesh));
      if (!tf.ok())
        return Status::Error(spec + ": transfer function " + t.name + ": " + tf.message());
      transfers.push_back(std::move(tf.value()));
    }
    if (truth == TradeoffTruth::kReference) {
      Result<ReferenceRenderer> r = ReferenceRenderer::Create(mesh);
      if (!r.ok()) return r.status();
      reference_renderer = std::move(r.value());
    }
    std::unique_ptr<VisibilitySorter> exact;
    if (truth == TradeoffTruth::kXmpvo)
      exact = MakeSorter(mesh, topo.value(), ParseBenchMethod("xmpvo-g20").value().params);
    for (size_t v = 0; v < cameras.size(); ++v) {
      std::vector<uint32_t> exact_order;
      if (exact) {
        View view;
        view.eye = cameras[v].eye;
        view.camera = cameras[v];
        SortResult sorted = exact->Sort(view);
        // A cycle has no exact order to be the truth; the reference needs none.
        if (sorted.stats.cycles > 0)
          return Status::Error(spec + ": truth xmpvo: view " + std::to_string(v) + " has " +
                               std::to_string(sorted.stats.cycles) +
                               " cycles, so no exact order; use \"truth\": \"reference\" (or "
                               "raise reference_limit) for this mesh");
        exact_order = std::move(sorted.order);
      }
      for (const RenderSettings& settings : settings_for(cameras[v])) {
        Result<Image> image = exact ? RenderSplat(mesh, exact_order, settings, nullptr)
                                    : reference_renderer->Render(settings, nullptr);
        if (!image.ok())
          return Status::Error(spec + ": " + TruthName(truth) + " truth render: " + image.message());
        references[v].push_back(std::move(image.value()));
      }
    }
  }

  // The sorters, and per method the rows of this mesh (view by view).
  struct Timed {
    const BenchMethod* method;
    std::unique_ptr<VisibilitySorter> sorter;
    std::vector<TradeoffRow> rows;
  };
  std::vector<Timed> timed;
  auto make_row = [&](const BenchMethod& method, size_t v) {
    TradeoffRow row;
    row.mesh = spec;
    row.method = method.label;
    row.cells = mesh.num_tets();
    row.view = uint32_t(v);
    if (job.rmse) row.truth = TruthName(truth);
    for (int k = 0; k < 3; ++k) row.eye[k] = cameras[v].eye[k];
    return row;
  };
  for (const BenchMethod& method : job.methods) {
    Timed t{&method, nullptr, {}};
    if (method.vtk) {
      const std::string exe = job.vtk_bench.empty() ? DefaultVtkBench() : job.vtk_bench;
      std::error_code ec;
      if (!fs::exists(exe, ec)) {
        const std::string note = "vtk: skipped, " + exe +
                                 " not found (it is built only where VTK is installed: Debian's "
                                 "libvtk9-dev; or set vtk_bench)";
        if (std::find(result->notes.begin(), result->notes.end(), note) == result->notes.end())
          result->notes.push_back(note);
        continue;
      }
      // VTK's sort runs in its own process (xmpvo_vtk_bench), before the others.
      Result<std::vector<VtkView>> vtk =
          RunVtkBench(exe, job.meshes_resolved[index], mesh, cameras, job.repeats);
      if (!vtk.ok()) return vtk.status();
      for (size_t v = 0; v < cameras.size(); ++v) {
        TradeoffRow row = make_row(method, v);
        FillTimes(vtk.value()[v].samples, &row);
        if (Status st = Measure(mesh, audit.value(), cameras[v], vtk.value()[v].order,
                                settings_for(cameras[v]), references[v], &row);
            !st.ok())
          return st;
        t.rows.push_back(std::move(row));
      }
      timed.push_back(std::move(t));
      continue;
    }
    if (method.params.method == SortMethod::kBrute && nonhull > job.brute_limit) {
      result->notes.push_back("brute: skipped on " + spec + " (" + std::to_string(nonhull) +
                              " non-hull facets, brute_limit " + std::to_string(job.brute_limit) +
                              ")");
      continue;
    }
    t.sorter = MakeSorter(mesh, topo.value(), method.params);
    timed.push_back(std::move(t));
  }

  // Methods take turns within each view and repeat, so a change in the machine's load
  // (it is shared) hits them all alike instead of whichever method runs at the time.
  for (size_t v = 0; v < cameras.size(); ++v) {
    View view;
    view.eye = cameras[v].eye;
    view.camera = cameras[v];
    std::vector<SortResult> last(timed.size());
    std::vector<std::vector<double>> samples(timed.size());
    if (v == 0)  // warm-up: first touch of every sorter's buffers
      for (Timed& t : timed)
        if (t.sorter) (void)t.sorter->Sort(view);
    for (uint32_t r = 0; r < job.repeats; ++r)
      for (size_t m = 0; m < timed.size(); ++m) {
        if (!timed[m].sorter) continue;
        last[m] = timed[m].sorter->Sort(view);
        samples[m].push_back(last[m].stats.sort_ms);
      }
    for (size_t m = 0; m < timed.size(); ++m) {
      if (!timed[m].sorter) continue;
      TradeoffRow row = make_row(*timed[m].method, v);
      FillTimes(samples[m], &row);
      const SortStats& stats = last[m].stats;
      row.cycles = stats.cycles;
      row.undecided_pairs = stats.undecided_pairs;
      row.boundary_arcs = stats.boundary_arcs;
      row.skipped_cells = stats.skipped_cells;
      if (Status st = Measure(mesh, audit.value(), cameras[v], last[m].order,
                              settings_for(cameras[v]), references[v], &row);
          !st.ok())
        return st;
      timed[m].rows.push_back(std::move(row));
    }
  }
  for (Timed& t : timed)
    for (TradeoffRow& row : t.rows) result->rows.push_back(std::move(row));
  if (!quiet)
    std::fprintf(stderr, "bench: %s: %u cells, %zu views, %.1f s\n", spec.c_str(), mesh.num_tets(),
                 cameras.size(), timer.ms() / 1000);
  return Status::Ok();
}

std::string MeshTitle(const std::string& spec, uint32_t cells) {
  std::string title =
      spec.rfind("builtin:", 0) == 0 ? spec.substr(8) : fs::path(spec).filename().string();
  const std::string c = std::to_string(cells);
  title += " (";
  for (size_t i = 0; i < c.size(); ++i) {
    if (i > 0 && (c.size() - i) % 3 == 0) title += ',';
    title += c[i];
  }
  title += " cells)";
  return title;
}

}  // namespace

std::vector<TradeoffSummary> SummarizeTradeoff(const std::vector<TradeoffRow>& rows) {
  std::vector<TradeoffSummary> out;
  std::map<std::pair<std::string, std::string>, size_t> index;
  std::vector<std::vector<double>> samples;
  std::vector<double> share_sum, rmse_sum;
  std::vector<uint32_t> rmse_count;
  std::vector<std::vector<double>> render_ms;
  for (const TradeoffRow& r : rows) {
    auto [it, fresh] = index.try_emplace({r.mesh, r.method}, out.size());
    if (fresh) {
      TradeoffSummary s;
      s.mesh = r.mesh;
      s.method = r.method;
      s.cells = r.cells;
      s.truth = r.truth;
      out.push_back(s);
      samples.emplace_back();
      share_sum.push_back(0);
      rmse_sum.push_back(0);
      rmse_count.push_back(0);
      render_ms.emplace_back();
    }
    const size_t i = it->second;
    TradeoffSummary& s = out[i];
    ++s.views;
    samples[i].insert(samples[i].end(), r.samples.begin(), r.samples.end());
    share_sum[i] += r.violating_share();
    s.violating_rays += r.violating_rays;
    s.rays_hit += r.rays_hit;
    s.cycle_views += r.cycles > 0 ? 1 : 0;
    if (r.rmse >= 0) rmse_sum[i] += r.rmse, ++rmse_count[i];
    if (r.render_ms >= 0) render_ms[i].push_back(r.render_ms);
    if (s.tf_rmse.size() < r.tf_rmse.size()) s.tf_rmse.resize(r.tf_rmse.size(), 0);
    if (s.tf_share_above.size() < r.tf_share_above.size())
      s.tf_share_above.resize(r.tf_share_above.size(), 0);
    for (size_t t = 0; t < r.tf_rmse.size(); ++t) s.tf_rmse[t] += r.tf_rmse[t];
    for (size_t t = 0; t < r.tf_share_above.size(); ++t) s.tf_share_above[t] += r.tf_share_above[t];
  }
  for (size_t i = 0; i < out.size(); ++i) {
    TradeoffSummary& s = out[i];
    if (!samples[i].empty()) {
      s.sort_ms = Median(samples[i]);
      s.sort_ms_min = *std::min_element(samples[i].begin(), samples[i].end());
      s.sort_ms_max = *std::max_element(samples[i].begin(), samples[i].end());
    }
    s.violating_share = s.views ? share_sum[i] / s.views : 0;
    s.rmse = rmse_count[i] ? rmse_sum[i] / rmse_count[i] : -1;
    if (!render_ms[i].empty()) s.render_ms = Median(render_ms[i]);
    for (double& x : s.tf_rmse) x /= s.views;
    for (double& x : s.tf_share_above) x /= s.views;
  }
  for (TradeoffSummary& s : out) {
    auto it = index.find({s.mesh, "centroid"});
    if (it != index.end() && out[it->second].sort_ms > 0)
      s.ratio_to_centroid = s.sort_ms / out[it->second].sort_ms;
  }
  return out;
}

namespace {

// "rmse_NAME,share_above_NAME" per transfer function, after the fixed columns.
std::string TfColumns(const std::vector<std::string>& names, const char* rmse, const char* share) {
  std::string c;
  for (const std::string& n : names) c += std::string(",") + rmse + n + "," + share + n;
  return c;
}

std::string TfValues(const std::vector<double>& rmse, const std::vector<double>& share,
                     size_t count) {
  std::string c;
  for (size_t t = 0; t < count; ++t) {
    c += ',';
    if (t < rmse.size()) c += Num(rmse[t]);
    c += ',';
    if (t < share.size()) c += Num(share[t]);
  }
  return c;
}

}  // namespace

std::string TradeoffRowsCsv(const std::vector<TradeoffRow>& rows,
                            const std::vector<std::string>& tf_names) {
  std::ostringstream s;
  s << "mesh,cells,method,view,eye_x,eye_y,eye_z,sort_ms,sort_ms_min,sort_ms_max,rays,rays_hit,"
       "violating_rays,violating_share,ambiguous_rays,rmse,max_abs_error,cycles,undecided_pairs,"
       "boundary_arcs,skipped_cells,render_ms,truth"
    << TfColumns(tf_names, "rmse_", "share_above_") << "\n";
  for (const TradeoffRow& r : rows)
    s << "\"" << r.mesh << "\"," << r.cells << "," << r.method << "," << r.view << ","
      << Num(r.eye[0], "%.9g") << "," << Num(r.eye[1], "%.9g") << "," << Num(r.eye[2], "%.9g")
      << "," << Num(r.sort_ms) << "," << Num(r.sort_ms_min) << "," << Num(r.sort_ms_max) << ","
      << r.rays << "," << r.rays_hit << "," << r.violating_rays << "," << Num(r.violating_share())
      << "," << r.ambiguous_rays << "," << (r.rmse >= 0 ? Num(r.rmse) : "") << ","
      << (r.max_abs_error >= 0 ? Num(r.max_abs_error) : "") << "," << r.cycles << ","
      << r.undecided_pairs << "," << r.boundary_arcs << "," << r.skipped_cells << ","
      << (r.render_ms >= 0 ? Num(r.render_ms) : "") << "," << r.truth
      << TfValues(r.tf_rmse, r.tf_share_above, tf_names.size()) << "\n";
  return s.str();
}

std::string TradeoffSummaryCsv(const std::vector<TradeoffSummary>& summary,
                               const std::vector<std::string>& tf_names) {
  std::ostringstream s;
  s << "mesh,cells,method,views,sort_ms_median,sort_ms_min,sort_ms_max,ratio_to_centroid,"
       "violating_share_mean,violating_rays,rays_hit,rmse_mean,cycle_views,render_ms_median,"
       "frame_ms,truth"
    << TfColumns(tf_names, "rmse_mean_", "share_above_mean_") << "\n";
  for (const TradeoffSummary& r : summary)
    s << "\"" << r.mesh << "\"," << r.cells << "," << r.method << "," << r.views << ","
      << Num(r.sort_ms) << "," << Num(r.sort_ms_min) << "," << Num(r.sort_ms_max) << ","
      << (r.ratio_to_centroid > 0 ? Num(r.ratio_to_centroid, "%.4g") : "") << ","
      << Num(r.violating_share) << "," << r.violating_rays << "," << r.rays_hit << ","
      << (r.rmse >= 0 ? Num(r.rmse) : "") << "," << r.cycle_views << ","
      << (r.render_ms >= 0 ? Num(r.render_ms) : "") << ","
      << (r.render_ms >= 0 ? Num(r.sort_ms + r.render_ms) : "") << "," << r.truth
      << TfValues(r.tf_rmse, r.tf_share_above, tf_names.size()) << "\n";
  return s.str();
}

std::string TradeoffTable(const TradeoffResult& result) {
  std::ostringstream s;
  s << "| mesh | cells | method | sort_ms median (min-max) | x centroid | frame ms (sort + render) "
       "| violating rays | RMSE |";
  for (const std::string& n : result.tf_names) s << " > 1/255 " << n << " |";
  s << "\n|---|---:|---|---:|---:|---:|---:|---:|";
  for (size_t t = 0; t < result.tf_names.size(); ++t) s << "---:|";
  s << "\n";
  for (const TradeoffSummary& r : result.summary) {
    s << "| `" << r.mesh << "` | " << r.cells << " | " << r.method << " | "
      << Num(r.sort_ms, "%.3g") << " (" << Num(r.sort_ms_min, "%.3g") << "-"
      << Num(r.sort_ms_max, "%.3g") << ") | "
      << (r.ratio_to_centroid > 0 ? Num(r.ratio_to_centroid, "%.3g") : "-") << " | "
      << (r.render_ms >= 0 ? Num(r.sort_ms + r.render_ms, "%.3g") : "-") << " | "
      << Num(100 * r.violating_share, "%.3g") << "% | " << (r.rmse >= 0 ? Num(r.rmse, "%.3g") : "-")
      << " |";
    for (size_t t = 0; t < result.tf_names.size(); ++t)
      s << " " << (t < r.tf_share_above.size() ? Num(100 * r.tf_share_above[t], "%.3g") + "%" : "-")
        << " |";
    s << "\n";
  }
  return s.str();
}

std::string TradeoffReadmeTable(const TradeoffResult& result) {
  std::vector<std::string> meshes, methods;
  for (const TradeoffSummary& r : result.summary) {
    if (std::find(meshes.begin(), meshes.end(), r.mesh) == meshes.end()) meshes.push_back(r.mesh);
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end())
      methods.push_back(r.method);
  }
  auto find = [&](const std::string& mesh, const std::string& method) -> const TradeoffSummary* {
    for (const TradeoffSummary& r : result.summary)
      if (r.mesh == mesh && r.method == method) return &r;
    return nullptr;
  };
  std::string exact = "xmpvo-g20";
  if (std::find(methods.begin(), methods.end(), exact) == methods.end())
    for (const std::string& m : methods)
      if (m.rfind("xmpvo", 0) == 0) exact = m;
  const std::vector<std::string> compared = {"centroid", exact};
  auto pct = [](double x) { return Num(100 * x, x < 0.001 && x > 0 ? "%.2g" : "%.3g") + "%"; };
  std::ostringstream s;
  s << "| mesh | cells | sort ms: centroid / " << exact
    << " | frame ms (sort + render): centroid / " << exact << " | rays out of order: ";
  for (size_t i = 0; i < methods.size(); ++i) s << (i ? " / " : "") << methods[i];
  s << " |";
  for (const std::string& n : result.tf_names)
    s << " pixels > 1/255, " << n << ": centroid / " << exact << " |";
  s << "\n|---|---:|---:|---:|---|";
  for (size_t t = 0; t < result.tf_names.size(); ++t) s << "---|";
  s << "\n";
  for (const std::string& mesh : meshes) {
    const TradeoffSummary* any = find(mesh, methods.front());
    s << "| `"
      << (mesh.rfind("builtin:", 0) == 0 ? mesh.substr(8) : fs::path(mesh).filename().string())
      << "` | " << (any ? any->cells : 0) << " |";
    for (int col = 0; col < 2; ++col) {
      s << " ";
      for (size_t i = 0; i < compared.size(); ++i) {
        const TradeoffSummary* r = find(mesh, compared[i]);
        s << (i ? " / " : "")
          << (!r                  ? "-"
              : col == 0          ? Num(r->sort_ms, "%.3g")
              : r->render_ms >= 0 ? Num(r->sort_ms + r->render_ms, "%.3g")
                                  : "-");
      }
      s << " |";
    }
    s << " ";
    for (size_t i = 0; i < methods.size(); ++i) {
      const TradeoffSummary* r = find(mesh, methods[i]);
      s << (i ? " / " : "") << (r ? pct(r->violating_share) : "-");
    }
    s << " |";
    for (size_t t = 0; t < result.tf_names.size(); ++t) {
      s << " ";
      for (size_t i = 0; i < compared.size(); ++i) {
        const TradeoffSummary* r = find(mesh, compared[i]);
        s << (i ? " / " : "")
          << (r && t < r->tf_share_above.size() ? pct(r->tf_share_above[t]) : "-");
      }
      s << " |";
    }
    s << "\n";
  }
  return s.str();
}

namespace {

// One panel per mesh, one series per method; `point` fills the point of a summary row, or
// returns false to leave it out.
template <class PointOf>
std::string SummaryChart(const TradeoffResult& result, ChartSpec chart, PointOf point) {
  chart.subtitle = result.machine;
  if (!result.truth.empty()) chart.subtitle += ". Images against the " + result.truth;
  std::vector<std::string> methods, meshes;
  for (const TradeoffSummary& s : result.summary) {
    if (std::find(methods.begin(), methods.end(), s.method) == methods.end())
      methods.push_back(s.method);
    if (std::find(meshes.begin(), meshes.end(), s.mesh) == meshes.end()) meshes.push_back(s.mesh);
  }
  for (size_t i = 0; i < methods.size(); ++i) chart.series.push_back(SeriesStyle(i, methods[i]));
  for (const std::string& mesh : meshes) {
    ChartPanel panel;
    for (const TradeoffSummary& s : result.summary) {
      if (s.mesh != mesh) continue;
      panel.title = MeshTitle(mesh, s.cells);
      ChartPoint p;
      if (!point(s, &p)) continue;
      p.series = size_t(std::find(methods.begin(), methods.end(), s.method) - methods.begin());
      panel.points.push_back(p);
    }
    chart.panels.push_back(std::move(panel));
  }
  chart.columns = meshes.size() <= 4 ? 2 : 3;
  chart.footnote = "Markers: medians over views and repeats; bars: the sort's min to max. " +
                   chart.footnote +
                   " Regenerate: ./build/xmpvo bench configs/tradeoff.json --out docs";
  return RenderSvgChart(chart);
}

}  // namespace

std::string TradeoffAccuracyChart(const TradeoffResult& result, size_t tf) {
  ChartSpec chart;
  chart.title = "Time per frame against pixels visibly wrong, transfer function " +
                result.tf_names[tf];
  chart.x_label = "ms per frame: sort + render (log)";
  chart.y_label = "pixels off by > 1/255 (log)";
  chart.y_percent = true;
  chart.y_log = true;
  chart.footnote = "y: the share of the covered pixels with some channel more than 1/255 from "
                   "the truth, mean over views.";
  return SummaryChart(result, chart, [tf](const TradeoffSummary& s, ChartPoint* p) {
    if (s.render_ms < 0 || tf >= s.tf_share_above.size()) return false;
    p->x = s.sort_ms + s.render_ms;
    p->x_lo = s.sort_ms_min + s.render_ms, p->x_hi = s.sort_ms_max + s.render_ms;
    p->y = s.tf_share_above[tf];
    return true;
  });
}

std::string TradeoffChart(const TradeoffResult& result, bool rmse) {
  ChartSpec chart;
  chart.title = rmse ? "Sort time against image error (RMSE against the truth)"
                     : "Sort time against the share of pixel rays that see cells out of order";
  chart.x_label = "sort ms per frame (log)";
  chart.y_label = rmse ? "image RMSE (log)" : "rays out of order (log)";
  chart.y_percent = !rmse;
  chart.y_log = true;
  chart.footnote = rmse ? "y: RMSE over all pixels and RGBA channels against the truth, "
                          "transfer function " +
                              (result.tf_names.empty() ? std::string("-") : result.tf_names[0]) +
                              ", mean over views."
                        : "y: the share of the pixel rays meeting the mesh that see two cells "
                          "out of order (Embree audit), mean over views.";
  return SummaryChart(result, chart, [rmse](const TradeoffSummary& s, ChartPoint* p) {
    if (rmse && s.rmse < 0) return false;
    p->x = s.sort_ms, p->x_lo = s.sort_ms_min, p->x_hi = s.sort_ms_max;
    p->y = rmse ? s.rmse : s.violating_share;
    return true;
  });
}

Result<TradeoffResult> RunTradeoffBench(const TradeoffJob& job, bool quiet, bool* input_error) {
  Timer timer;
  bool bad_input = false;
  TradeoffResult result;
  const unsigned hw = std::thread::hardware_concurrency();
  const unsigned threads = job.threads ? job.threads : hw;
  result.machine = CpuName() + ", " + std::to_string(hw) + " hardware threads, " +
                   std::to_string(threads) + " used; load average " + LoadAverage() +
                   " at the start (a shared machine: timings are noisy); " +
                   std::to_string(job.views.count) + " orbit views at " +
                   std::to_string(job.views.width) + "x" + std::to_string(job.views.height) +
                   ", median of " + std::to_string(job.repeats) + " sorts each";
  tbb::task_arena arena(job.threads ? int(job.threads) : tbb::task_arena::automatic);
  Status status;
  arena.execute([&] {
    for (size_t i = 0; i < job.meshes.size() && status.ok(); ++i)
      status = RunMesh(job, i, quiet, &result, &bad_input);
  });
  if (input_error) *input_error = bad_input;
  if (!status.ok()) return status;
  result.summary = SummarizeTradeoff(result.rows);
  if (job.rmse)
    for (const TradeoffTransferFunction& tf : job.transfer_functions)
      result.tf_names.push_back(tf.name);
  if (!result.truth.empty()) result.notes.insert(result.notes.begin(), "images: " + result.truth);
  result.machine += "; load average " + LoadAverage() + " at the end";
  result.total_s = timer.ms() / 1000;
  return result;
}

Status WriteTradeoffOutputs(const TradeoffResult& result, const std::string& folder) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return Status::Error("output folder " + folder + ": " + ec.message());
  std::vector<std::pair<std::string, std::string>> files = {
      {"tradeoff_rows.csv", TradeoffRowsCsv(result.rows, result.tf_names)},
      {"tradeoff_summary.csv", TradeoffSummaryCsv(result.summary, result.tf_names)},
      {"tradeoff_time_vs_violations.svg", TradeoffChart(result, false)},
      {"tradeoff_time_vs_rmse.svg", TradeoffChart(result, true)},
      {"tradeoff_table.md", TradeoffReadmeTable(result)},
  };
  for (size_t t = 0; t < result.tf_names.size(); ++t)
    files.push_back(
        {"tradeoff_accuracy_" + result.tf_names[t] + ".svg", TradeoffAccuracyChart(result, t)});
  for (const auto& [name, bytes] : files)
    if (Status s = WriteFileAtomic((fs::path(folder) / name).string(), bytes); !s.ok()) return s;
  return Status::Ok();
}

}  // namespace xmpvo
