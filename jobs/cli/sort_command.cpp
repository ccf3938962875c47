// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/order_file.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/bench/bench_util.h"
#include "jobs/flythrough/audit_json.h"
#include "jobs/cli/commands.h"
#include "jobs/cli/view_args.h"

namespace xmpvo {

namespace {

int RunSort(const Args& args) {
  Result<SortParams> sort_params = ParseSortArgs(args);
  if (!sort_params.ok()) return BadInput(sort_params.message());
  const SortParams params = sort_params.value();
  Result<int64_t> repeat = args.GetInt("repeat", 1, 1, 100000);
  if (!repeat.ok()) return BadInput(repeat.message());
  Result<ViewArgs> view_args = ParseViewArgs(args);
  if (!view_args.ok()) return BadInput(view_args.message());
  Result<int64_t> rays = args.GetInt("rays", 100000, 1, 100000000);
  if (!rays.ok()) return BadInput(rays.message());
  if (args.Has("rays") && view_args->camera)
    return BadInput("--rays and --target exclude each other: a camera audits its pixels");
  if (args.Has("rays") && view_args->framing)
    return BadInput(
        "--rays needs --eye: without it a camera frames the mesh and audits its pixels");

  Result<TetMesh> mesh = LoadMesh(args.positional()[0]);
  if (!mesh.ok()) return BadInput(mesh.message());
  if (Status st = FrameMesh(mesh.value(), &view_args.value()); !st.ok())
    return BadInput(st.message());
  Result<Topology> topo = BuildTopology(mesh.value());
  if (!topo.ok()) return BadInput(topo.message());

  Timer timer;
  std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh.value(), topo.value(), params);
  View view;
  view.eye = view_args->eye;
  view.camera = view_args->camera;
  SortResult result;
  std::vector<double> times;
  for (int64_t i = 0; i < repeat.value(); ++i) {
    result = sorter->Sort(view);
    times.push_back(result.stats.sort_ms);
  }
  const SortStats& s = result.stats;

  nlohmann::ordered_json j;
  j["mesh"] = mesh->source;
  j["method"] = SortMethodName(params.method);
  j["grid"] =
      params.adaptive ? nlohmann::ordered_json("adaptive") : nlohmann::ordered_json(params.grid);
  j["eye"] = view.eye;
  j["cells"] = mesh->num_tets();
  j["ordered"] = result.order.size();
  j["degenerate_cells"] = mesh->degenerate_cells.size();
  j["preprocess_ms"] = sorter->preprocess_ms();
  j["sort_ms"] = Median(times);
  j["sort_ms_min"] = *std::min_element(times.begin(), times.end());
  j["repeat"] = repeat.value();
  // Phases of the last sort (the face classification and the boundary phase run side by
  // side, and the traversal's first part alongside the boundary phase, so they overlap).
  j["faces_ms"] = s.faces_ms;
  j["boundary_ms"] = s.boundary_ms;
  j["traverse_ms"] = s.traverse_ms;
  j["mpvo_arcs"] = s.mpvo_arcs;
  j["boundary_arcs"] = s.boundary_arcs;
  j["facet_pairs_tested"] = s.facet_pairs_tested;
  j["undecided_pairs"] = s.undecided_pairs;
  j["exact_fallbacks"] = s.exact_fallbacks;
  j["boxes"] = s.boxes;
  j["max_box_facets"] = s.max_box_facets;
  j["skipped_cells"] = s.skipped_cells;
  j["skipped_facets"] = s.skipped_facets;
  j["cycles"] = s.cycles;
  j["cycle_cells"] = s.cycle_cells;
  nlohmann::ordered_json cycle = nlohmann::ordered_json::array();
  for (uint32_t t : s.cycle_example) cycle.push_back(mesh->tet_input[t]);
  j["cycle_example"] = cycle;

