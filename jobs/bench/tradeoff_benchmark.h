// SPDX-License-Identifier: Apache-2.0
// The trade-off bench (`xmpvo bench JOB.json`): speed against accuracy for every sorting
// method, on a list of meshes, over the views of an orbit.
//
// For each (mesh, method, view) it measures
//   sort_ms          the median of `repeats` sorts for the view's camera (after one
//                    untimed warm-up sort per method and mesh); the methods take turns
//                    within each repeat, so load changes on a shared machine hit them all
//                    alike (vtk runs in its own process, xmpvo_vtk_bench, before them);
//   violating share  the share of the camera's pixel rays that meet the mesh and see two
//                    cells out of order (OrderAudit, one ray per pixel centre);
//   rmse             of the splat image of the order (RenderSplat) against the truth for the
//                    same camera and the mesh's default scalar (ResolveScalar(mesh, "")),
//                    over all RGBA channels of all pixels, premultiplied, in [0, 1]; the
//                    truth (TradeoffTruth) is the reference ray caster (ReferenceRenderer,
//                    its own integration) or, where that is too slow, the splat of the exact
//                    xmpvo-g20 order; per transfer function of the job (default
//                    DefaultTradeoffTransferFunctions: translucent to near-opaque), with
//                    share_above, the share of the covered pixels (the splat's fragments)
//                    with some channel more than 1/255 from the reference; `rmse` alone is
//                    the first transfer function's;
//   render_ms        the splat render of the order with the first transfer function, so
//                    that sort_ms + render_ms is the time per frame.
// and writes (atomically, into the output folder):
//   tradeoff_rows.csv                   one row per (mesh, method, view);
//   tradeoff_summary.csv                per (mesh, method): median sort_ms over all views and
//                                       repeats with its min and max, the ratio of the
//                                       median to centroid's, mean violating share, mean RMSE;
//   tradeoff_time_vs_violations.svg     time per frame (log) against violating share;
//   tradeoff_time_vs_rmse.svg           time per frame (log) against RMSE;
//   tradeoff_accuracy_NAME.svg          per transfer function NAME: sort + render time per
//                                       frame (log) against the share of covered pixels off
//                                       by more than 1/255;
//   tradeoff_table.md                   the summary as the README's markdown table;
// and prints the summary table. With a `stability` section it also runs the stability
// suite (jobs/bench/stability_suite.h) and writes stability.md and stability.csv.
//
// Job file keys (unknown keys, wrong types and bad values are errors naming the JSON path):
//   description   string
//   meshes        [string]: builtin: specs, or files relative to the job file's folder
//   methods       [string]: see ParseBenchMethod (default: every method but vtk)
//   brute_limit   brute runs only on meshes with at most this many non-hull facets (6000)
//   views         {count (8), width (160), height (120), fov (45, vertical degrees),
//                  radius (1.4, x the bounding-box diagonal), elevation (20 degrees)}:
//                  an orbit around the bounding-box centre (engine/geometry/camera_path.h), up +z
//   repeats       sorts per view (3)
//   threads       0 = all cores (default)
//   rmse          render and compare images (true)
//   truth         what the images are compared with: "reference" (default) or "xmpvo"
//                 (TradeoffTruth)
//   reference_limit  meshes with more cells use the "xmpvo" truth (default: no limit)
//   transfer_functions [{name, transfer_function}]: what the images are rendered with, a
//                 transfer function as in a flythrough job (object or colour-map name);
//                 default DefaultTradeoffTransferFunctions()
//   vtk_bench     path of xmpvo_vtk_bench for the "vtk" method (default: beside xmpvo)
//   output        {folder}: default "out/<job file name without .json>", from the
//                 current folder
//   stability     {cases ([names], default all), methods ([string]), width (96),
//                  height (72), sphere_rays (20000), shared_meshes (folder of torus.vtk,
//                  relative to the job file; default ../shared/meshes from the current
//                  folder), brute_limit (20000)}
// A job needs `meshes`, `stability` or both.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/util/status.h"
#include "jobs/bench/bench_method.h"
#include "jobs/bench/stability_suite.h"
#include "render/transfer_function.h"

