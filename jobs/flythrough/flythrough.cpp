// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/flythrough.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <tuple>

#include <tbb/flow_graph.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "engine/audit/order_audit.h"
#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/order_file.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/fnv_hash.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"
#include "jobs/flythrough/frame_dispatcher.h"
#include "jobs/flythrough/progress.h"
#include "render/image_diff.h"
#include "render/image_io.h"
#include "render/json_reader.h"
#include "render/reference_renderer.h"
#include "render/splat_renderer.h"

namespace xmpvo {

namespace fs = std::filesystem;

namespace {

// One frame on its way through the graph. The audit and render nodes fill disjoint
// members concurrently; the write node reads them after the join.
struct FrameWork {
  uint32_t index = 0;
  Camera camera;
  SortResult sort;
  std::string sort_error;
  std::optional<AuditResult> audit;
  std::string audit_error;
  std::optional<Image> reference;
  double reference_ms = 0;
  std::string reference_error;
  std::optional<Image> image;
  RenderStats render_stats;
  std::string render_error;
};
using FramePtr = std::shared_ptr<FrameWork>;

// The sort states of coherent sorting (VisibilitySorter::SortAlong), one per frame being
// sorted at a time: a frame takes the free state that last sorted the nearest frame before
// it (the path's chunks form by themselves: a state follows its frames along the path;
// where it lands far from its last frame most cells are evaluated again), and gives it
// back after. The
// order of a frame never depends on which state it gets (SortAlong's orders equal Sort's),
// so orders are identical for any thread count, frames in flight or MPI rank.
class SortStates {
 public:
  explicit SortStates(const VisibilitySorter& sorter) : sorter_(sorter) {}
  std::unique_ptr<SortState> Take(uint32_t frame) {
    std::lock_guard<std::mutex> lock(mutex_);
    size_t best = free_.size();
    for (size_t i = 0; i < free_.size(); ++i) {
      const uint32_t last = free_[i].first;
      const auto distance = [&](uint32_t l) { return l <= frame ? frame - l : l - frame; };
      if (best == free_.size() || distance(last) < distance(free_[best].first)) best = i;
    }
    if (best == free_.size()) return sorter_.NewState();
    std::unique_ptr<SortState> state = std::move(free_[best].second);
    free_.erase(free_.begin() + std::ptrdiff_t(best));
    return state;
  }
  void Give(uint32_t frame, std::unique_ptr<SortState> state) {
    if (!state) return;
    std::lock_guard<std::mutex> lock(mutex_);
    free_.emplace_back(frame, std::move(state));
  }

