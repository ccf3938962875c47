// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/frame_benchmark.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include <tbb/task_arena.h>

#include "engine/audit/order_audit.h"
#include "engine/geometry/camera_path.h"
#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/bench/bench_util.h"
#include "jobs/flythrough/job_spec.h"
#include "render/splat_renderer.h"

namespace xmpvo {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  if (!(in >> a >> b >> c)) return "unknown";
  return a + " " + b + " " + c;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Csv(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v[0], v[1], v[2]);
  return buf;
}

// Runs `command`, returns its stdout and exit status.
Result<std::string> Capture(const std::string& command, int* status) {
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return Status::Error("cannot run: " + command);
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int st = pclose(pipe);
  *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

struct Side {
  double sort_ms = std::numeric_limits<double>::infinity();
  double render_ms = std::numeric_limits<double>::infinity();
  double audit_ms = std::numeric_limits<double>::infinity();
  uint64_t fragments = 0, rays = 0, terminated = 0, skipped = 0, empty = 0;
  uint64_t violating = 0, ambiguous = 0, fallback = 0;
  double all_hits_ms = std::numeric_limits<double>::infinity();
  bool modes_agree = true;
  void Best(double sort, double render, double audit) {
    sort_ms = std::min(sort_ms, sort);
    render_ms = std::min(render_ms, render);
    audit_ms = std::min(audit_ms, audit);
  }
};

double Ratio(double base, double ours) { return ours > 0 ? base / ours : 0.0; }

}  // namespace

