// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/path_benchmark.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <numeric>

#include <tbb/task_arena.h>

#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"
#include "jobs/flythrough/flythrough.h"
#include "jobs/flythrough/job_spec.h"

namespace xmpvo {

namespace {

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

// The path's two ends: outside opposite corners of the bounding box.
void PathEnds(const TetMesh& mesh, Vec3* from, Vec3* to) {
  const BoundingBox b = VertexBounds(mesh);
  const Vec3 d = Sub(b.hi, b.lo);
  *from = Sub(b.lo, Scale(d, 0.15));
  *to = Add(b.hi, Scale(d, 0.15));
  (*from)[2] = b.lo[2] + 0.4 * d[2];  // not along the diagonal exactly: a generic path
}

Camera PathCamera(const Vec3& from, const Vec3& to, int i, int n) {
  Camera c;
  const Vec3 dir = Sub(to, from);
  c.eye = Add(from, Scale(dir, n > 1 ? double(i) / (n - 1) : 0.0));
  c.target = Add(c.eye, dir);
  c.up = {0, 0, 1};
  c.fov_deg = 60;
  c.width = 640;
  c.height = 360;
  return c;
}

struct Phases {
  std::vector<double> faces, boundary, traverse;
  uint64_t rechecked = 0;
  void Add(const SortStats& s) {
    faces.push_back(s.faces_ms);
    boundary.push_back(s.boundary_ms);
    traverse.push_back(s.traverse_ms);
    rechecked += s.faces_rechecked;
  }
  nlohmann::ordered_json Json(uint64_t interior_faces) const {
    return {{"faces_ms", Mean(faces)},
            {"faces_evaluated", Evaluated(interior_faces)},
            {"boundary_ms", Mean(boundary)},
            {"traverse_ms", Mean(traverse)}};
  }
  // The share of the interior tet faces evaluated per frame.
  double Evaluated(uint64_t interior_faces) const {
    return faces.empty() || !interior_faces ? 0
                                            : double(rechecked) / double(faces.size()) /
                                                  double(interior_faces);
  }
  std::string Text(uint64_t interior_faces) const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "faces %.2f", Mean(faces));
    std::string text = buf;
    if (rechecked) {  // SortAlong only
      std::snprintf(buf, sizeof buf, " (%.1f%% of the faces evaluated)",
                    100 * Evaluated(interior_faces));
      text += buf;
    }
    std::snprintf(buf, sizeof buf, " boundary %.2f traverse %.2f", Mean(boundary),
                  Mean(traverse));
    return text + buf;
  }
};

std::string VecText(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g, %.17g]", v[0], v[1], v[2]);
  return buf;
}

}  // namespace

