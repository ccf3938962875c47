// SPDX-License-Identifier: Apache-2.0
#include <cstdio>

#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
#include "engine/sort/order_file.h"
#include "engine/util/timer.h"
#include "jobs/cli/commands.h"
#include "jobs/cli/view_args.h"

namespace xmpvo {

namespace {

constexpr int64_t kDefaultRays = 100000;

nlohmann::ordered_json ResultJson(const TetMesh& mesh, const std::string& order_path,
                                  size_t order_cells, const ViewArgs& view, const AuditResult& r,
                                  double read_ms, double build_ms) {
  nlohmann::ordered_json j;
  j["mesh"] = mesh.source;
  j["order"] = order_path;
  j["cells"] = mesh.num_tets();
  j["order_cells"] = order_cells;
  j["eye"] = {view.eye[0], view.eye[1], view.eye[2]};
  if (view.camera) {
    const Camera& c = *view.camera;
    j["camera"] = {{"target", {c.target[0], c.target[1], c.target[2]}},
                   {"up", {c.up[0], c.up[1], c.up[2]}},
                   {"fov", c.fov_deg},
                   {"size", {c.width, c.height}}};
  }
  j["rays"] = r.rays;
  j["rays_hit"] = r.rays_hit;
  j["violating_rays"] = r.violating_rays;
  j["violating_pairs"] = r.violating_pairs;
  j["ambiguous_rays"] = r.ambiguous_rays;
  j["missing_cells"] = r.missing_cells;
  j["missing_examples"] = r.missing_examples;
  j["walked_rays"] = r.walked_rays;
  j["face_hits"] = r.face_hits;
  j["mode"] = r.mode == AuditMode::kAllHits ? "all-hits" : "walk";
  j["stride"] = r.stride;
  j["fallback_rays"] = r.fallback_rays;
  j["walked_cells"] = r.walked_cells;
  j["eye_cells"] = r.eye_cells;
  j["read_ms"] = read_ms;
  j["build_ms"] = build_ms;
  j["scene_ms"] = r.scene_ms;
  j["audit_ms"] = r.audit_ms;
  nlohmann::ordered_json examples = nlohmann::ordered_json::array();
  for (const AuditExample& e : r.examples) {
    nlohmann::ordered_json x;
    x["ray"] = e.ray;
    if (e.pixel_x >= 0) x["pixel"] = {e.pixel_x, e.pixel_y};
    x["farther_cell"] = e.farther_cell;
    x["nearer_cell"] = e.nearer_cell;
    x["farther_rank"] = e.farther_rank;
    x["nearer_rank"] = e.nearer_rank;
    examples.push_back(x);
  }
  j["examples"] = examples;
  j["ok"] = r.violating_rays == 0 && r.missing_cells == 0;
  return j;
}

void PrintText(const AuditResult& r) {
  const bool ok = r.violating_rays == 0 && r.missing_cells == 0;
  std::printf(
      "%s: %llu rays, %llu hit the mesh, %llu violating (%llu wrong pairs), %llu ambiguous, "
      "%u missing cells\n",
      ok ? "OK" : "FAIL", (unsigned long long)r.rays, (unsigned long long)r.rays_hit,
      (unsigned long long)r.violating_rays, (unsigned long long)r.violating_pairs,
      (unsigned long long)r.ambiguous_rays, r.missing_cells);
  for (const AuditExample& e : r.examples) {
    std::printf("  ray %llu", (unsigned long long)e.ray);
    if (e.pixel_x >= 0)
      std::printf(" (pixel %lld,%lld)", (long long)e.pixel_x, (long long)e.pixel_y);
    std::printf(": cell %u is behind cell %u but comes later in the order (position %u > %u)\n",
                e.farther_cell, e.nearer_cell, e.farther_rank, e.nearer_rank);
  }
  if (!r.missing_examples.empty()) {
    std::printf("  cells met by rays but absent from the order:");
    for (uint32_t c : r.missing_examples) std::printf(" %u", c);
    std::printf(r.missing_cells > r.missing_examples.size() ? " ...\n" : "\n");
  }
  std::printf("audit %.1f ms (scene %.1f ms)\n", r.audit_ms, r.scene_ms);
}

int RunAudit(const Args& args) {
  if (!args.Has("order"))
    return BadInput(
        "xmpvo audit: --order FILE is required (one input cell index per line, or a .npy array)");
  Result<ViewArgs> view = ParseViewArgs(args);
  if (!view.ok()) return BadInput("xmpvo audit: " + view.message());
  if (args.Has("rays") && view->camera)
    return BadInput(
        "xmpvo audit: --rays and --target conflict: a camera casts one ray per pixel (set --size)");
  if (args.Has("rays") && view->framing)
    return BadInput(
        "xmpvo audit: --rays needs --eye: without it a camera frames the mesh, one ray per pixel");
  Result<int64_t> nrays = args.GetInt("rays", kDefaultRays, 1, 100000000);
  if (!nrays.ok()) return BadInput("xmpvo audit: " + nrays.message());
  Result<int64_t> stride = args.GetInt("audit-stride", 1, 1, 4096);
  if (!stride.ok()) return BadInput("xmpvo audit: " + stride.message());
  if (args.Has("audit-stride") && !view->camera && !view->framing)
    return BadInput(
        "xmpvo audit: --audit-stride samples pixels: it needs a camera (--target or "
        "no --eye), not sphere rays");
  Result<AuditMode> mode = ParseAuditMode(args.Get("audit-mode", "walk"));
  if (!mode.ok()) return BadInput("xmpvo audit: --audit-mode: " + mode.message());

  Timer timer;
  Result<TetMesh> mesh = LoadMesh(args.positional()[0]);
  if (!mesh.ok()) return BadInput(mesh.message());
  if (Status st = FrameMesh(mesh.value(), &view.value()); !st.ok())
    return BadInput("xmpvo audit: " + st.message());
  Result<std::vector<uint32_t>> order = ReadOrderFile(mesh.value(), args.Get("order"));
  if (!order.ok()) return BadInput(order.message());
  const double read_ms = timer.ms();

  Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
  if (!audit.ok()) return BadInput(audit.message());
  AuditRays rays = view->camera
                       ? AuditRays::ForCamera(*view->camera)
                       : AuditRays::Sphere(view->eye, static_cast<uint64_t>(nrays.value()));
  rays.stride = uint32_t(stride.value());
  rays.mode = mode.value();
  Result<AuditResult> result = audit->Run(order.value(), rays);
  if (!result.ok()) return BadInput(result.message());
  const AuditResult& r = result.value();
  if (args.Has("json")) {
    std::printf("%s\n", ResultJson(mesh.value(), args.Get("order"), order->size(), view.value(), r,
                                   read_ms, audit->build_ms())
                            .dump(2)
                            .c_str());
  } else {
    PrintText(r);
  }
  return r.violating_rays == 0 && r.missing_cells == 0 ? kExitOk : kExitViolations;
}

}  // namespace

const Command& AuditCommand() {
  static std::vector<OptionSpec> options = [] {
    std::vector<OptionSpec> o = {
        {"order", "FILE", "the order to check: input cell indices, back to front (text or .npy)"}};
    for (OptionSpec& v : ViewOptionSpecs()) o.push_back(v);
    o.push_back(
        {"rays", "N", "without a camera: rays spread evenly over the sphere (default 100000)"});
    o.push_back(
        {"audit-stride", "N", "with a camera: one ray per N x N pixels (default 1: every pixel)"});
    o.push_back({"audit-mode", "MODE",
                 "walk (default) or all-hits (the slower cross-check; same verdicts)"});
    o.push_back({"json", "", "print one JSON object instead of text"});
    return o;
  }();
  static const Command command{
      {"audit",
       "Check a visibility order by casting rays from the eye (Embree), independently of any "
       "sorter.",
       "MESH --order FILE [--eye X,Y,Z [--target X,Y,Z --up X,Y,Z --fov DEG --size WxH | --rays N] "
       "| --view DIR --zoom F --azimuth DEG --elevation DEG] [--json]",
       "Along every ray from the eye, each cell must come EARLIER in the order than the cell in\n"
       "front of it (orders list cells back to front). With --target the rays go\n"
       "through the pixel centres of the camera; otherwise --rays N directions cover the sphere\n"
       "around the eye. Rays grazing an edge or vertex are counted as ambiguous, not checked.\n"
       "The order file lists input cell indices (0-based, tetrahedra in file order), one per "
       "line,\n"
       "back to front; '#' starts a comment line; degenerate cells may be listed or left out.\n"
       "With --json, one JSON object with keys rays, rays_hit, violating_rays, violating_pairs,\n"
       "ambiguous_rays, missing_cells, audit_ms, examples (and a few more).\n"
       "Exit status: 0 the order is right for every ray, 3 some ray violates it or meets a cell\n"
       "the order lacks, 2 bad arguments or input.",
       options, 1, 1},
      RunAudit};
  return command;
}

}  // namespace xmpvo
