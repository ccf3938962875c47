// SPDX-License-Identifier: Apache-2.0
// `xmpvo bench`: sorting speed per method, mesh and thread count (the option mode), or a
// benchmark job (`xmpvo bench JOB.json`: the speed/accuracy trade-off chart and the
// stability suite, jobs/bench/tradeoff_benchmark.h). It prints numbers; the tests assert behaviour.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/boundary_arcs.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/bench/bench_util.h"
#include "jobs/bench/frame_benchmark.h"
#include "jobs/bench/path_benchmark.h"
#include "jobs/bench/stability_suite.h"
#include "jobs/bench/tradeoff_benchmark.h"
#include "jobs/cli/commands.h"

namespace xmpvo {

namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ';'))
    if (!item.empty()) out.push_back(item);
  return out;
}

int RunBenchJob(const Args& args) {
  for (const char* option : {"meshes", "methods", "thread-counts", "views", "repeat", "brute-limit",
                             "json-out", "frames", "job", "baseline"})
    if (args.Has(option))
      return BadInput(std::string("--") + option +
                      " belongs to the option mode; a job file sets its own meshes, methods "
                      "and views (drop the option or the job file)");
  const std::string& job_file = args.positional()[0];
  Result<TradeoffJob> job = LoadTradeoffJob(job_file);
  if (!job.ok()) return BadInput(job.message());
  if (args.Has("out")) job->output_folder = args.Get("out");
  if (args.Has("threads")) {
    Result<int64_t> t = args.GetInt("threads", 0, 0, 4096);
    if (t.ok()) job->threads = uint32_t(t.value());
  }
  const bool quiet = args.Has("quiet");
  // Refuse an unusable output folder before minutes of work, not after.
  std::error_code ec;
  std::filesystem::create_directories(job->output_folder, ec);
  if (ec || !std::filesystem::is_directory(job->output_folder, ec))
    return BadInput("output folder " + job->output_folder + " cannot be created (" + ec.message() +
                    "); set output.folder in " + job_file + " or --out");
  if (!job->description.empty()) std::printf("# %s\n", job->description.c_str());

  int status = kExitOk;
  if (!job->meshes.empty()) {
    bool input_error = false;
    Result<TradeoffResult> result = RunTradeoffBench(job.value(), quiet, &input_error);
    if (!result.ok()) {
      if (input_error) return BadInput(result.message());
      std::fprintf(stderr, "xmpvo: error: %s\n", result.message().c_str());
      return kExitInternal;
    }
    std::printf("# trade-off: %s\n\n%s\n", result->machine.c_str(),
                TradeoffTable(result.value()).c_str());
    for (const std::string& note : result->notes) std::printf("note: %s\n", note.c_str());
    if (Status w = WriteTradeoffOutputs(result.value(), job->output_folder); !w.ok())
      return BadInput(w.message());
    std::printf(
        "wrote tradeoff_rows.csv, tradeoff_summary.csv, tradeoff_table.md, "
        "tradeoff_time_vs_violations.svg, tradeoff_time_vs_rmse.svg and "
        "tradeoff_accuracy_*.svg to %s (%.0f s)\n",
        job->output_folder.c_str(), result->total_s);
  }
  if (job->stability) {
    StabilityOptions options = *job->stability;
    options.progress = !quiet;
    std::unique_ptr<tbb::task_arena> arena =
        job->threads ? std::make_unique<tbb::task_arena>(int(job->threads))
                     : std::make_unique<tbb::task_arena>();
    Result<StabilityReport> report = Status::Error("not run");
    arena->execute([&] { report = RunStabilitySuite(options); });
    if (!report.ok()) {
      std::fprintf(stderr, "xmpvo: error: %s\n", report.message().c_str());
      return kExitInternal;
    }
    const std::string table = StabilityMarkdown(report.value());
    std::printf("\n# stability (%.1f s)\n\n%s", report->total_ms / 1000, table.c_str());
    const std::filesystem::path folder(job->output_folder);
    if (Status w = WriteFileAtomic((folder / "stability.md").string(), table); !w.ok())
      return BadInput(w.message());
    if (Status w =
            WriteFileAtomic((folder / "stability.csv").string(), StabilityCsv(report.value()));
        !w.ok())
      return BadInput(w.message());
    std::printf("wrote stability.md and stability.csv to %s\n", job->output_folder.c_str());
    const std::vector<std::string> broken = StabilityContractViolations(report.value());
    for (const std::string& b : broken) std::fprintf(stderr, "xmpvo: STABILITY: %s\n", b.c_str());
    if (!broken.empty()) status = kExitViolations;
  }
  return status;
}

