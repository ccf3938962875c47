// SPDX-License-Identifier: Apache-2.0
// `xmpvo render`: sort the cells for a camera, composite them with the splat renderer (or
// ray cast the reference), write an EXR with the frame's metadata, optionally a PNG
// preview, an audit of the order and the difference against the reference.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/flythrough/audit_json.h"
#include "jobs/cli/commands.h"
#include "jobs/cli/image_diff_json.h"
#include "jobs/cli/view_args.h"
#include "render/background.h"
#include "render/colormap.h"
#include "render/image_diff.h"
#include "render/image_io.h"
#include "render/reference_renderer.h"
#include "render/scalar_source.h"
#include "render/splat_renderer.h"
#include "render/transfer_function.h"

namespace xmpvo {

namespace {

// About one step of an 8-bit display: differences below it cannot be seen in a preview.
constexpr double kDefaultThreshold = 1.0 / 255;

bool ParseNumber(std::string_view s, double* out) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*out);
}

// "R,G,B,A" (or "R,G,B", opaque): the numbers, then MakeBackground's checks, as for a job.
Result<std::array<float, 4>> ParseBackground(const std::string& value) {
  std::vector<double> numbers;
  std::string_view rest = value;
  for (;;) {
    const size_t comma = rest.find(',');
    double x = 0;
    if (numbers.size() >= 4 || !ParseNumber(rest.substr(0, comma), &x))
      return Status::Error("--background " + value +
                           ": expected R,G,B,A (or R,G,B, opaque): premultiplied, each from 0 "
                           "to 1, e.g. 0,0,0,1");
    numbers.push_back(x);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  Result<std::array<float, 4>> rgba = MakeBackground(numbers);
  if (!rgba.ok()) return Status::Error("--background " + value + ": " + rgba.message());
  return rgba;
}

nlohmann::ordered_json CameraJson(const Camera& c) {
  return {{"eye", c.eye},
          {"target", c.target},
          {"up", c.up},
          {"fov", c.fov_deg},
          {"size", {c.width, c.height}}};
}

std::string Ms(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", ms);
  return buf;
}

// The render's arguments, checked before the mesh is read.
struct RenderRequest {
  ViewArgs view;
  bool reference = false;  // --reference: ray cast, no order
  bool compare = false;    // --compare-reference
  SortParams params;
  std::array<float, 4> background{0, 0, 0, 0};
  double threshold = kDefaultThreshold;
  TransferFunctionSpec tf_spec;
  std::string out_path;
  ExrPixelType pixel_type = ExrPixelType::kHalf;
  std::optional<CellDataMode> cell_data;  // --cell-data
  double min_transmittance = RenderSettings::kDefaultMinTransmittance;
};

Result<RenderRequest> ParseRenderRequest(const Args& args) {
  RenderRequest q;
  if (!args.Has("out")) return Status::Error("--out FILE.exr is required (where the frame goes)");
  if (args.Has("eye") && !args.Has("target"))
    return Status::Error(
        "--eye needs --target X,Y,Z: a render needs a camera (or give neither to frame the mesh)");
  Result<ViewArgs> view_args = ParseViewArgs(args);
  if (!view_args.ok()) return view_args.status();
  q.view = std::move(view_args).value();
  q.reference = args.Has("reference");
  if (q.reference && args.Has("method"))
    return Status::Error(
        "--method and --reference exclude each other: the reference ray caster needs no order");
  if (q.reference && args.Has("audit"))
    return Status::Error("--audit checks an order; --reference renders without one");
  if (q.reference && args.Has("compare-reference"))
    return Status::Error(
        "--compare-reference compares a sorted render with the reference; drop one");
  q.compare = args.Has("compare-reference");
  if (!q.compare && (args.Has("diff-out") || args.Has("threshold")))
    return Status::Error(std::string("--") + (args.Has("diff-out") ? "diff-out" : "threshold") +
                         " needs --compare-reference");
  if (!q.reference) {
    Result<SortParams> sort_params = ParseSortArgs(args);
    if (!sort_params.ok()) return sort_params.status();
    q.params = sort_params.value();
  }
  if (args.Has("background")) {
    Result<std::array<float, 4>> bg = ParseBackground(args.Get("background"));
    if (!bg.ok()) return bg.status();
    q.background = bg.value();
  }
  if (args.Has("threshold") &&
      (!ParseNumber(args.Get("threshold"), &q.threshold) || q.threshold < 0))
    return Status::Error(
        "--threshold " + args.Get("threshold") +
        ": expected a number >= 0 (an absolute difference per channel, e.g. 0.004)");
  if (args.Has("min-transmittance")) {
    if (q.reference)
      return Status::Error(
          "--min-transmittance stops the splat compositor early; --reference has none");
    if (!ParseNumber(args.Get("min-transmittance"), &q.min_transmittance) ||
        !(q.min_transmittance >= 0 && q.min_transmittance < 1))
      return Status::Error("--min-transmittance " + args.Get("min-transmittance") +
                           ": expected a number in [0, 1) (stop a pixel once less than this much "
                           "light gets through; 0 disables), e.g. 1e-5");
  }
  Result<TransferFunctionSpec> tf_options = TransferFunctionFromOptions(
      args.Has("tf") ? args.Get("tf") : "", args.Has("opacity") ? args.Get("opacity") : "");
  if (!tf_options.ok()) return tf_options.status();
  q.tf_spec = std::move(tf_options).value();
  q.out_path = args.Get("out");
  // Before the (possibly long) render, so a typo fails at once and no output is written
  // when another one cannot be.
  for (const auto& [o, ext] : {std::pair{"out", ".exr"}, {"png", ".png"}, {"diff-out", ".exr"}})
    if (args.Has(o))
      if (Status s = CheckOutputFile(std::string("--") + o, args.Get(o), ext); !s.ok()) return s;
  q.pixel_type = args.Has("float") ? ExrPixelType::kFloat : ExrPixelType::kHalf;
  if (args.Has("cell-data")) {
    q.cell_data = ParseCellDataMode(args.Get("cell-data"));
    if (!q.cell_data)
      return Status::Error("--cell-data " + args.Get("cell-data") +
                           ": expected constant (each cell's value, constant in it) or average "
                           "(the mean of the cells around each vertex, linear in each tet)");
  }
  return q;
}

// The mesh, the camera and what the cells' colours come from. Built in place (the
// settings point into it).
struct RenderScene {
  std::optional<TetMesh> mesh;
  Camera camera;
  std::optional<ScalarSource> scalar;
  std::optional<TransferFunction> tf;
  RenderSettings settings;
};

Status LoadScene(const Args& args, RenderRequest& q, RenderScene* scene) {
  Result<TetMesh> mesh = LoadMesh(args.positional()[0]);
  if (!mesh.ok()) return mesh.status();
  scene->mesh.emplace(std::move(mesh).value());
  const TetMesh& m = *scene->mesh;
  if (Status st = FrameMesh(m, &q.view); !st.ok()) return st;
  scene->camera = *q.view.camera;
  Result<ScalarSource> scalar = ResolveScalar(m, args.Get("field"), q.cell_data);
  if (!scalar.ok())
    return Status::Error((q.cell_data && !args.Has("field") ? "--cell-data: " : "--field: ") +
                         scalar.message());
  scene->scalar.emplace(std::move(scalar).value());
  Result<TransferFunction> tf = TransferFunction::Create(q.tf_spec, scene->scalar->lo,
                                                         scene->scalar->hi, BoundingDiagonal(m));
  if (!tf.ok())
    return Status::Error(
        (args.Has("tf") ? "--tf " + args.Get("tf") : std::string("transfer function")) +
        " for field '" + scene->scalar->name + "': " + tf.message());
  scene->tf.emplace(std::move(tf).value());
  scene->settings.camera = scene->camera;
  scene->settings.scalar = &*scene->scalar;
  scene->settings.transfer = &*scene->tf;
  scene->settings.background = q.background;
  scene->settings.min_transmittance = q.min_transmittance;
  return Status::Ok();
}

// Prints an internal failure; returns its exit status.
int Internal(const Status& s) {
  std::fprintf(stderr, "xmpvo: internal error: %s\n", s.message().c_str());
  return kExitInternal;
}

// The frame: the reference ray cast, or the sorted cells composited. Returns an exit status.
struct Frame {
  Image image;
  RenderStats stats;
  SortResult sorted;
  double preprocess_ms = 0;
};

int RenderFrame(const RenderRequest& q, const RenderScene& scene, Frame* f,
                nlohmann::ordered_json& j) {
  const TetMesh& mesh = *scene.mesh;
  if (q.reference) {
    Timer build;
    Result<ReferenceRenderer> r = ReferenceRenderer::Create(mesh);
    if (!r.ok()) return BadInput(r.message());
    f->preprocess_ms = build.ms();
    Result<Image> img = r->Render(scene.settings, &f->stats);
    if (!img.ok()) return Internal(img.status());
    f->image = std::move(img).value();
    return kExitOk;
  }
  Timer topo_timer;
  Result<Topology> topo = BuildTopology(mesh);
  if (!topo.ok()) return BadInput(topo.message());
  j["topology_ms"] = topo_timer.ms();
  std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh, topo.value(), q.params);
  f->preprocess_ms = sorter->preprocess_ms();
  View view;
  view.eye = scene.camera.eye;
  view.camera = scene.camera;  // frustum culling: only what the camera sees is ordered
  f->sorted = sorter->Sort(view);
  if (f->sorted.stats.cycles)  // on stderr also with --json: the frame is not exact
    std::fprintf(stderr,
                 "xmpvo: warning: %u visibility cycle(s) (%u cells): no exact order exists from "
                 "this eye; each cycle's cells are composited by centroid distance\n",
                 f->sorted.stats.cycles, f->sorted.stats.cycle_cells);
  Result<Image> img = RenderSplat(mesh, f->sorted.order, scene.settings, &f->stats);
  if (!img.ok()) return Internal(img.status());
  f->image = std::move(img).value();
  return kExitOk;
}