Result<nlohmann::ordered_json> RunPathBench(const PathBenchOptions& o) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  std::printf("# path: %d frames per mesh on a line through it, 640 x 360 camera; ms per frame\n",
              o.frames);
  std::printf("%-40s %9s %3s %9s %9s %9s %8s %8s %7s %9s %9s\n", "mesh", "cells", "thr",
              "centroid", "scratch", "coherent", "x_centr", "s_x_cen", "rebases", "job_fps",
              "coh_fps");
  for (const std::string& spec : o.meshes) {
    Result<TetMesh> mesh = LoadMesh(spec);
    if (!mesh.ok()) return mesh.status();
    Result<Topology> topo = BuildTopology(mesh.value());
    if (!topo.ok()) return topo.status();
    Vec3 from, to;
    PathEnds(mesh.value(), &from, &to);
    uint64_t interior = 0;  // tet faces with a neighbour (each interior face twice)
    for (uint32_t nb : topo->tet_neighbor) interior += nb != kNoCell;
    for (int threads : o.thread_counts) {
      tbb::task_arena arena(threads);
      std::vector<double> centroid, scratch, coherent;
      // Where a frame's time goes, per method: faces, boundary, traversal (the first two
      // overlap on 2 threads).
      Phases sp, ap;
      uint32_t rebases = 0;
      std::string mismatch;
      arena.execute([&] {
        SortParams cp;
        cp.method = SortMethod::kCentroid;
        std::unique_ptr<VisibilitySorter> c = MakeSorter(mesh.value(), topo.value(), cp);
        std::unique_ptr<VisibilitySorter> x = MakeSorter(mesh.value(), topo.value(), SortParams{});
        std::unique_ptr<SortState> state = x->NewState();
        for (int i = 0; i < o.frames && mismatch.empty(); ++i) {
          View view;
          view.camera = PathCamera(from, to, i, o.frames);
          view.eye = view.camera->eye;
          // Interleaved, so that load changes hit all three alike.
          centroid.push_back(c->Sort(view).stats.sort_ms);
          const SortResult s = x->Sort(view);
          scratch.push_back(s.stats.sort_ms);
          sp.Add(s.stats);
          const SortResult a = x->SortAlong(view, state.get());
          coherent.push_back(a.stats.sort_ms);
          ap.Add(a.stats);
          rebases += a.stats.face_rebased;
          if (a.order != s.order) mismatch = "frame " + std::to_string(i);
        }
      });
      if (!mismatch.empty())
        return Status::Error(spec + ": the coherent order differs from the scratch one at " +
                             mismatch + " (a bug; please report it)");
      // The orders-only jobs along the same path: sorting from scratch (`xmpvo run`, audited
      // with --path-audit) and coherent (`xmpvo run --coherent`; its orders are those
      // compared equal above, frame by frame).
      struct JobResult {
        double fps = 0, sort_ms = 0, wall_ms = 0;  // wall_ms: the pipeline's time per frame
        uint64_t violating = 0;
      };
      auto run_job = [&](const char* method, bool coherent_sort,
                         bool audit) -> Result<JobResult> {
        const std::string folder = (std::filesystem::temp_directory_path() /
                                    ("xmpvo_path_bench_" + std::to_string(getpid())))
                                       .string();
        const Camera first = PathCamera(from, to, 0, o.frames);
        const Camera last = PathCamera(from, to, o.frames - 1, o.frames);
        // The job file lives in the temporary folder: a mesh file named relative to the
        // current directory is given to it absolute.
        std::error_code exists_ec;
        nlohmann::json mesh_value =
            spec.rfind("builtin:", 0) != 0 && std::filesystem::path(spec).is_relative() &&
                    std::filesystem::exists(spec, exists_ec)
                ? std::filesystem::absolute(spec).string()
                : spec;
        const std::string text =
            "{\"mesh\": " + mesh_value.dump() +
            ", \"camera\": {\"interpolation\": \"linear\", \"frames\": " +
            std::to_string(o.frames) + ", \"keyframes\": [{\"eye\": " + VecText(first.eye) +
            ", \"target\": " + VecText(first.target) + ", \"fov\": 60}, {\"eye\": " +
            VecText(last.eye) + ", \"target\": " + VecText(last.target) + ", \"fov\": 60}]}" +
            ", \"sort\": {\"method\": \"" + method + "\"}" +
            ", \"render\": {\"size\": [640, 360], \"renderer\": \"none\"}, \"audit\": "
            "{\"every\": " +
            (audit ? "1" : "0") +
            "}, \"output\": {\"orders\": true}, \"threads\": " + std::to_string(threads) + "}";
        Result<JobSpec> job = ParseJobText(text, folder + ".json");
        if (!job.ok()) return job.status();
        SetOutputFolder(&job.value(), folder);
        RunOptions run;
        run.range = AllFrames(job->num_frames());
        run.quiet = true;
        run.coherent = coherent_sort;
        Result<RunOutcome> out = RunFlythrough(std::move(job).value(), run);
        std::error_code ec;
        std::filesystem::remove_all(folder, ec);
        if (!out.ok()) return out.status();
        const Manifest& m = out->manifest;
        JobResult r;
        r.fps = m.pipeline_s > 0 ? double(m.frames.size()) / m.pipeline_s : 0;
        r.wall_ms = m.frames.empty() ? 0 : 1000 * m.pipeline_s / double(m.frames.size());
        std::vector<double> sort_ms;
        for (const FrameRecord& f : m.frames) {
          if (f.method != method)
            return Status::Error(spec + ": the " + method + " orders-only job sorted frame " +
                                 std::to_string(f.index) + " with " + f.method +
                                 " (a bug; please report it)");
          r.violating += f.audit ? f.audit->violating_rays : 0;
          sort_ms.push_back(f.sort_ms);
        }
        r.sort_ms = Mean(sort_ms);
        return r;
      };
      // And `centroid`'s orders-only job, the same pipeline writing the same files: the
      // issue's target compares whole jobs (sorting, order writing), not only sorts.
      Result<JobResult> centroid_job = run_job("centroid", false, false);
      if (!centroid_job.ok()) return centroid_job.status();
      Result<JobResult> scratch_job = run_job("xmpvo", false, o.audit);
      if (!scratch_job.ok()) return scratch_job.status();
      Result<JobResult> coherent_job = run_job("xmpvo", true, false);
      if (!coherent_job.ok()) return coherent_job.status();
      const JobResult& cj = centroid_job.value();
      const JobResult& sj = scratch_job.value();
      const JobResult& aj = coherent_job.value();
      auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
      const double cm = Mean(centroid), sm = Mean(scratch), am = Mean(coherent);
      std::printf(
          "%-40s %9u %3d %9.2f %9.2f %9.2f %8.2f %8.2f %7u %9.2f %9.2f%s\n", spec.c_str(),
          mesh->num_tets(), threads, cm, sm, am, cm > 0 ? am / cm : 0.0, cm > 0 ? sm / cm : 0.0,
          rebases, sj.fps, aj.fps,
          o.audit ? (" audited: " + std::to_string(sj.violating) + " violating rays").c_str() : "");
      std::printf("%-40s   phases, ms per frame: scratch %s; coherent %s\n", "",
                  sp.Text(interior).c_str(), ap.Text(interior).c_str());
      std::printf(
          "%-40s   orders-only jobs (centroid / scratch / coherent): frames/s %.2f / %.2f / %.2f;"
          " ms per frame: sort %.2f / %.2f / %.2f, wall %.2f / %.2f / %.2f; scratch / centroid:"
          " sort %.2fx, wall %.2fx%s\n",
          "", cj.fps, sj.fps, aj.fps, cj.sort_ms, sj.sort_ms, aj.sort_ms, cj.wall_ms, sj.wall_ms,
          aj.wall_ms, ratio(sj.sort_ms, cj.sort_ms), ratio(sj.wall_ms, cj.wall_ms),
          o.audit ? " (the scratch job's wall includes its audit)" : "");
      std::fflush(stdout);
      rows.push_back({{"mesh", spec},
                      {"cells", mesh->num_tets()},
                      {"threads", threads},
                      {"frames", o.frames},
                      {"centroid_ms", cm},
                      {"scratch_ms", sm},
                      {"coherent_ms", am},
                      {"face_rebases", rebases},
                      {"scratch_phases", sp.Json(interior)},
                      {"coherent_phases", ap.Json(interior)},
                      {"orders_job_fps", sj.fps},
                      {"orders_job_sort_ms", sj.sort_ms},
                      {"orders_job_audited", o.audit},
                      {"orders_job_violating_rays", sj.violating},
                      {"coherent_job_fps", aj.fps},
                      {"coherent_job_sort_ms", aj.sort_ms},
                      {"centroid_job_fps", cj.fps},
                      {"centroid_job_sort_ms", cj.sort_ms},
                      {"centroid_job_wall_ms", cj.wall_ms},
                      {"orders_job_wall_ms", sj.wall_ms},
                      {"coherent_job_wall_ms", aj.wall_ms},
                      {"orders_job_sort_ratio", ratio(sj.sort_ms, cj.sort_ms)},
                      {"orders_job_wall_ratio", ratio(sj.wall_ms, cj.wall_ms)}});
    }
  }
  return rows;
}

}  // namespace xmpvo