// `xmpvo bench --frames N`: per frame of a flythrough job, ours against --baseline.
int RunFrameBenchCommand(const Args& args, const std::vector<int>& thread_counts) {
  for (const char* option : {"meshes", "methods", "views", "brute-limit", "path", "path-audit"})
    if (args.Has(option))
      return BadInput(std::string("--") + option +
                      " belongs to the option mode, not to --frames (which times a job's frames)");
  FrameBenchOptions o;
  Result<int64_t> frames = args.GetInt("frames", 3, 1, 100000);
  if (!frames.ok()) return BadInput(frames.message());
  Result<int64_t> repeat = args.GetInt("repeat", 3, 1, 1000);
  if (!repeat.ok()) return BadInput(repeat.message());
  Result<int64_t> step = args.GetInt("frame-step", 1, 1, 100000);
  if (!step.ok()) return BadInput(step.message());
  o.frames = uint32_t(frames.value());
  o.frame_step = uint32_t(step.value());
  o.repeat = uint32_t(repeat.value());
  o.job_file = args.Get("job", o.job_file);
  o.baseline = args.Get("baseline", "");
  if (args.Has("baseline") && o.baseline.empty())
    return BadInput("--baseline: give the path of an xmpvo binary");
  o.thread_counts = thread_counts;
  o.progress = !args.Has("quiet");
  if (args.Has("json-out")) {
    const std::filesystem::path dir = std::filesystem::path(args.Get("json-out")).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      return BadInput("--json-out " + args.Get("json-out") + ": folder " + dir.string() +
                      " does not exist");
  }
  bool input_error = false;
  Result<nlohmann::ordered_json> r = RunFrameBench(o, &input_error);
  if (!r.ok()) {
    if (input_error) return BadInput(r.message());
    std::fprintf(stderr, "xmpvo: error: %s\n", r.message().c_str());
    return kExitInternal;
  }
  std::printf("%s", FrameBenchTable(r.value()).c_str());
  if (args.Has("json-out"))
    if (Status w = WriteFileAtomic(args.Get("json-out"), r->dump(2) + "\n"); !w.ok())
      return BadInput(w.message());
  return kExitOk;
}