// --audit: j["audit"], and kExitViolations in *status when some ray sees cells out of order.
int AuditFrame(const RenderScene& scene, const Frame& f, nlohmann::ordered_json& j,
               int* status) {
  Result<OrderAudit> audit = OrderAudit::Create(*scene.mesh);
  if (!audit.ok()) return BadInput(audit.message());
  Result<AuditResult> a = audit->Run(f.sorted.order, AuditRays::ForCamera(scene.camera));
  if (!a.ok()) return BadInput(a.message());
  j["audit"] = AuditJson(a.value());
  if (a->violating_rays > 0) *status = kExitViolations;
  return kExitOk;
}

// --compare-reference (and --diff-out): the difference against the reference ray caster.
int CompareWithReference(const Args& args, const RenderRequest& q, const RenderScene& scene,
                         const Frame& f, nlohmann::ordered_json& j) {
  Result<ReferenceRenderer> r = ReferenceRenderer::Create(*scene.mesh);
  if (!r.ok()) return BadInput(r.message());
  RenderStats ref_stats;
  Result<Image> ref = r->Render(scene.settings, &ref_stats);
  if (!ref.ok()) return Internal(ref.status());
  const bool want_diff = args.Has("diff-out");
  Image diff_image;
  Result<ImageDiff> d =
      CompareImages(f.image, ref.value(), q.threshold, want_diff ? &diff_image : nullptr);
  if (!d.ok()) return Internal(d.status());
  j["reference_ms"] = ref_stats.render_ms;
  AddImageDiffJson(d.value(), q.threshold, j);
  if (want_diff) {
    // Float: the differences of an exact order are far below half's resolution near 0.
    const ImageMetadata diff_meta = {
        {"xmpvo:diff", "|splat - reference| per colour channel, alpha 1"},
        {"xmpvo:method", SortMethodName(q.params.method)},
        {"xmpvo:camera", CameraJson(scene.camera).dump()},
        {"xmpvo:rmse", std::to_string(d->rmse)},
        {"xmpvo:max_abs_error", std::to_string(d->max_abs_error)}};
    if (Status w = WriteExr(args.Get("diff-out"), diff_image, ExrPixelType::kFloat, diff_meta);
        !w.ok())
      return BadInput("--diff-out: " + w.message());
    j["diff_out"] = args.Get("diff-out");
  }
  return kExitOk;
}