Result<ordered_json> RunFrameBench(const FrameBenchOptions& o, bool* input_error) {
  *input_error = true;
  if (o.frames == 0) return Status::Error("--frames: give at least 1 frame");
  if (o.frame_step == 0) return Status::Error("--frame-step: give at least 1");
  if (o.thread_counts.empty()) return Status::Error("--thread-counts: give at least one count");
  if (!o.baseline.empty() && access(o.baseline.c_str(), X_OK) != 0)
    return Status::Error("--baseline " + o.baseline +
                         ": not an executable file (give the path of an xmpvo binary)");
  Result<JobSpec> loaded = LoadJobFile(o.job_file);
  if (!loaded.ok()) return loaded.status();
  JobSpec job = std::move(loaded).value();
  LoadOptions load;
  load.reorder = job.mesh.reorder;
  Result<TetMesh> mesh = LoadMesh(job.mesh.resolved, load);
  if (!mesh.ok()) return Status::Error(o.job_file + ": mesh: " + mesh.message());
  Result<Topology> topo = BuildTopology(mesh.value());
  if (!topo.ok()) return Status::Error(o.job_file + ": mesh: " + topo.message());
  Result<RenderInputs> inputs = ResolveAgainstMesh(mesh.value(), &job);
  if (!inputs.ok()) return inputs.status();
  *input_error = false;

  // The baseline reads the transfer function from a file: the resolved one (control
  // points), which older binaries read too (they may not know colormap names).
  std::string tmp_dir;
  std::string tf_file;
  if (!o.baseline.empty()) {
    std::string pattern = (fs::temp_directory_path() / "xmpvo_frame_bench_XXXXXX").string();
    if (!mkdtemp(pattern.data())) return Status::Error("cannot create a temporary folder");
    tmp_dir = pattern;
    tf_file = tmp_dir + "/tf.json";
    if (Status w =
            WriteFileAtomic(tf_file, ResolvedJobJson(job)["render"]["transfer_function"].dump());
        !w.ok())
      return w;
  }
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      if (!dir.empty()) fs::remove_all(dir, ec);
    }
  } cleanup{tmp_dir};

  ordered_json result;
  result["machine"] =
      CpuName() + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
  result["load_before"] = LoadAverage();
  result["job"] = o.job_file;
  result["mesh"] = mesh->source;
  result["cells"] = mesh->num_tets();
  result["size"] = {job.render.width, job.render.height};
  result["baseline"] = o.baseline;
  result["repeat"] = o.repeat;
  result["audit_mode"] = job.audit.mode == AuditMode::kAllHits ? "all-hits" : "walk";
  ordered_json rows = ordered_json::array();

  Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
  if (!audit.ok()) return audit.status();
  std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh.value(), topo.value(), job.sort);
  for (uint32_t k = 0; k < o.frames && uint64_t(k) * o.frame_step < job.num_frames(); ++k) {
    const uint32_t frame = k * o.frame_step;
    const Camera camera =
        CameraAt(job.camera, frame, job.render.fov_deg, job.render.width, job.render.height);
    for (int threads : o.thread_counts) {
      tbb::task_arena arena(threads);
      Side ours, base;
      for (uint32_t r = 0; r < o.repeat; ++r) {
        // Ours, in this process.
        Status failed = Status::Ok();
        arena.execute([&] {
          View view;
          view.eye = camera.eye;
          view.camera = camera;
          Timer ts;
          const SortResult sorted = sorter->Sort(view);
          const double sort_ms = ts.ms();
          RenderSettings settings;
          settings.camera = camera;
          settings.scalar = &inputs->scalar;
          settings.transfer = &inputs->transfer;
          settings.background = job.render.background;
          RenderStats stats;
          Timer tr;
          Result<Image> image = RenderSplat(mesh.value(), sorted.order, settings, &stats);
          const double render_ms = tr.ms();
          if (!image.ok()) {
            failed = image.status();
            return;
          }
          AuditRays rays = AuditRays::ForCamera(camera);
          rays.mode = job.audit.mode;
          Result<AuditResult> a = audit->Run(sorted.order, rays);
          if (!a.ok()) {
            failed = a.status();
            return;
          }
          // The all-hits cross-check on the same frame: its time, and its verdicts.
          rays.mode = job.audit.mode == AuditMode::kWalk ? AuditMode::kAllHits : AuditMode::kWalk;
          Result<AuditResult> b = audit->Run(sorted.order, rays);
          if (!b.ok()) {
            failed = b.status();
            return;
          }
          const AuditResult& all = job.audit.mode == AuditMode::kWalk ? b.value() : a.value();
          ours.all_hits_ms = std::min(ours.all_hits_ms, all.audit_ms);
          ours.modes_agree = ours.modes_agree && a->violating_rays == b->violating_rays &&
                             a->violating_pairs == b->violating_pairs &&
                             a->ambiguous_rays == b->ambiguous_rays && a->rays_hit == b->rays_hit &&
                             a->missing_cells == b->missing_cells;
          ours.Best(sort_ms, render_ms, a->audit_ms);
          ours.fragments = stats.cell_fragments;
          ours.terminated = stats.terminated_pixels;
          ours.skipped = stats.skipped_fragments;
          ours.empty = stats.empty_cells;
          ours.rays = a->rays;
          ours.violating = a->violating_rays;
          ours.ambiguous = a->ambiguous_rays;
          ours.fallback = a->fallback_rays;
        });
        if (!failed.ok())
          return Status::Error("frame " + std::to_string(frame) + ": " + failed.message());
        if (o.progress)
          std::fprintf(stderr,
                       "frame %u, %d thread(s), run %u: ours sort %.1f render %.1f audit %.1f ms\n",
                       frame, threads, r, ours.sort_ms, ours.render_ms, ours.audit_ms);
        if (o.baseline.empty()) continue;
        // The baseline, through its CLI, right after.
        char size[64];
        std::snprintf(size, sizeof size, "%ux%u", camera.width, camera.height);
        char bg[160];
        std::snprintf(bg, sizeof bg, "%.9g,%.9g,%.9g,%.9g", job.render.background[0],
                      job.render.background[1], job.render.background[2], job.render.background[3]);
        char fov[64];
        std::snprintf(fov, sizeof fov, "%.17g", camera.fov_deg);
        const std::string command =
            Quote(o.baseline) + " render " + Quote(job.mesh.resolved) + " --eye " +
            Csv(camera.eye) + " --target " + Csv(camera.target) + " --up " + Csv(camera.up) +
            " --fov " + fov + " --size " + size + " --method " + SortMethodName(job.sort.method) +
            " --field " + Quote(inputs->scalar.name) + " --tf " + Quote(tf_file) +
            " --background " + bg + " --out " + Quote(tmp_dir + "/frame.exr") +
            " --audit --json --threads " + std::to_string(threads) + " 2>&1";
        int status = 0;
        Result<std::string> out = Capture(command, &status);
        if (!out.ok()) return out.status();
        nlohmann::json j = nlohmann::json::parse(out.value(), nullptr, false);
        if (j.is_discarded() || !j.contains("render_ms") || !j.contains("audit") ||
            !j["audit"].is_object())
          return Status::Error("--baseline " + o.baseline + " (exit " + std::to_string(status) +
                               ") printed no render JSON with an audit for frame " +
                               std::to_string(frame) + ": " + out->substr(0, 400) +
                               "\n(command: " + command + ")");
        base.Best(j.value("sort_ms", 0.0), j.value("render_ms", 0.0),
                  j["audit"].value("audit_ms", 0.0));
        base.fragments = j.value("cell_fragments", uint64_t(0));
        base.rays = j["audit"].value("rays", uint64_t(0));
        base.violating = j["audit"].value("violating_rays", uint64_t(0));
        base.ambiguous = j["audit"].value("ambiguous_rays", uint64_t(0));
        if (o.progress)
          std::fprintf(stderr,
                       "frame %u, %d thread(s), run %u: base sort %.1f render %.1f audit %.1f ms\n",
                       frame, threads, r, base.sort_ms, base.render_ms, base.audit_ms);
      }
      ordered_json row;
      row["frame"] = frame;
      row["threads"] = threads;
      row["sort_ms"] = ours.sort_ms;
      row["render_ms"] = ours.render_ms;
      row["audit_ms"] = ours.audit_ms;
      row["fragments"] = ours.fragments;
      row["ns_per_fragment"] = ours.fragments ? ours.render_ms * 1e6 / double(ours.fragments) : 0.0;
      row["rays"] = ours.rays;
      row["ns_per_ray"] = ours.rays ? ours.audit_ms * 1e6 / double(ours.rays) : 0.0;
      row["terminated_pixels"] = ours.terminated;
      row["skipped_fragments"] = ours.skipped;
      row["empty_cells"] = ours.empty;
      row["violating_rays"] = ours.violating;
      row["ambiguous_rays"] = ours.ambiguous;
      row["fallback_rays"] = ours.fallback;
      row["audit_all_hits_ms"] = ours.all_hits_ms;
      row["x_walk"] = Ratio(ours.all_hits_ms, ours.audit_ms);
      row["modes_agree"] = ours.modes_agree;
      if (!o.baseline.empty()) {
        row["base_sort_ms"] = base.sort_ms;
        row["base_render_ms"] = base.render_ms;
        row["base_audit_ms"] = base.audit_ms;
        row["base_fragments"] = base.fragments;
        row["base_violating_rays"] = base.violating;
        row["base_ambiguous_rays"] = base.ambiguous;
        row["x_sort"] = Ratio(base.sort_ms, ours.sort_ms);
        row["x_render"] = Ratio(base.render_ms, ours.render_ms);
        row["x_audit"] = Ratio(base.audit_ms, ours.audit_ms);
        row["same_verdicts"] = base.rays == ours.rays && base.violating == ours.violating &&
                               base.ambiguous == ours.ambiguous;
      }
      rows.push_back(row);
    }
  }
  result["load_after"] = LoadAverage();
  result["rows"] = rows;
  ordered_json summary = ordered_json::array();
  if (!o.baseline.empty())
    for (int threads : o.thread_counts) {
      std::vector<double> xs, xr, xa;
      for (const auto& row : rows)
        if (row["threads"] == threads) {
          xs.push_back(row["x_sort"].get<double>());
          xr.push_back(row["x_render"].get<double>());
          xa.push_back(row["x_audit"].get<double>());
        }
      summary.push_back({{"threads", threads},
                         {"median_x_sort", Median(xs)},
                         {"median_x_render", Median(xr)},
                         {"median_x_audit", Median(xa)}});
    }
  result["summary"] = summary;
  return result;
}

