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

int RunRender(const Args& args) {
  // Every argument is checked before the mesh is read.
  if (!args.Has("out")) return BadInput("--out FILE.exr is required (where the frame goes)");
  if (args.Has("eye") && !args.Has("target"))
    return BadInput(
        "--eye needs --target X,Y,Z: a render needs a camera (or give neither to frame the mesh)");
  Result<ViewArgs> view_args = ParseViewArgs(args);
  if (!view_args.ok()) return BadInput(view_args.message());
  const bool reference = args.Has("reference");
  if (reference && args.Has("method"))
    return BadInput(
        "--method and --reference exclude each other: the reference ray caster needs no order");
  if (reference && args.Has("audit"))
    return BadInput("--audit checks an order; --reference renders without one");
  if (reference && args.Has("compare-reference"))
    return BadInput("--compare-reference compares a sorted render with the reference; drop one");
  const bool compare = args.Has("compare-reference");
  if (!compare && (args.Has("diff-out") || args.Has("threshold")))
    return BadInput(std::string("--") + (args.Has("diff-out") ? "diff-out" : "threshold") +
                    " needs --compare-reference");
  SortParams params;
  if (!reference) {
    Result<SortParams> sort_params = ParseSortArgs(args);
    if (!sort_params.ok()) return BadInput(sort_params.message());
    params = sort_params.value();
  }
  std::array<float, 4> background{0, 0, 0, 0};
  if (args.Has("background")) {
    Result<std::array<float, 4>> bg = ParseBackground(args.Get("background"));
    if (!bg.ok()) return BadInput(bg.message());
    background = bg.value();
  }
  double threshold = kDefaultThreshold;
  if (args.Has("threshold") && (!ParseNumber(args.Get("threshold"), &threshold) || threshold < 0))
    return BadInput("--threshold " + args.Get("threshold") +
                    ": expected a number >= 0 (an absolute difference per channel, e.g. 0.004)");
  double min_transmittance = RenderSettings::kDefaultMinTransmittance;
  if (args.Has("min-transmittance")) {
    if (reference)
      return BadInput("--min-transmittance stops the splat compositor early; --reference has none");
    if (!ParseNumber(args.Get("min-transmittance"), &min_transmittance) ||
        !(min_transmittance >= 0 && min_transmittance < 1))
      return BadInput("--min-transmittance " + args.Get("min-transmittance") +
                      ": expected a number in [0, 1) (stop a pixel once less than this much "
                      "light gets through; 0 disables), e.g. 1e-5");
  }
  Result<TransferFunctionSpec> tf_options = TransferFunctionFromOptions(
      args.Has("tf") ? args.Get("tf") : "", args.Has("opacity") ? args.Get("opacity") : "");
  if (!tf_options.ok()) return BadInput(tf_options.message());
  const TransferFunctionSpec tf_spec = std::move(tf_options).value();
  const std::string out_path = args.Get("out");
  // Before the (possibly long) render, so a typo fails at once and no output is written
  // when another one cannot be.
  for (const auto& [o, ext] : {std::pair{"out", ".exr"}, {"png", ".png"}, {"diff-out", ".exr"}})
    if (args.Has(o))
      if (Status s = CheckOutputFile(std::string("--") + o, args.Get(o), ext); !s.ok())
        return BadInput(s.message());
  const ExrPixelType pixel_type = args.Has("float") ? ExrPixelType::kFloat : ExrPixelType::kHalf;

  Timer read_timer;
  Result<TetMesh> mesh = LoadMesh(args.positional()[0]);
  if (!mesh.ok()) return BadInput(mesh.message());
  if (Status st = FrameMesh(mesh.value(), &view_args.value()); !st.ok())
    return BadInput(st.message());
  const Camera camera = *view_args->camera;
  Result<ScalarSource> scalar = ResolveScalar(mesh.value(), args.Get("field"));
  if (!scalar.ok()) return BadInput("--field: " + scalar.message());
  Result<TransferFunction> tf =
      TransferFunction::Create(tf_spec, scalar->lo, scalar->hi, BoundingDiagonal(mesh.value()));
  if (!tf.ok())
    return BadInput((args.Has("tf") ? "--tf " + args.Get("tf") : std::string("transfer function")) +
                    " for field '" + scalar->name + "': " + tf.message());
  const double read_ms = read_timer.ms();

  RenderSettings settings;
  settings.camera = camera;
  settings.scalar = &scalar.value();
  settings.transfer = &tf.value();
  settings.background = background;
  settings.min_transmittance = min_transmittance;

  nlohmann::ordered_json j;
  j["mesh"] = mesh->source;
  j["method"] = reference ? "reference" : SortMethodName(params.method);
  j["cells"] = mesh->num_tets();
  j["field"] = scalar->name;
  j["field_range"] = {scalar->lo, scalar->hi};
  j["camera"] = CameraJson(camera);
  j["read_ms"] = read_ms;

  Image image;
  RenderStats stats;
  SortResult sorted;
  std::optional<ReferenceRenderer> ref_renderer;
  double preprocess_ms = 0;
  if (reference) {
    Timer build;
    Result<ReferenceRenderer> r = ReferenceRenderer::Create(mesh.value());
    if (!r.ok()) return BadInput(r.message());
    ref_renderer.emplace(std::move(r).value());
    preprocess_ms = build.ms();
    Result<Image> img = ref_renderer->Render(settings, &stats);
    if (!img.ok()) {
      std::fprintf(stderr, "xmpvo: internal error: %s\n", img.message().c_str());
      return kExitInternal;
    }
    image = std::move(img).value();
  } else {
    Timer topo_timer;
    Result<Topology> topo = BuildTopology(mesh.value());
    if (!topo.ok()) return BadInput(topo.message());
    j["topology_ms"] = topo_timer.ms();
    std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh.value(), topo.value(), params);
    preprocess_ms = sorter->preprocess_ms();
    View view;
    view.eye = camera.eye;
    view.camera = camera;  // frustum culling: only what the camera sees is ordered
    sorted = sorter->Sort(view);
    if (sorted.stats.cycles)  // on stderr also with --json: the frame is not exact
      std::fprintf(stderr,
                   "xmpvo: warning: %u visibility cycle(s) (%u cells): no exact order exists from "
                   "this eye; each cycle's cells are composited by centroid distance\n",
                   sorted.stats.cycles, sorted.stats.cycle_cells);
    Result<Image> img = RenderSplat(mesh.value(), sorted.order, settings, &stats);
    if (!img.ok()) {
      std::fprintf(stderr, "xmpvo: internal error: %s\n", img.message().c_str());
      return kExitInternal;
    }
    image = std::move(img).value();
  }
  j["ordered"] = sorted.order.size();
  j["skipped_cells"] = sorted.stats.skipped_cells;
  j["cycles"] = sorted.stats.cycles;
  j["preprocess_ms"] = preprocess_ms;
  j["sort_ms"] = sorted.stats.sort_ms;
  j["render_ms"] = stats.render_ms;
  j["pixels"] = stats.pixels;
  j["cell_fragments"] = stats.cell_fragments;
  j["covered_pixels"] = stats.covered_pixels;
  if (!reference) {
    j["min_transmittance"] = min_transmittance;
    j["terminated_pixels"] = stats.terminated_pixels;
    j["skipped_fragments"] = stats.skipped_fragments;
    j["empty_cells"] = stats.empty_cells;
  }

  int status = kExitOk;
  if (args.Has("audit")) {
    Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
    if (!audit.ok()) return BadInput(audit.message());
    Result<AuditResult> a = audit->Run(sorted.order, AuditRays::ForCamera(camera));
    if (!a.ok()) return BadInput(a.message());
    j["audit"] = {{"rays", a->rays},
                  {"rays_hit", a->rays_hit},
                  {"violating_rays", a->violating_rays},
                  {"violating_pairs", a->violating_pairs},
                  {"ambiguous_rays", a->ambiguous_rays},
                  {"missing_cells", a->missing_cells},
                  {"audit_ms", a->audit_ms}};
    if (a->violating_rays > 0) status = kExitViolations;
  }

  if (compare) {
    Result<ReferenceRenderer> r = ReferenceRenderer::Create(mesh.value());
    if (!r.ok()) return BadInput(r.message());
    RenderStats ref_stats;
    Result<Image> ref = r->Render(settings, &ref_stats);
    if (!ref.ok()) {
      std::fprintf(stderr, "xmpvo: internal error: %s\n", ref.message().c_str());
      return kExitInternal;
    }
    const bool want_diff = args.Has("diff-out");
    Image diff_image;
    Result<ImageDiff> d =
        CompareImages(image, ref.value(), threshold, want_diff ? &diff_image : nullptr);
    if (!d.ok()) {
      std::fprintf(stderr, "xmpvo: internal error: %s\n", d.message().c_str());
      return kExitInternal;
    }
    j["reference_ms"] = ref_stats.render_ms;
    AddImageDiffJson(d.value(), threshold, j);
    if (want_diff) {
      // Float: the differences of an exact order are far below half's resolution near 0.
      const ImageMetadata diff_meta = {
          {"xmpvo:diff", "|splat - reference| per colour channel, alpha 1"},
          {"xmpvo:method", SortMethodName(params.method)},
          {"xmpvo:camera", CameraJson(camera).dump()},
          {"xmpvo:rmse", std::to_string(d->rmse)},
          {"xmpvo:max_abs_error", std::to_string(d->max_abs_error)}};
      if (Status w = WriteExr(args.Get("diff-out"), diff_image, ExrPixelType::kFloat, diff_meta);
          !w.ok())
        return BadInput("--diff-out: " + w.message());
      j["diff_out"] = args.Get("diff-out");
    }
  }

  ImageMetadata meta = {{"xmpvo:mesh", mesh->source},
                        {"xmpvo:method", j["method"].get<std::string>()},
                        {"xmpvo:camera", CameraJson(camera).dump()},
                        {"xmpvo:field", scalar->name},
                        {"xmpvo:sort_ms", Ms(sorted.stats.sort_ms)},
                        {"xmpvo:render_ms", Ms(stats.render_ms)},
                        {"xmpvo:cells", std::to_string(mesh->num_tets())}};
  if (!reference) meta.push_back({"xmpvo:ordered", std::to_string(sorted.order.size())});
  if (!reference && !IsExactMethod(params.method))
    meta.push_back({"xmpvo:note", "approximate order: cells may be composited out of order"});
  if (sorted.stats.cycles)
    meta.push_back({"xmpvo:cycles", std::to_string(sorted.stats.cycles) +
                                        " cycles: no exact order exists from this eye"});
  if (j.contains("audit")) meta.push_back({"xmpvo:audit", j["audit"].dump()});
  if (compare)
    meta.push_back(
        {"xmpvo:reference_diff", nlohmann::ordered_json{{"rmse", j["rmse"]},
                                                        {"max_abs_error", j["max_abs_error"]},
                                                        {"pixels_above", j["pixels_above"]},
                                                        {"threshold", threshold}}
                                     .dump()});
  if (Status w = WriteExr(out_path, image, pixel_type, meta); !w.ok())
    return BadInput("--out: " + w.message());
  j["out"] = out_path;
  j["pixel_type"] = pixel_type == ExrPixelType::kHalf ? "half" : "float";
  if (args.Has("png")) {
    if (Status w = WritePng(args.Get("png"), image); !w.ok())
      return BadInput("--png: " + w.message());
    j["png"] = args.Get("png");
  }

  if (args.Has("json")) {
    std::printf("%s\n", j.dump(2).c_str());
    return status;
  }
  const std::string how =
      reference ? std::string("reference ray caster") : j["method"].get<std::string>() + " order";
  std::printf("%s: %ux%u frame of %u cells (%s, field %s) written to %s\n", mesh->source.c_str(),
              camera.width, camera.height, mesh->num_tets(), how.c_str(), scalar->name.c_str(),
              out_path.c_str());
  if (reference)
    std::printf("reference ray cast in %.1f ms (scene build %.1f ms)\n", stats.render_ms,
                preprocess_ms);
  else
    std::printf(
        "sort %.1f ms (%zu cells in the frustum), render %.1f ms: %llu cell fragments on "
        "%llu of %llu pixels\n",
        sorted.stats.sort_ms, sorted.order.size(), stats.render_ms,
        static_cast<unsigned long long>(stats.cell_fragments),
        static_cast<unsigned long long>(stats.covered_pixels),
        static_cast<unsigned long long>(stats.pixels));
  if (j.contains("audit"))
    std::printf(
        "audit: %llu of the %llu rays that meet the mesh see cells out of order (%llu ambiguous)\n",
        static_cast<unsigned long long>(j["audit"]["violating_rays"].get<uint64_t>()),
        static_cast<unsigned long long>(j["audit"]["rays_hit"].get<uint64_t>()),
        static_cast<unsigned long long>(j["audit"]["ambiguous_rays"].get<uint64_t>()));
  if (compare)
    std::printf(
        "against the reference (%.1f ms): rmse %.3g, max abs error %.3g at pixel %u,%u, %llu "
        "pixels (%.3g%%) above %.3g\n",
        j["reference_ms"].get<double>(), j["rmse"].get<double>(), j["max_abs_error"].get<double>(),
        j["max_error_pixel"][0].get<uint32_t>(), j["max_error_pixel"][1].get<uint32_t>(),
        static_cast<unsigned long long>(j["pixels_above"].get<uint64_t>()),
        100.0 * j["share_above"].get<double>(), threshold);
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
       "[--method NAME | --reference] [--grid N|adaptive] [--field NAME] [--tf NAME|FILE.json] "
       "[--opacity PRESET] "
       "[--background R,G,B,A] [--float] --out FILE.exr [--png FILE.png] [--compare-reference "
       "[--diff-out FILE.exr] [--threshold X]] [--audit] [--json]",
       "Without --eye and --target the camera frames the whole mesh (--view, default iso).\n"
       "The cells are sorted for the camera with --method (default xmpvo, exact) and composited\n"
       "back to front; --reference ray casts every pixel with Embree instead (no order).\n"
       "The scalar is --field (a mesh field, or derived: x, y, z, distance; default the first\n"
       "field, else distance), mapped by the transfer function --tf: a colour map (viridis,\n"
       "magma, inferno, plasma, cividis, turbo, coolwarm, grayscale; NAME_r reversed) or a JSON\n"
       "file ({\"points\": [[s, r, g, b, a], ...]}, s from 0 to 1 over the field's range);\n"
       "default a blue-to-red ramp. --opacity sets the opacities: constant:A, ramp:TO,\n"
       "ramp:FROM,TO or peaks:S1,S2,...:WIDTH:MAX[:BASE] (e.g. peaks:0.3,0.7:0.05:0.95).\n"
       "The EXR is RGBA, premultiplied, half (--float: 32-bit), with the camera, method, times "
       "and\n"
       "audit as xmpvo:* header attributes; --png adds a tone-mapped 8-bit preview.\n"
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
         o.push_back({"field", "NAME", "scalar to render (default: first field, else distance)"});
         o.push_back({"tf", "NAME|FILE.json",
                      "colour map name or transfer-function file (default: built-in ramp)"});
         o.push_back(
             {"opacity", "PRESET", "constant:A, ramp:[FROM,]TO or peaks:S,...:WIDTH:MAX[:BASE]"});
         o.push_back({"background", "R,G,B,A", "premultiplied background (default 0,0,0,0)"});
         o.push_back({"min-transmittance", "X",
                      "stop a pixel once its transmittance is below X (default 1e-5, 0: never)"});
         o.push_back({"float", "", "write 32-bit float pixels instead of half"});
         o.push_back({"out", "FILE.exr", "the frame (required)"});
         o.push_back({"png", "FILE.png", "also write a tone-mapped 8-bit preview"});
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