// The EXR with the frame's metadata, and the PNG preview with --png.
int WriteFrameFiles(const Args& args, const RenderRequest& q, const RenderScene& scene,
                    const Frame& f, nlohmann::ordered_json& j) {
  const TetMesh& mesh = *scene.mesh;
  const SortResult& sorted = f.sorted;
  ImageMetadata meta = {{"xmpvo:mesh", mesh.source},
                        {"xmpvo:method", j["method"].get<std::string>()},
                        {"xmpvo:camera", CameraJson(scene.camera).dump()},
                        {"xmpvo:field", scene.scalar->name},
                        {"xmpvo:field_data", j["field_data"].get<std::string>()},
                        {"xmpvo:sort_ms", Ms(sorted.stats.sort_ms)},
                        {"xmpvo:render_ms", Ms(f.stats.render_ms)},
                        {"xmpvo:cells", std::to_string(mesh.num_tets())}};
  if (!q.reference) meta.push_back({"xmpvo:ordered", std::to_string(sorted.order.size())});
  if (!q.reference && !IsExactMethod(q.params.method))
    meta.push_back({"xmpvo:note", "approximate order: cells may be composited out of order"});
  if (sorted.stats.cycles)
    meta.push_back({"xmpvo:cycles", std::to_string(sorted.stats.cycles) +
                                        " cycles: no exact order exists from this eye"});
  if (j.contains("audit")) meta.push_back({"xmpvo:audit", j["audit"].dump()});
  if (q.compare)
    meta.push_back(
        {"xmpvo:reference_diff", nlohmann::ordered_json{{"rmse", j["rmse"]},
                                                        {"max_abs_error", j["max_abs_error"]},
                                                        {"pixels_above", j["pixels_above"]},
                                                        {"threshold", q.threshold}}
                                     .dump()});
  if (Status w = WriteExr(q.out_path, f.image, q.pixel_type, meta); !w.ok())
    return BadInput("--out: " + w.message());
  j["out"] = q.out_path;
  j["pixel_type"] = q.pixel_type == ExrPixelType::kHalf ? "half" : "float";
  if (args.Has("png")) {
    if (Status w = WritePng(args.Get("png"), f.image); !w.ok())
      return BadInput("--png: " + w.message());
    j["png"] = args.Get("png");
  }
  return kExitOk;
}