int RunBench(const Args& args) {
  if (!args.positional().empty()) return RunBenchJob(args);
  for (const char* option : {"job", "baseline", "frame-step"})
    if (args.Has(option) && !args.Has("frames"))
      return BadInput(std::string("--") + option + " belongs to the frame mode: add --frames N");
  for (const char* option : {"out", "quiet"})
    if (args.Has(option) && !(args.Has("frames") && std::string(option) == "quiet"))
      return BadInput(std::string("--") + option + " needs a job file: xmpvo bench JOB.json --" +
                      option);
  const std::string default_meshes =
      "builtin:box,cells=10000;builtin:box,cells=100000;builtin:box,cells=1000000;"
      "builtin:cheese,cells=10000;builtin:cheese,cells=100000;builtin:cheese,cells=1000000;"
      "../shared/meshes/spx.inp;../shared/meshes/t5_voids_50k.msh;../shared/meshes/trafo_h0.35.msh;"
      "../shared/meshes/hinge.node;../shared/meshes/manyholes_h0.2.msh";
  const std::vector<std::string> meshes = SplitList(args.Get("meshes", default_meshes));
  std::vector<SortParams> methods;
  for (const std::string& name :
       SplitList(args.Get("methods", "centroid;mpvo;mpvonc;xmpvo;xmpvo-adaptive;brute"))) {
    SortParams p;
    std::string base = name;
    if (name == "xmpvo-adaptive") base = "xmpvo", p.adaptive = true;
    Result<SortMethod> m = ParseSortMethod(base);
    if (!m.ok()) return BadInput("--methods: " + m.message() + " (or xmpvo-adaptive)");
    p.method = m.value();
    methods.push_back(p);
  }
  Result<int64_t> views = args.GetInt("views", 4, 1, 1000),
                  repeat = args.GetInt("repeat", 3, 1, 1000);
  if (!views.ok()) return BadInput(views.message());
  if (!repeat.ok()) return BadInput(repeat.message());
  Result<int64_t> brute_limit = args.GetInt("brute-limit", 6000, 0, 1000000000);
  if (!brute_limit.ok()) return BadInput(brute_limit.message());
  std::vector<int> thread_counts;
  for (const std::string& t : SplitList(args.Get("thread-counts", "1;2"))) {
    const int n = std::atoi(t.c_str());
    if (n < 1 || n > 4096)
      return BadInput("--thread-counts: expected counts like '1;2', found '" + t + "'");
    thread_counts.push_back(n);
  }
  if (args.Has("frames")) return RunFrameBenchCommand(args, thread_counts);

  if (args.Has("path")) {
    Result<int64_t> frames = args.GetInt("path", 96, 2, 100000);
    if (!frames.ok()) return BadInput(frames.message());
    PathBenchOptions path;
    path.meshes = SplitList(args.Get("meshes", "builtin:cheese,cells=1000000"));
    path.thread_counts = thread_counts;
    path.frames = int(frames.value());
    path.audit = args.Has("path-audit");
    Result<nlohmann::ordered_json> rows = RunPathBench(path);
    if (!rows.ok()) return BadInput(rows.message());
    if (args.Has("json-out"))
      if (Status w = WriteFileAtomic(args.Get("json-out"), rows->dump(2) + "\n"); !w.ok())
        return BadInput(w.message());
    return kExitOk;
  }
  if (args.Has("json-out")) {
    // Refuse an unwritable destination before minutes of timing, not after.
    const std::filesystem::path dir = std::filesystem::path(args.Get("json-out")).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      return BadInput("--json-out " + args.Get("json-out") + ": folder " + dir.string() +
                      " does not exist");
  }
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  std::printf(
      "# xmpvo bench on %s, %u hardware threads; sort_ms = median over %lld views x %lld repeats\n",
      CpuName().c_str(), std::thread::hardware_concurrency(), static_cast<long long>(views.value()),
      static_cast<long long>(repeat.value()));
  std::printf("%-40s %9s %3s %-15s %9s %8s %9s %9s %9s %9s %9s\n", "mesh", "cells", "thr", "method",
              "sort_ms", "x_centr", "faces_ms", "bound_ms", "trav_ms", "b_arcs", "b_alone");
  for (const std::string& spec : meshes) {
    Result<TetMesh> mesh = LoadMesh(spec);
    if (!mesh.ok()) return BadInput(mesh.message());
    Result<Topology> topo = BuildTopology(mesh.value());
    if (!topo.ok()) return BadInput(topo.message());
    const uint32_t nonhull = topo->num_boundary_facets() - topo->num_hull_facets;
    const std::vector<Vec3> eyes = OrbitEyes(mesh.value(), int(views.value()));
    for (int threads : thread_counts) {
      tbb::task_arena arena(threads);
      double centroid_ms = 0;
      for (const SortParams& params : methods) {
        if (params.method == SortMethod::kBrute && nonhull > brute_limit.value()) continue;
        std::vector<double> total, faces, boundary, traverse, alone;
        uint64_t arcs = 0;
        // The boundary phase of xmpvo on its own (inside a sort it shares the cores with
        // the face classification and the traversal's first part): its thread scaling.
        const bool grid_method = params.method == SortMethod::kXmpvo && nonhull > 0;
        arena.execute([&] {
          std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh.value(), topo.value(), params);
          std::optional<BoundaryArcFinder> finder;
          if (grid_method) finder.emplace(mesh.value(), topo.value());
          for (const Vec3& eye : eyes)
            for (int64_t r = 0; r < repeat.value(); ++r) {
              View view;
              view.eye = eye;
              SortResult res = sorter->Sort(view);
              total.push_back(res.stats.sort_ms);
              faces.push_back(res.stats.faces_ms);
              boundary.push_back(res.stats.boundary_ms);
              traverse.push_back(res.stats.traverse_ms);
              arcs = res.stats.boundary_arcs;
              if (finder) {
                Timer t;
                std::vector<int8_t> facing;
                std::vector<std::pair<uint32_t, uint32_t>> found;
                SortStats stats;
                finder->Facing(eye, facing);
                finder->Find(view, facing,
                             params.adaptive ? PairSearch::kAdaptive : PairSearch::kGrid,
                             params.grid, found, stats, params.box_limit);
                alone.push_back(t.ms());
              }
            }
        });
        const double ms = Median(total);
        if (params.method == SortMethod::kCentroid) centroid_ms = ms;
        const std::string name =
            std::string(SortMethodName(params.method)) + (params.adaptive ? "-adaptive" : "");
        std::printf("%-40s %9u %3d %-15s %9.2f %8.2f %9.2f %9.2f %9.2f %9llu %9.2f\n", spec.c_str(),
                    mesh->num_tets(), threads, name.c_str(), ms,
                    centroid_ms > 0 ? ms / centroid_ms : 0.0, Median(faces), Median(boundary),
                    Median(traverse), static_cast<unsigned long long>(arcs),
                    alone.empty() ? 0.0 : Median(alone));
        std::fflush(stdout);
        rows.push_back({{"mesh", spec},
                        {"cells", mesh->num_tets()},
                        {"threads", threads},
                        {"method", name},
                        {"sort_ms", ms},
                        {"faces_ms", Median(faces)},
                        {"boundary_ms", Median(boundary)},
                        {"traverse_ms", Median(traverse)},
                        {"boundary_alone_ms", alone.empty() ? 0.0 : Median(alone)},
                        {"boundary_arcs", arcs}});
      }
    }
  }
  if (args.Has("json-out")) {
    if (Status w = WriteFileAtomic(args.Get("json-out"), rows.dump(2) + "\n"); !w.ok())
      return BadInput(w.message());
  }
  return kExitOk;
}

}  // namespace