 private:
  const VisibilitySorter& sorter_;
  std::mutex mutex_;
  std::vector<std::pair<uint32_t, std::unique_ptr<SortState>>> free_;
};

// Everything shared by the frames of a run (read-only while the graph runs).
struct Shared {
  const JobSpec* job = nullptr;
  const TetMesh* mesh = nullptr;
  const VisibilitySorter* sorter = nullptr;
  SortStates* states = nullptr;                  // coherent sorting along the path
  const OrderAudit* audit = nullptr;             // when some frame is audited
  const ReferenceRenderer* reference = nullptr;  // reference renderer or compare_reference
  const RenderInputs* inputs = nullptr;
  std::string job_hash;
  std::optional<uint32_t> rank;  // in runs of several ranks: this one's, for the records
};

// The camera of the audit: the frame's own, or one with about `rays` pixels over the same
// frustum (never wider: the sort need only be exact inside the frame's frustum).
Camera AuditCamera(const Camera& c, uint64_t rays) {
  if (rays == 0) return c;
  Camera a = c;
  const double aspect = double(c.width) / double(c.height);
  a.height = uint32_t(std::max(1.0, std::round(std::sqrt(double(rays) / aspect))));
  a.width = uint32_t(std::max(1.0, std::floor(a.height * aspect)));
  return a;
}

std::string Fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

RenderSettings Settings(const Shared& s, const Camera& camera) {
  RenderSettings r;
  r.camera = camera;
  r.scalar = &s.inputs->scalar;
  r.transfer = &s.inputs->transfer;
  r.background = s.job->render.background;
  r.min_transmittance = s.job->render.min_transmittance;
  return r;
}

void SortFrame(const Shared& s, FrameWork& f) {
  View view;
  view.eye = f.camera.eye;
  view.camera = f.camera;
  if (!s.states) {
    f.sort = s.sorter->Sort(view);
    return;
  }
  std::unique_ptr<SortState> state = s.states->Take(f.index);
  f.sort = s.sorter->SortAlong(view, state.get());
  s.states->Give(f.index, std::move(state));
}

void AuditFrame(const Shared& s, FrameWork& f) {
  if (!s.job->audited(f.index) || !f.sort_error.empty()) return;
  AuditRays rays = AuditRays::ForCamera(AuditCamera(f.camera, s.job->audit.rays));
  rays.stride = s.job->audit.rays ? 1 : s.job->audit.stride;
  rays.mode = s.job->audit.mode;
  Result<AuditResult> a = s.audit->Run(f.sort.order, rays);
  if (a.ok())
    f.audit = std::move(a).value();
  else
    f.audit_error = "audit: " + a.message();
  if (s.job->audit.compare_reference) {
    Timer t;
    RenderStats stats;
    Result<Image> ref = s.reference->Render(Settings(s, f.camera), &stats);
    f.reference_ms = t.ms();
    if (ref.ok())
      f.reference = std::move(ref).value();
    else
      f.reference_error = "reference render: " + ref.message();
  }
}

void RenderFrame(const Shared& s, FrameWork& f) {
  if (!f.sort_error.empty() || !s.job->writes_images()) return;
  const RenderSettings settings = Settings(s, f.camera);
  Timer t;
  Result<Image> image = s.job->render.renderer == RendererKind::kReference
                            ? s.reference->Render(settings, &f.render_stats)
                            : RenderSplat(*s.mesh, f.sort.order, settings, &f.render_stats);
  f.render_stats.render_ms = t.ms();
  if (image.ok())
    f.image = std::move(image).value();
  else
    f.render_error = "render: " + image.message();
}

FrameRecord BaseRecord(const Shared& s, const FrameWork& f) {
  FrameRecord r;
  r.index = f.index;
  r.file = s.job->writes_images() ? s.job->FrameFileName(f.index) : s.job->OrderFileName(f.index);
  r.order = s.job->OrderFileName(f.index);
  r.rank = s.rank;
  r.camera = f.camera;
  r.method = SortMethodName(s.job->sort.method);
  const SortStats& st = f.sort.stats;
  r.sort_ms = st.sort_ms;
  r.render_ms = f.render_stats.render_ms;
  r.mpvo_arcs = st.mpvo_arcs;
  r.boundary_arcs = st.boundary_arcs;
  r.facet_pairs_tested = st.facet_pairs_tested;
  r.exact_fallbacks = st.exact_fallbacks;
  r.cycles = st.cycles;
  r.cycle_cells = st.cycle_cells;
  r.skipped_cells = st.skipped_cells;
  r.cell_fragments = f.render_stats.cell_fragments;
  r.covered_pixels = f.render_stats.covered_pixels;
  r.terminated_pixels = f.render_stats.terminated_pixels;
  r.skipped_fragments = f.render_stats.skipped_fragments;
  r.empty_cells = f.render_stats.empty_cells;
  if (f.audit) {
    FrameAudit a;
    a.rays = f.audit->rays;
    a.rays_hit = f.audit->rays_hit;
    a.violating_rays = f.audit->violating_rays;
    a.violating_pairs = f.audit->violating_pairs;
    a.ambiguous_rays = f.audit->ambiguous_rays;
    a.missing_cells = f.audit->missing_cells;
    a.audit_ms = f.audit->audit_ms;
    a.stride = f.audit->stride;
    a.mode = f.audit->mode == AuditMode::kAllHits ? "all-hits" : "walk";
    a.fallback_rays = f.audit->fallback_rays;
    r.audit = a;
  }
  return r;
}

ImageMetadata FrameMetadata(const Shared& s, const FrameRecord& r) {
  const nlohmann::ordered_json rec = FrameRecordJson(r);
  return {{"xmpvo:job_hash", s.job_hash},
          {"xmpvo:frame", std::to_string(r.index)},
          {"xmpvo:method", r.method},
          {"xmpvo:camera", rec["camera"].dump()},
          {"xmpvo:sort_ms", Fixed(r.sort_ms, 3)},
          {"xmpvo:render_ms", Fixed(r.render_ms, 3)},
          {"xmpvo:audit", rec["audit"].dump()},
          {"xmpvo:record", rec.dump()}};
}

// An order file's sidecar: "<order file>.json", written after the order, so that a complete
// order with this job's hash and checksum is what --resume keeps.
std::string SidecarPath(const std::string& order_path) { return order_path + ".json"; }

// Writes the frame's order and then its sidecar (both atomically). An old sidecar goes
// first: a kill between the two leaves an order without one, which --resume redoes.
Status WriteOrderFiles(const Shared& s, const FrameWork& f, const FrameRecord& r) {
  const std::string path = s.job->OrderPath(f.index);
  std::error_code ec;
  fs::remove(SidecarPath(path), ec);
  uint64_t checksum = 0;
  Result<std::string> bytes = OrderNpyBytes(*s.mesh, f.sort.order, path, &checksum);
  if (!bytes.ok()) return bytes.status();
  if (Status w = WriteFileAtomic(path, bytes.value()); !w.ok()) return w;
  nlohmann::ordered_json side;
  side["xmpvo_order"] = 1;
  side["job_hash"] = s.job_hash;
  side["frame"] = f.index;
  side["order"] = r.order;
  side["cells"] = f.sort.order.size();
  side["bytes"] = bytes->size();
  side["fnv1a"] = HashHex(checksum);
  side["record"] = FrameRecordJson(r);
  return WriteFileAtomic(SidecarPath(path), side.dump(1) + "\n");
}

// Compares, writes and records one frame; never throws.
FrameRecord WriteFrame(const Shared& s, FrameWork& f) {
  FrameRecord r = BaseRecord(s, f);
  for (const std::string* e : {&f.sort_error, &f.render_error, &f.audit_error, &f.reference_error})
    if (!e->empty() && r.reason.empty()) r.reason = *e;
  if (r.reason.empty() && f.reference && f.image) {
    Result<ImageDiff> d = CompareImages(*f.image, *f.reference, 0);
    if (d.ok())
      r.reference = FrameReference{d->rmse, d->max_abs_error, f.reference_ms};
    else
      r.reason = "reference comparison: " + d.message();
  }
  if (!r.reason.empty()) return r;
  r.ok = true;
  Timer t;
  Status w;
  if (s.job->writes_orders()) w = WriteOrderFiles(s, f, r);
  if (w.ok() && s.job->writes_images()) {
    const std::string path = s.job->FramePath(f.index);
    w = WriteExr(path, *f.image, s.job->render.pixel_type, FrameMetadata(s, r));
    if (w.ok() && s.job->output.png)
      w = WritePng(path.substr(0, path.size() - 4) + ".png", *f.image);
  }
  r.write_ms = t.ms();
  if (!w.ok()) {
    r.ok = false;
    r.reason = "write: " + w.message();
  }
  return r;
}

// The frame's order file is complete and from this job: its sidecar names this job's hash
// and frame, and the order's size and checksum match the sidecar's (a truncated, damaged or
// replaced order does not). Returns the sidecar's record, or empty with `why` set.
std::optional<FrameRecord> KeptOrder(const Shared& s, uint32_t index, std::string* why) {
  const std::string path = s.job->OrderPath(index);
  const std::string name = s.job->OrderFileName(index);
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    *why = "without its order " + name;
    return std::nullopt;
  }
  Result<std::string> side_text = ReadFileBytes(SidecarPath(path));
  Result<nlohmann::json> parsed =
      side_text.ok() ? ParseJsonText(side_text.value(), SidecarPath(path)) : side_text.status();
  const nlohmann::json side = parsed.ok() ? std::move(parsed).value() : nlohmann::json();
  auto field = [&](const char* key) {
    return side.is_object() && side.contains(key) ? side[key] : nlohmann::json();
  };
  if (!side.is_object() || field("xmpvo_order") != 1) {
    *why = "without a readable " + name + ".json beside its order";
    return std::nullopt;
  }
  if (field("job_hash") != s.job_hash) {
    *why = "with an order from another job (" + name + ".json names hash " +
           field("job_hash").dump() + ")";
    return std::nullopt;
  }
  Result<std::string> bytes = ReadFileBytes(path);
  if (field("frame") != index || field("cells") != s.mesh->num_tets() || !bytes.ok() ||
      field("bytes") != bytes->size() ||
      field("fnv1a") != HashHex(Fnv1a(bytes->data(), bytes->size()))) {
    *why = "with an incomplete or damaged order " + name;
    return std::nullopt;
  }
  Result<FrameRecord> r = FrameRecordFromJson(field("record"), SidecarPath(path));
  if (!r.ok() || r->index != index) {
    *why = "with an unreadable record in " + name + ".json";
    return std::nullopt;
  }
  return std::move(r).value();
}

// A frame kept from an earlier run: its EXR reads back whole, with this job's hash and
// index, and its order (with output.orders) passes KeptOrder. Empty (and `why` set)
// otherwise.
std::optional<FrameRecord> KeptFrame(const Shared& s, uint32_t index, std::string* why) {
  std::error_code ec;
  const bool image_there = s.job->writes_images() && fs::exists(s.job->FramePath(index), ec);
  const bool order_there = s.job->writes_orders() && fs::exists(s.job->OrderPath(index), ec);
  if (!image_there && !order_there) return std::nullopt;  // never written: nothing to say
  std::optional<FrameRecord> order_record;
  if (s.job->writes_orders()) {
    std::string order_why;
    order_record = KeptOrder(s, index, &order_why);
    if (!order_record) {
      *why = "incomplete: " + order_why;
      return std::nullopt;
    }
  }
  if (!s.job->writes_images()) {
    order_record->resumed = true;
    order_record->ok = true;
    order_record->file = s.job->OrderFileName(index);
    order_record->order = s.job->OrderFileName(index);
    return order_record;
  }
  const std::string path = s.job->FramePath(index);
  if (!image_there) {
    *why = "incomplete: its image is missing";
    return std::nullopt;
  }
  Result<ImageFile> file = ReadImage(path);
  if (!file.ok()) {
    *why = "unreadable (" + file.message() + ")";
    return std::nullopt;
  }
  std::string hash, frame, record;
  for (const auto& [key, value] : file->metadata) {
    if (key == "xmpvo:job_hash") hash = value;
    if (key == "xmpvo:frame") frame = value;
    if (key == "xmpvo:record") record = value;
  }
  if (hash != s.job_hash) {
    *why = hash.empty() ? "not written by xmpvo run" : "from another job (hash " + hash + ")";
    return std::nullopt;
  }
  if (frame != std::to_string(index) || file->image.width != s.job->render.width ||
      file->image.height != s.job->render.height) {
    *why = "records another frame or size";
    return std::nullopt;
  }
  if (s.job->output.png && !fs::exists(path.substr(0, path.size() - 4) + ".png", ec)) {
    *why = "its PNG preview is missing";
    return std::nullopt;
  }
  Result<nlohmann::json> j = ParseJsonText(record, path);
  if (!j.ok()) {
    *why = "its record is unreadable";
    return std::nullopt;
  }
  Result<FrameRecord> r = FrameRecordFromJson(j.value(), path);
  if (!r.ok() || r->index != index) {
    *why = "its record is unreadable";
    return std::nullopt;
  }
  r->resumed = true;
  r->ok = true;
  r->file = s.job->FrameFileName(index);
  r->order = s.job->OrderFileName(index);
  return std::move(r).value();
}

// Removes the temporary files that a killed run may have left for the frames about to be
// rendered (WriteExr and WriteFileAtomic write "<final>.tmp.<pid>..." beside the final
// name). One pass over the folder.
void RemoveStaleTemporaries(const JobSpec& job, const std::vector<uint32_t>& frames) {
  std::set<std::string> names;
  for (uint32_t i : frames) {
    const std::string exr = job.FrameFileName(i);
    names.insert(exr);
    names.insert(exr.substr(0, exr.size() - 4) + ".png");
    if (job.writes_orders()) {
      names.insert(job.OrderFileName(i));
      names.insert(job.OrderFileName(i) + ".json");
    }
  }
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(job.output.resolved, ec)) {
    const std::string name = e.path().filename().string();
    const size_t tmp = name.rfind(".tmp.");
    if (tmp != std::string::npos && names.count(name.substr(0, tmp))) stale.push_back(e.path());
  }
  for (const fs::path& p : stale) fs::remove(p, ec);
}