// The lines printed without --json.
void PrintSummary(const RenderRequest& q, const RenderScene& scene, const Frame& f,
                  const nlohmann::ordered_json& j) {
  const TetMesh& mesh = *scene.mesh;
  const std::string how = q.reference ? std::string("reference ray caster")
                                      : j["method"].get<std::string>() + " order";
  std::printf("%s: %ux%u frame of %u cells (%s, field %s) written to %s\n", mesh.source.c_str(),
              scene.camera.width, scene.camera.height, mesh.num_tets(), how.c_str(),
              scene.scalar->name.c_str(), q.out_path.c_str());
  if (q.reference)
    std::printf("reference ray cast in %.1f ms (scene build %.1f ms)\n", f.stats.render_ms,
                f.preprocess_ms);
  else
    std::printf(
        "sort %.1f ms (%zu cells in the frustum), render %.1f ms: %llu cell fragments on "
        "%llu of %llu pixels\n",
        f.sorted.stats.sort_ms, f.sorted.order.size(), f.stats.render_ms,
        static_cast<unsigned long long>(f.stats.cell_fragments),
        static_cast<unsigned long long>(f.stats.covered_pixels),
        static_cast<unsigned long long>(f.stats.pixels));
  if (j.contains("audit"))
    std::printf(
        "audit: %llu of the %llu rays that meet the mesh see cells out of order (%llu ambiguous)\n",
        static_cast<unsigned long long>(j["audit"]["violating_rays"].get<uint64_t>()),
        static_cast<unsigned long long>(j["audit"]["rays_hit"].get<uint64_t>()),
        static_cast<unsigned long long>(j["audit"]["ambiguous_rays"].get<uint64_t>()));
  if (q.compare)
    std::printf(
        "against the reference (%.1f ms): rmse %.3g, max abs error %.3g at pixel %u,%u, %llu "
        "pixels (%.3g%%) above %.3g\n",
        j["reference_ms"].get<double>(), j["rmse"].get<double>(), j["max_abs_error"].get<double>(),
        j["max_error_pixel"][0].get<uint32_t>(), j["max_error_pixel"][1].get<uint32_t>(),
        static_cast<unsigned long long>(j["pixels_above"].get<uint64_t>()),
        100.0 * j["share_above"].get<double>(), q.threshold);
}