namespace xmpvo {

struct TradeoffViews {
  uint32_t count = 8;
  uint32_t width = 160, height = 120;
  double fov_deg = 45;
  double radius = 1.4;  // x the bounding-box diagonal
  double elevation_deg = 20;
};

struct TradeoffTransferFunction {
  std::string name;
  TransferFunctionSpec spec;
};
// All turbo (its colour changes fast with the scalar, so neighbouring cells differ and their
// order can show): translucent (constant opacity 0.3), iso (opacity peaks, the default job's),
// opaque (opacity ramp 0.6 to 0.99): from a deep translucent medium to the front cells
// deciding the pixel. (The default blue-to-red ramp hid every ordering error: 0 pixels.)
std::vector<TradeoffTransferFunction> DefaultTradeoffTransferFunctions();

// The image every order's splat is compared with. kReference: the Embree reference ray
// caster with its own adaptive integration (independent of every order and of the splat's
// integration; estimated error <= 1e-8 per fragment and channel). kXmpvo: the splat of the
// exact xmpvo-g20 order, far faster than the reference (docs/design-notes.md); it differs
// from the reference by at most kSplatTolerance (3e-5) per channel, tested in
// tests/splat_renderer_test.cpp, far below the 1/255 the pixel shares count, so the shares
// stay right; only the RMSE of the exact methods reads 0 instead of their ~1e-7.
enum class TradeoffTruth { kReference, kXmpvo };
const char* TruthName(TradeoffTruth truth);  // "reference", "xmpvo"
// One sentence for the outputs: what the truth is and its bound against the exact image.
std::string TruthDescription(TradeoffTruth truth);

struct TradeoffJob {
  std::string job_file, job_dir;
  std::string description;
  std::vector<std::string> meshes;           // as written
  std::vector<std::string> meshes_resolved;  // files taken from the job file's folder
  std::vector<BenchMethod> methods = DefaultBenchMethods();
  uint32_t brute_limit = 6000;
  TradeoffViews views;
  uint32_t repeats = 3;
  uint32_t threads = 0;
  bool rmse = true;
  TradeoffTruth truth = TradeoffTruth::kReference;
  uint32_t reference_limit = UINT32_MAX;  // cells; above it the truth is kXmpvo
  std::vector<TradeoffTransferFunction> transfer_functions = DefaultTradeoffTransferFunctions();
  std::string vtk_bench;  // "" = beside the running executable
  std::string output_folder;
  std::optional<StabilityOptions> stability;
};

// The truth for a mesh of `cells` cells under `job` (truth, reference_limit).
TradeoffTruth TruthFor(const TradeoffJob& job, uint32_t cells);

Result<TradeoffJob> ParseTradeoffJob(const std::string& text, const std::string& job_file);
Result<TradeoffJob> LoadTradeoffJob(const std::string& job_file);

struct TradeoffRow {
  std::string mesh, method;
  std::string truth;  // TruthName of what the images were compared with; "" not rendered
  uint32_t cells = 0, view = 0;
  double eye[3] = {0, 0, 0};
  double sort_ms = 0, sort_ms_min = 0, sort_ms_max = 0;
  uint64_t rays = 0, rays_hit = 0, violating_rays = 0, ambiguous_rays = 0;
  double rmse = -1, max_abs_error = -1;         // -1: not rendered
  double render_ms = -1;                        // -1: not rendered
  std::vector<double> tf_rmse, tf_share_above;  // per transfer function of the job
  uint32_t cycles = 0;
  uint64_t undecided_pairs = 0, boundary_arcs = 0;
  uint32_t skipped_cells = 0;
  std::vector<double> samples;  // every timed sort, for the summary
  double violating_share() const {
    return rays_hit ? double(violating_rays) / double(rays_hit) : 0;
  }
};

struct TradeoffSummary {
  std::string mesh, method;
  std::string truth;  // the rows' truth
  uint32_t cells = 0, views = 0;
  double sort_ms = 0, sort_ms_min = 0, sort_ms_max = 0;  // over every view and repeat
  double ratio_to_centroid = 0;                          // 0 when centroid did not run
  double violating_share = 0;                            // mean over views
  double rmse = -1;                                      // mean over views; -1: none
  double render_ms = -1;                                 // median over views; -1: none
  std::vector<double> tf_rmse, tf_share_above;           // means over views, per tf
  uint64_t violating_rays = 0, rays_hit = 0;
  uint32_t cycle_views = 0;  // views where the sort reported a cycle
};

struct TradeoffResult {
  std::vector<TradeoffRow> rows;
  std::vector<TradeoffSummary> summary;
  std::vector<std::string> notes;     // e.g. brute or vtk skipped, and why
  std::string truth;                  // TruthDescription of each truth used, "; " between
  std::vector<std::string> tf_names;  // the transfer functions of tf_rmse and tf_share_above
  std::string machine;                // CPU, cores, load average at the start
  double total_s = 0;
};

// Runs the trade-off part of `job` (its meshes); prints one progress line per mesh to
// stderr unless `quiet`. Fails on a mesh that cannot be loaded (`input_error` set: bad
// input) or an internal error (an audit or a render that fails).
Result<TradeoffResult> RunTradeoffBench(const TradeoffJob& job, bool quiet,
                                        bool* input_error = nullptr);

std::vector<TradeoffSummary> SummarizeTradeoff(const std::vector<TradeoffRow>& rows);
// `tf_names`: the per-transfer-function columns (TradeoffResult::tf_names).
std::string TradeoffRowsCsv(const std::vector<TradeoffRow>& rows,
                            const std::vector<std::string>& tf_names = {});
std::string TradeoffSummaryCsv(const std::vector<TradeoffSummary>& summary,
                               const std::vector<std::string>& tf_names = {});
std::string TradeoffTable(const TradeoffResult& result);  // markdown, one row per method
// The README's table (tradeoff_table.md): one row per mesh; centroid against xmpvo-g20 (or
// the first xmpvo method), sort and frame times, violating rays per method, and per transfer
// function the share of covered pixels off by more than 1/255.
std::string TradeoffReadmeTable(const TradeoffResult& result);
// The two charts: y = violating share (`rmse` false) or image RMSE.
std::string TradeoffChart(const TradeoffResult& result, bool rmse);
// For transfer function `tf` (index into tf_names): sort + render time per frame against
// the share of covered pixels off by more than 1/255, one panel per mesh.
std::string TradeoffAccuracyChart(const TradeoffResult& result, size_t tf);

// Writes the files named above into `folder` (created if missing), each atomically.
Status WriteTradeoffOutputs(const TradeoffResult& result, const std::string& folder);

}  // namespace xmpvo