// The test hook (see flythrough.h).
struct StopHook {
  int signal = 0;
  uint32_t after = 0;
  static StopHook FromEnvironment() {
    StopHook h;
    const char* v = std::getenv("XMPVO_TEST_STOP_AFTER");
    if (!v) return h;
    const std::string s = v;
    const size_t colon = s.find(':');
    if (colon == std::string::npos) return h;
    const std::string kind = s.substr(0, colon);
    h.after = uint32_t(std::strtoul(s.c_str() + colon + 1, nullptr, 10));
    h.signal = kind == "kill" ? SIGKILL : kind == "int" ? SIGINT : 0;
    return h;
  }
};

std::string FrameLine(const FrameRecord& r) {
  if (!r.ok) return "frame " + std::to_string(r.index) + " FAILED: " + r.reason;
  std::string line = "frame " + std::to_string(r.index) + " " + r.file + ": sort " +
                     Fixed(r.sort_ms, 1) + " ms, render " + Fixed(r.render_ms, 1) + " ms";
  if (r.audit)
    line += ", audit " + std::to_string(r.audit->violating_rays) + " violating of " +
            std::to_string(r.audit->rays_hit) + " rays";
  if (r.cycles) line += ", " + std::to_string(r.cycles) + " cycles";
  return line;
}