int RunRender(const Args& args) {
  Result<RenderRequest> request = ParseRenderRequest(args);
  if (!request.ok()) return BadInput(request.message());
  RenderRequest& q = request.value();

  Timer read_timer;
  RenderScene scene;
  if (Status st = LoadScene(args, q, &scene); !st.ok()) return BadInput(st.message());
  const double read_ms = read_timer.ms();

  nlohmann::ordered_json j;
  j["mesh"] = scene.mesh->source;
  j["method"] = q.reference ? "reference" : SortMethodName(q.params.method);
  j["cells"] = scene.mesh->num_tets();
  j["field"] = scene.scalar->name;
  // "point", "derived", or for cell data how it was rendered: "cell constant" / "cell average".
  j["field_data"] = scene.scalar->derived     ? "derived"
                    : !scene.scalar->cell_data ? "point"
                    : scene.scalar->per_tet    ? "cell constant"
                                               : "cell average";
  j["field_range"] = {scene.scalar->lo, scene.scalar->hi};
  j["camera"] = CameraJson(scene.camera);
  j["read_ms"] = read_ms;

  Frame f;
  if (int e = RenderFrame(q, scene, &f, j); e != kExitOk) return e;
  j["ordered"] = f.sorted.order.size();
  j["skipped_cells"] = f.sorted.stats.skipped_cells;
  j["cycles"] = f.sorted.stats.cycles;
  j["preprocess_ms"] = f.preprocess_ms;
  j["sort_ms"] = f.sorted.stats.sort_ms;
  j["render_ms"] = f.stats.render_ms;
  j["pixels"] = f.stats.pixels;
  j["cell_fragments"] = f.stats.cell_fragments;
  j["covered_pixels"] = f.stats.covered_pixels;
  if (!q.reference) {
    j["min_transmittance"] = q.min_transmittance;
    j["terminated_pixels"] = f.stats.terminated_pixels;
    j["skipped_fragments"] = f.stats.skipped_fragments;
    j["empty_cells"] = f.stats.empty_cells;
  }

  int status = kExitOk;
  if (args.Has("audit"))
    if (int e = AuditFrame(scene, f, j, &status); e != kExitOk) return e;
  if (q.compare)
    if (int e = CompareWithReference(args, q, scene, f, j); e != kExitOk) return e;
  if (int e = WriteFrameFiles(args, q, scene, f, j); e != kExitOk) return e;

  if (args.Has("json")) {
    std::printf("%s\n", j.dump(2).c_str());
    return status;
  }
  PrintSummary(q, scene, f, j);
  return status;
}

}  // namespace