std::string FrameBenchTable(const ordered_json& r) {
  std::ostringstream t;
  const bool base = !r["baseline"].get<std::string>().empty();
  char line[512];
  t << "# xmpvo bench --frames: " << r["job"].get<std::string>() << " ("
    << r["mesh"].get<std::string>() << ", " << r["cells"] << " cells, " << r["size"][0] << "x"
    << r["size"][1] << "), best of " << r["repeat"] << ", audit mode "
    << r["audit_mode"].get<std::string>() << "\n# " << r["machine"].get<std::string>()
    << "; load average " << r["load_before"].get<std::string>() << " before, "
    << r["load_after"].get<std::string>() << " after\n";
  if (base) t << "# baseline: " << r["baseline"].get<std::string>() << " (x_* = baseline / ours)\n";
  std::snprintf(line, sizeof line, "%5s %3s %8s %9s %9s %9s %6s %7s %7s %10s %9s %9s %7s %7s",
                "frame", "thr", "sort_ms", "render_ms", "audit_ms", "allhit_ms", "x_walk",
                "ns/frag", "ns/ray", "fragments", "term_px", "skip_frag", "empty", "viol");
  t << line;
  if (base) {
    std::snprintf(line, sizeof line, " %9s %9s %9s %7s %8s %7s %5s", "b_sort", "b_render",
                  "b_audit", "x_sort", "x_render", "x_audit", "same");
    t << line;
  }
  t << "\n";
  for (const auto& row : r["rows"]) {
    std::snprintf(
        line, sizeof line,
        "%5u %3d %8.2f %9.1f %9.1f %9.1f %5.2f%s %7.1f %7.1f %10llu %9llu %9llu %7llu %7llu",
        row["frame"].get<unsigned>(), row["threads"].get<int>(), row["sort_ms"].get<double>(),
        row["render_ms"].get<double>(), row["audit_ms"].get<double>(),
        row["audit_all_hits_ms"].get<double>(), row["x_walk"].get<double>(),
        row["modes_agree"].get<bool>() ? " " : "!", row["ns_per_fragment"].get<double>(),
        row["ns_per_ray"].get<double>(), (unsigned long long)row["fragments"].get<uint64_t>(),
        (unsigned long long)row["terminated_pixels"].get<uint64_t>(),
        (unsigned long long)row["skipped_fragments"].get<uint64_t>(),
        (unsigned long long)row["empty_cells"].get<uint64_t>(),
        (unsigned long long)row["violating_rays"].get<uint64_t>());
    t << line;
    if (base) {
      std::snprintf(line, sizeof line, " %9.2f %9.1f %9.1f %7.2f %8.2f %7.2f %5s",
                    row["base_sort_ms"].get<double>(), row["base_render_ms"].get<double>(),
                    row["base_audit_ms"].get<double>(), row["x_sort"].get<double>(),
                    row["x_render"].get<double>(), row["x_audit"].get<double>(),
                    row["same_verdicts"].get<bool>() ? "yes" : "NO");
      t << line;
    }
    t << "\n";
  }
  for (const auto& s : r["summary"]) {
    std::snprintf(line, sizeof line,
                  "# %d thread(s): median x_sort %.2f, x_render %.2f, x_audit %.2f\n",
                  s["threads"].get<int>(), s["median_x_sort"].get<double>(),
                  s["median_x_render"].get<double>(), s["median_x_audit"].get<double>());
    t << line;
  }
  return t.str();
}

}  // namespace xmpvo