  int status = kExitOk;
  if (args.Has("audit")) {
    Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
    if (!audit.ok()) return BadInput(audit.message());
    AuditRays audit_rays = view.camera ? AuditRays::ForCamera(*view.camera)
                                       : AuditRays::Sphere(view.eye, uint64_t(rays.value()));
    Result<AuditResult> a = audit->Run(result.order, audit_rays);
    if (!a.ok()) return BadInput(a.message());
    j["audit"] = AuditJson(a.value());
    if (a->violating_rays > 0) status = 3;
  }
  if (args.Has("out")) {
    if (Status w = WriteOrder(mesh.value(), result.order, args.Get("out")); !w.ok())
      return BadInput(w.message());
  }
  if (args.Has("cells-out")) {
    if (Status w = WriteOrderCellsFile(mesh.value(), result.order, args.Get("cells-out")); !w.ok())
      return BadInput(w.message());
  }
  if (args.Has("json")) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %u cells ordered by %s in %.2f ms (median of %lld; preprocessing %.1f ms)\n",
                mesh->source.c_str(), mesh->num_tets(), SortMethodName(params.method),
                Median(times), static_cast<long long>(repeat.value()), sorter->preprocess_ms());
    std::printf("arcs: %llu across faces, %llu across voids; %llu facet pairs tested in %u boxes\n",
                static_cast<unsigned long long>(s.mpvo_arcs),
                static_cast<unsigned long long>(s.boundary_arcs),
                static_cast<unsigned long long>(s.facet_pairs_tested), s.boxes);
    if (s.cycles)
      std::printf(
          "CYCLE: %u strongly connected components with %u cells; no exact order exists from this "
          "eye, cycles broken by centroid distance\n",
          s.cycles, s.cycle_cells);
    if (j.contains("audit"))
      std::printf(
          "audit: %llu of the %llu rays that meet the mesh see cells out of order (%llu rays cast, "
          "%llu ambiguous)\n",
          static_cast<unsigned long long>(j["audit"]["violating_rays"].get<uint64_t>()),
          static_cast<unsigned long long>(j["audit"]["rays_hit"].get<uint64_t>()),
          static_cast<unsigned long long>(j["audit"]["rays"].get<uint64_t>()),
          static_cast<unsigned long long>(j["audit"]["ambiguous_rays"].get<uint64_t>()));
  }
  return status;
}

}  // namespace

const Command& SortCommand() {
  static const Command command{
      {"sort",
       "Compute a visibility order (back to front) of the cells of a mesh for one viewpoint.",
       "MESH [--eye X,Y,Z [--target X,Y,Z --fov DEG --size WxH] | --view DIR --zoom F --azimuth "
       "DEG --elevation DEG] [--method NAME] [--grid N|adaptive] [--repeat K] [--out FILE] "
       "[--audit] [--json]",
       "Methods: xmpvo (default; exact for any acyclic mesh of convex cells), brute (exact "
       "reference,\n"
       "every facet pair compared; small meshes), mpvo (exact for convex connected meshes only),\n"
       "mpvonc (Williams' heuristic for nonconvex meshes), centroid (fast, approximate).\n"
       "Without --target the order is exact for every ray from the eye; with a camera, for the "
       "rays\n"
       "inside its frustum. Without --eye the camera frames the whole mesh (--view, default iso).\n"
       "--out writes one cell index per line (positions among the tetrahedra "
       "of\n"
       "the input file, 0-based), back to front; degenerate cells are left out. A FILE ending in\n"
       ".npy gets the same indices as a NumPy .npy array (1-D, little-endian uint32). A mesh of\n"
       "hexahedra, wedges, pyramids or prisms is split into tets on load: --out then lists those\n"
       "tets (as `convert` writes them), and --cells-out FILE the input cell of each, line by "
       "line.\n"
       "If the behind relation has a cycle, no exact order exists: the cycle is reported and the\n"
       "order is completed by centroid distance within each cycle.\n"
       "--audit checks the order with Embree rays (the pixels of the camera, or --rays N "
       "directions)\n"
       "and exits with status 3 when some ray sees cells out of order.",
       [] {
         std::vector<OptionSpec> o = ViewOptionSpecs();
         o.push_back({"method", "NAME", "centroid, mpvo, mpvonc, xmpvo (default) or brute"});
         o.push_back({"grid", "N|adaptive",
                      "boxes per side of each view-plane grid (default 20) or adaptive"});
         o.push_back({"repeat", "K", "sort K times and report the median time (default 1)"});
         o.push_back({"out", "FILE",
                      "write the order, one input cell index per line (FILE.npy: NumPy uint32)"});
         o.push_back({"cells-out", "FILE",
                      "also write the input volume cell of each line of the order (sidecar)"});
         o.push_back({"audit", "", "audit the order with Embree ray casting"});
         o.push_back({"rays", "N", "audit rays without a camera (default 100000)"});
         o.push_back({"json", "", "print one JSON object"});
         return o;
       }(),
       1, 1},
      RunSort};
  return command;
}

}  // namespace xmpvo