const Command& RenderCommand() {
  static const Command command{
      {"render",
       "Volume render a mesh for one camera (sorted splats or the reference ray caster) into an "
       "EXR.",
       "MESH [--eye X,Y,Z --target X,Y,Z [--up X,Y,Z] | --view DIR --zoom F --azimuth DEG "
       "--elevation DEG] [--fov DEG] [--size WxH] "
       "[--method NAME | --reference] [--grid N|adaptive] [--field NAME] "
       "[--cell-data constant|average] [--tf NAME|FILE.json] [--opacity PRESET] "
       "[--background R,G,B,A] [--float] --out FILE.exr [--png FILE.png] [--compare-reference "
       "[--diff-out FILE.exr] [--threshold X]] [--audit] [--json]",
       "Without --eye and --target the camera frames the whole mesh (--view, default iso).\n"
       "The cells are sorted for the camera with --method (default xmpvo, exact) and composited\n"
       "back to front; --reference ray casts every pixel with Embree instead (no order).\n"
       "The scalar is --field (a mesh field, or derived: x, y, z, distance; default the first\n"
       "point field, else the first cell field, else distance). Cell data (a value per input\n"
       "cell) is constant in each cell, or with --cell-data average the plain mean of the cells\n"
       "around each vertex (as VTK's CellDataToPointData); --cell-data also picks the cell\n"
       "field where a point field has the same name. The scalar is mapped by the transfer\n"
       "function --tf: a colour map (viridis,\n"
       "magma, inferno, plasma, cividis, turbo, coolwarm, grayscale; NAME_r reversed) or a JSON\n"
       "file ({\"points\": [[s, r, g, b, a], ...]}, s from 0 to 1 over the field's range);\n"
       "default a blue-to-red ramp. --opacity sets the opacities: constant:A, ramp:TO,\n"
       "ramp:FROM,TO or peaks:S1,S2,...:WIDTH:MAX[:BASE] (e.g. peaks:0.3,0.7:0.05:0.95).\n"
       "The EXR is RGBA, premultiplied, half (--float: 32-bit), with the camera, method, times "
       "and\n"
       "audit as xmpvo:* header attributes; --png adds an 8-bit sRGB preview (colours clamped to [0, 1]).\n"
       "--compare-reference also ray casts the reference and reports rmse, max_abs_error and the\n"
       "pixels differing by more than --threshold (default 1/255) in some channel; --diff-out\n"
       "writes |splat - reference| as a float EXR. The splat composites front to back and stops\n"
       "a pixel once its transmittance is below --min-transmittance (each channel then differs\n"
       "by less than it from the full sum); --json reports terminated_pixels, skipped_fragments\n"
       "and empty_cells (cells skipped: zero opacity over their scalar range). --audit checks the order with Embree rays\n"
       "through the pixels and exits with status 3 when some ray sees cells out of order.",
       [] {
         std::vector<OptionSpec> o = ViewOptionSpecs();
         for (OptionSpec& v : o)
           if (v.name == "target") v.help = "look at this point (with --eye)";
         o.push_back({"method", "NAME", "centroid, mpvo, mpvonc, xmpvo (default) or brute"});
         o.push_back({"reference", "", "ray cast with Embree instead of sorting (no --method)"});
         o.push_back({"grid", "N|adaptive", "view-plane grid of the xmpvo sort (default 20)"});
         o.push_back({"field", "NAME",
                      "scalar to render (default: first point field, else first cell field, "
                      "else distance)"});
         o.push_back({"cell-data", "constant|average",
                      "cell data constant per cell, or averaged to the vertices"});
         o.push_back({"tf", "NAME|FILE.json",
                      "colour map name or transfer-function file (default: built-in ramp)"});
         o.push_back(
             {"opacity", "PRESET", "constant:A, ramp:[FROM,]TO or peaks:S,...:WIDTH:MAX[:BASE]"});
         o.push_back({"background", "R,G,B,A", "premultiplied background (default 0,0,0,0)"});
         o.push_back({"min-transmittance", "X",
                      "stop a pixel once its transmittance is below X (default 1e-5, 0: never)"});
         o.push_back({"float", "", "write 32-bit float pixels instead of half"});
         o.push_back({"out", "FILE.exr", "the frame (required)"});
         o.push_back({"png", "FILE.png", "also write an 8-bit sRGB preview"});
         o.push_back({"compare-reference", "", "render the reference too and report the error"});
         o.push_back({"diff-out", "FILE.exr", "write |splat - reference| (float EXR)"});
         o.push_back({"threshold", "X", "per-channel difference counted as wrong (default 1/255)"});
         o.push_back({"audit", "", "audit the order with Embree rays through the pixels"});
         o.push_back({"json", "", "print one JSON object"});
         return o;
       }(),
       1, 1},
      RunRender};
  return command;
}

}  // namespace xmpvo