std::string HostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

// The output folder exists and is writable, or could be made: the nearest existing folder
// above it is writable.
Status CheckOutputFolder(const JobSpec& job) {
  std::error_code ec;
  fs::path p = job.output.resolved;
  while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  if (!fs::is_directory(p, ec))
    return Status::Error(job.job_file + ": output.folder: cannot create " + job.output.resolved +
                         " (" + p.string() + " is not a folder)");
  if (access(p.c_str(), W_OK) != 0)
    return Status::Error(job.job_file + ": output.folder: cannot write into " + p.string() +
                         " (for " + job.output.resolved + ")");
  return Status::Ok();
}

// Threads of a run whose job says 0: the cores this process may use (tbb counts its
// affinity mask, which mpirun's binding or Slurm's --cpus-per-task may have narrowed to the
// rank's share); when several ranks share the machine unbound, its cores divided among them.
uint32_t DefaultThreads(uint32_t ranks_on_node) {
  const uint32_t allowed = uint32_t(std::max(1, tbb::info::default_concurrency()));
  const uint32_t cores = std::max(1u, std::thread::hardware_concurrency());
  if (ranks_on_node > 1 && allowed >= cores) return std::max(1u, cores / ranks_on_node);
  return allowed;
}

// Lines for the log: printed by the lead rank unless quiet.
struct Say {
  bool enabled = false;
  FILE* log = stderr;
  void operator()(const std::string& s) const {
    if (enabled) std::fprintf(log, "%s\n", s.c_str());
  }
};