const Command& BenchCommand() {
  static const Command command{
      {"bench",
       "Time every sorting method on meshes, views and thread counts, or run a benchmark job.",
       "[JOB.json [--out DIR] [--quiet]] | [--meshes 'A;B;...'] [--methods 'centroid;xmpvo;...'] "
       "[--thread-counts '1;2'] [--views N] [--repeat K] | --path N [--meshes LIST] "
       "[--path-audit] | --frames N [--frame-step S] [--job FILE.json] [--baseline BINARY] "
       "[--thread-counts '1;2'] "
       "[--repeat K] [--json-out FILE]",
       "With JOB.json (e.g. configs/tradeoff.json, configs/stability.json): the speed/accuracy\n"
       "trade-off (per mesh, method and orbit view: sort_ms, the share of pixel rays that see\n"
       "cells out of order, the image RMSE against the reference ray caster; CSV files and two\n"
       "SVG charts in the job's output folder) and/or the stability suite (exact / reported /\n"
       "failed per case and method, as a markdown table; exit 3 when an exact method fails\n"
       "silently). The keys are documented in jobs/bench/tradeoff_benchmark.h and the README.\n\n"
       "Without a job file, the option mode. Default meshes: builtin box and cheese at 10k, 100k "
       "and 1M cells and the real meshes in\n"
       "../shared/meshes (run from the project root). Views are eyes on a circle around the mesh.\n"
       "Columns: median sort_ms, its ratio to centroid at the same thread count, and the phases\n"
       "(MPVO face classification, boundary-facet comparisons, topological sort; within a sort\n"
       "they overlap), the boundary arcs, and for xmpvo b_alone: the boundary phase timed on its\n"
       "own, which shows its thread scaling.\n"
       "brute runs only on meshes with at most --brute-limit non-hull boundary facets.\n\n"
       "--frames N: the frame mode. N frames of a flythrough job (--job, default\n"
       "configs/default.json; frames 0, S, 2S, ... with --frame-step S), each sorted,\n"
       "rendered and audited (every pixel; also in the all-hits mode, x_walk = all-hits /\n"
       "walk) at each thread count, best of --repeat runs: sort, render and audit ms, ns per\n"
       "cell fragment and per audited ray, fragments, terminated pixels, skipped fragments,\n"
       "empty cells. With --baseline BINARY (an older xmpvo) the same frames also run through\n"
       "that binary's `render --audit --json`, interleaved with ours, and the table adds its\n"
       "times and the ratios baseline / ours, with the load average before and after.",
       {{"meshes", "LIST", "';'-separated mesh files or builtin: scenes"},
        {"methods", "LIST",
         "';'-separated methods (centroid mpvo mpvonc xmpvo xmpvo-adaptive brute)"},
        {"thread-counts", "LIST", "';'-separated thread counts (default '1;2')"},
        {"views", "N", "eyes per mesh (default 4)"},
        {"repeat", "K", "sorts per eye (default 3); with --frames: runs per frame, best kept"},
        {"brute-limit", "N", "largest non-hull facet count brute is run on (default 6000)"},
        {"json-out", "FILE", "also write the rows as JSON"},
        {"path", "N",
         "sorting along a path of N frames instead: centroid, xmpvo scratch and coherent per "
         "frame with their phases, and the three methods' orders-only jobs (frames/s, sort and "
         "wall ms per frame; default mesh builtin:cheese,cells=1000000; tools/path_bench.sh adds the Gmsh 1M mesh)"},
        {"path-audit", "", "with --path: audit every frame of the scratch orders-only job"},
        {"out", "DIR", "job mode: the output folder (instead of the job's output.folder)"},
        {"quiet", "", "job mode and --frames: no progress lines on stderr"},
        {"frames", "N", "the frame mode: time N frames of --job"},
        {"job", "FILE", "with --frames: the flythrough job (default configs/default.json)"},
        {"frame-step", "S", "with --frames: frames 0, S, 2S, ... (default 1)"},
        {"baseline", "BINARY", "with --frames: also run these frames with an older xmpvo"}},
       0,
       1},
      RunBench};
  return command;
}

}  // namespace xmpvo