// What one rank builds for a run, in place (Shared points into it).
struct RunState {
  std::optional<TetMesh> mesh;
  std::optional<Topology> topo;
  std::optional<RenderInputs> inputs;
  std::unique_ptr<VisibilitySorter> sorter;
  std::optional<SortStates> states;
  std::optional<OrderAudit> audit;
  std::optional<ReferenceRenderer> reference;
  Shared s;
};

// Setup, step 1: the mesh, its topology and the render inputs resolved against it.
Status LoadInputs(JobSpec& job, const Say& say, RunState* r) {
  // The output folder is checked first (a job that cannot write should not load a
  // 1M-cell mesh) but only made once the job is known to be good (BuildFrameTools), so a
  // refused job leaves nothing.
  if (Status st = CheckOutputFolder(job); !st.ok()) return st;
  say("loading " + job.mesh.resolved);
  LoadOptions load;
  load.reorder = job.mesh.reorder;
  Result<TetMesh> m = LoadMesh(job.mesh.resolved, load);
  if (!m.ok()) return Status::Error(job.job_file + ": mesh: " + m.message());
  r->mesh.emplace(std::move(m).value());
  Result<Topology> t = BuildTopology(*r->mesh);
  if (!t.ok()) return Status::Error(job.job_file + ": mesh: " + t.message());
  r->topo.emplace(std::move(t).value());
  Result<RenderInputs> in = ResolveAgainstMesh(*r->mesh, &job);
  if (!in.ok()) return in.status();
  r->inputs.emplace(std::move(in).value());
  return Status::Ok();
}

// --check: the manifest's header, no frame.
RunOutcome CheckOnlyOutcome(const JobSpec& job, const RunOptions& options, const Shared& s,
                            uint32_t ranks) {
  RunOutcome out;
  out.manifest.job_file = job.job_file;
  out.manifest.job_hash = s.job_hash;
  out.manifest.job = ResolvedJobJson(job);
  out.manifest.num_frames = job.num_frames();
  out.manifest.range = options.range;
  out.manifest.threads = job.threads;
  out.manifest.ranks = ranks;
  return out;
}

// --resume, on the lead rank: the frames kept from an earlier run go into `records`
// (read back in parallel: each is a whole EXR decode); returns the others.
std::vector<uint32_t> FramesToRedo(const Shared& s, const std::vector<uint32_t>& selected,
                                   const Say& say,
                                   std::vector<std::optional<FrameRecord>>* records) {
  const JobSpec& job = *s.job;
  std::vector<uint32_t> todo;
  std::vector<std::string> why(selected.size());
  ParallelFor<size_t>(0, selected.size(), 1, [&](size_t k) {
    (*records)[selected[k]] = KeptFrame(s, selected[k], &why[k]);
  });
  uint32_t kept = 0;
  for (size_t k = 0; k < selected.size(); ++k) {
    if ((*records)[selected[k]]) {
      ++kept;
    } else {
      todo.push_back(selected[k]);
      if (!why[k].empty())
        say("frame " + std::to_string(selected[k]) + ": " +
            (job.writes_images() ? job.FrameFileName(selected[k])
                                 : job.OrderFileName(selected[k])) +
            " is " + why[k] + "; rendering it again");
    }
  }
  say("resume: " + std::to_string(kept) + " of " + std::to_string(selected.size()) +
      " frames already done");
  return todo;
}

// Setup, step 2, once every rank has accepted the job: the output folder, and the sorter,
// audit and reference renderer the frames to do need.
Status BuildFrameTools(const JobSpec& job, const RunOptions& options,
                       const std::vector<uint32_t>& todo, RunState* r) {
  // Made only now that every rank has accepted the job.
  std::error_code ec;
  fs::create_directories(job.output.resolved, ec);
  if (ec || !fs::is_directory(job.output.resolved, ec))
    return Status::Error(job.job_file + ": output.folder: cannot create " + job.output.resolved +
                         (ec ? " (" + ec.message() + ")" : std::string(" (not a folder)")));
  if (todo.empty()) return Status::Ok();
  r->sorter = MakeSorter(*r->mesh, *r->topo, job.sort);
  r->s.sorter = r->sorter.get();
  if (options.coherent) {
    r->states.emplace(*r->sorter);
    r->s.states = &*r->states;
  }
  const bool any_audit =
      std::any_of(todo.begin(), todo.end(), [&](uint32_t i) { return job.audited(i); });
  if (any_audit) {
    Result<OrderAudit> a = OrderAudit::Create(*r->mesh);
    if (!a.ok()) return Status::Error(job.job_file + ": audit: " + a.message());
    r->audit.emplace(std::move(a).value());
    r->s.audit = &*r->audit;
  }
  if (job.render.renderer == RendererKind::kReference ||
      (any_audit && job.audit.compare_reference)) {
    Result<ReferenceRenderer> ref = ReferenceRenderer::Create(*r->mesh);
    if (!ref.ok()) return Status::Error(job.job_file + ": reference renderer: " + ref.message());
    r->reference.emplace(std::move(ref).value());
    r->s.reference = &*r->reference;
  }
  return Status::Ok();
}

// The frame graph: the frames `d` hands out go camera -> sort -> {audit, render} -> write,
// at most job.frames_in_flight at a time; each record goes into `records` and to `report`
// (on the lead rank). Returns the frames this rank wrote.
uint32_t RunFrameGraph(const Shared& s, FrameDispatcher& d, const std::vector<Camera>& cameras,
                       bool lead, const std::function<void(const FrameRecord&)>& report,
                       std::vector<std::optional<FrameRecord>>& records) {
  namespace flow = tbb::flow;
  const StopHook hook = StopHook::FromEnvironment();
  std::atomic<uint32_t> written{0};
  flow::graph g;
  flow::input_node<uint32_t> source(g, [&](tbb::flow_control& fc) -> uint32_t {
    uint32_t index = 0;
    if (InterruptGuard::Requested() || !d.Next(&index)) {
      fc.stop();
      return 0;
    }
    return index;
  });
  flow::limiter_node<uint32_t> limiter(g, s.job->frames_in_flight);
  flow::function_node<uint32_t, FramePtr> camera_node(g, flow::unlimited, [&](uint32_t index) {
    auto f = std::make_shared<FrameWork>();
    f->index = index;
    f->camera = cameras[index];
    return f;
  });
  // A step of a frame; an exception becomes the frame's error for that step.
  auto stage = [&](void (*step)(const Shared&, FrameWork&), std::string FrameWork::*error,
                   const char* what) {
    return [&s, step, error, what](FramePtr f) {
      try {
        step(s, *f);
      } catch (const std::exception& e) {
        (*f).*error = std::string(what) + ": " + e.what();
      }
      return f;
    };
  };
  flow::function_node<FramePtr, FramePtr> sort_node(
      g, flow::unlimited, stage(SortFrame, &FrameWork::sort_error, "sort"));
  flow::function_node<FramePtr, FramePtr> audit_node(
      g, flow::unlimited, stage(AuditFrame, &FrameWork::audit_error, "audit"));
  flow::function_node<FramePtr, FramePtr> render_node(
      g, flow::unlimited, stage(RenderFrame, &FrameWork::render_error, "render"));
  using Pair = std::tuple<FramePtr, FramePtr>;
  auto tag = [](const FramePtr& f) { return flow::tag_value(f->index); };
  flow::join_node<Pair, flow::tag_matching> join(g, tag, tag);
  flow::function_node<Pair, flow::continue_msg> write_node(
      g, flow::unlimited, [&](const Pair& p) {
        FrameWork& f = *std::get<0>(p);
        FrameRecord r;
        try {
          r = WriteFrame(s, f);
        } catch (const std::exception& e) {
          r = BaseRecord(s, f);
          r.ok = false;
          r.reason = std::string("internal error: ") + e.what();
        }
        d.Finished(r);
        records[f.index] = std::move(r);
        if (lead) report(*records[f.index]);
        const uint32_t n = written.fetch_add(1) + 1;
        if (hook.signal && n == hook.after) raise(hook.signal);
        return flow::continue_msg();
      });
  flow::make_edge(source, limiter);
  flow::make_edge(limiter, camera_node);
  flow::make_edge(camera_node, sort_node);
  flow::make_edge(sort_node, audit_node);
  flow::make_edge(sort_node, render_node);
  flow::make_edge(audit_node, flow::input_port<0>(join));
  flow::make_edge(render_node, flow::input_port<1>(join));
  flow::make_edge(join, write_node);
  flow::make_edge(write_node, limiter.decrementer());
  source.activate();
  g.wait_for_all();
  return written.load();
}

// On the lead rank once every record is in: the manifest written, and the exit status.
RunOutcome LeadOutcome(const JobSpec& job, const RunOptions& options, const Shared& s,
                       const std::vector<uint32_t>& selected,
                       const std::vector<std::optional<FrameRecord>>& records,
                       const RankInfo& mine, const std::vector<RankInfo>& ranks,
                       uint32_t num_ranks, double setup_s, double pipeline_s) {
  RunOutcome out;
  const uint32_t num_frames = job.num_frames();
  Manifest& m = out.manifest;
  m.job_file = job.job_file;
  m.job_hash = s.job_hash;
  m.job = ResolvedJobJson(job);
  m.num_frames = num_frames;
  m.range = options.range;
  m.host = mine.host;
  m.cores = std::thread::hardware_concurrency();
  m.threads = job.threads;
  m.ranks = num_ranks;
  if (num_ranks > 1) m.per_rank = ranks;
  m.setup_s = setup_s;
  m.pipeline_s = pipeline_s;
  m.interrupted =
      std::any_of(ranks.begin(), ranks.end(), [](const RankInfo& r) { return r.interrupted; });
  for (uint32_t i : selected)
    if (records[i]) m.frames.push_back(*records[i]);
  out.manifest_path =
      (fs::path(job.output.resolved) / ManifestFileName(options.range, num_frames)).string();
  if (Status w = WriteManifest(out.manifest_path, m); !w.ok()) out.manifest_error = w.message();

  bool failed = false, violations = false;
  for (const FrameRecord& r : m.frames) {
    failed = failed || !r.ok;
    violations = violations || r.violating();
  }
  out.exit_status = !out.manifest_error.empty()                 ? kExitInternal
                    : m.interrupted                             ? kExitInterrupted
                    : failed                                    ? kExitInternal
                    : violations && job.audit.fail_on_violation ? kExitViolations
                                                                : kExitOk;
  return out;
}

}  // namespace

std::string ManifestFileName(const FrameRange& range, uint32_t num_frames) {
  if (range.Covers(num_frames)) return "manifest.json";
  std::string name =
      "manifest_frames_" + std::to_string(range.first) + "-" + std::to_string(range.end);
  if (range.step != 1) name += "_step" + std::to_string(range.step);
  return name + ".json";
}

Result<RunOutcome> RunFlythrough(JobSpec job, const RunOptions& options) {
  Timer setup_timer;
  LocalFrameDispatcher local;
  FrameDispatcher& d = options.dispatcher ? *options.dispatcher : local;
  const bool lead = d.rank() == 0;  // prints, scans for --resume, writes the manifest
  const bool several = d.ranks() > 1;
  FILE* log = stderr;
  const Say say{lead && !options.quiet, log};

  if (job.threads == 0) job.threads = DefaultThreads(d.ranks_on_node());
  if (job.frames_in_flight == 0) job.frames_in_flight = kDefaultFramesInFlight;
  tbb::task_arena arena(int(job.threads));

  return arena.execute([&]() -> Result<RunOutcome> {
    // Setup, on every rank; a failure on one fails every rank (d.Agree) before any frame.
    RunState run;
    Shared& s = run.s;
    s.job = &job;
    if (several) s.rank = d.rank();
    if (Status st = d.Agree(LoadInputs(job, say, &run)); !st.ok()) return st;
    s.mesh = &*run.mesh;
    s.inputs = &*run.inputs;
    s.job_hash = JobHash(job, *run.mesh, run.inputs->scalar.values);

    const uint32_t num_frames = job.num_frames();
    if (options.check_only) return CheckOnlyOutcome(job, options, s, d.ranks());
    const std::vector<uint32_t> selected = options.range.Indices();

    // Frames kept from an earlier run, by rank 0 alone; the others learn what is left from it.
    std::vector<std::optional<FrameRecord>> records(num_frames);
    std::vector<uint32_t> todo =
        lead && options.resume ? FramesToRedo(s, selected, say, &records) : selected;
    if (lead) RemoveStaleTemporaries(job, todo);
    d.ShareTodo(&todo);

    // Shared per-run state, built once per rank.
    if (Status st = d.Agree(BuildFrameTools(job, options, todo, &run)); !st.ok()) return st;
    const std::vector<Camera> cameras =
        SampleCameraPath(job.camera, job.render.fov_deg, job.render.width, job.render.height);
    const double setup_s = setup_timer.ms() / 1000.0;
    say(run.mesh->source + ": " + std::to_string(run.mesh->num_tets()) + " cells; " +
        std::to_string(todo.size()) + " frames to render at " + std::to_string(job.render.width) +
        "x" + std::to_string(job.render.height) + " on " +
        (several ? std::to_string(d.ranks()) + " ranks, rank 0 with " : std::string()) +
        std::to_string(job.threads) + " threads (setup " + FormatSeconds(setup_s) + ")");

    // The graph.
    InterruptGuard interrupt;
    Progress progress(uint32_t(todo.size()), log, options.tty, options.quiet);
    auto report = [&](const FrameRecord& r) {  // rank 0 only
      const uint64_t violating = r.audit ? r.audit->violating_rays : 0;
      const std::string line = FrameLine(r);
      progress.FrameFinished(r.ok, violating,
                             r.rank ? "rank " + std::to_string(*r.rank) + ": " + line : line);
    };
    d.Start(todo, job.frames_in_flight, [&](FrameRecord r) {
      if (r.index >= num_frames) return;
      records[r.index] = std::move(r);
      report(*records[r.index]);
    });
    Timer pipeline_timer;
    RankInfo mine;
    mine.frames = RunFrameGraph(s, d, cameras, lead, report, records);
    mine.rank = d.rank();
    mine.host = HostName();
    mine.threads = job.threads;
    mine.setup_s = setup_s;
    mine.interrupted = InterruptGuard::Requested();
    const std::vector<RankInfo> ranks = d.Finish(mine);  // rank 0: every record is in now
    progress.Finish();
    const double pipeline_s = pipeline_timer.ms() / 1000.0;

    if (!lead) return RunOutcome();  // rank 0 writes the manifest and decides the exit status
    return LeadOutcome(job, options, s, selected, records, mine, ranks, d.ranks(), setup_s,
                       pipeline_s);
  });
}

}  // namespace xmpvo
