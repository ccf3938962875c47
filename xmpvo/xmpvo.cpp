// SPDX-License-Identifier: Apache-2.0
#include "xmpvo/xmpvo.h"

#include <map>
#include <mutex>
#include <optional>
#include <tuple>

#include "engine/geometry/predicates.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "jobs/flythrough/flythrough.h"
#include "jobs/flythrough/job_spec.h"
#include "render/reference_renderer.h"
#include "render/scalar_source.h"
#include "render/splat_renderer.h"

namespace xmpvo {

const char* LibraryVersion() { return XMPVO_VERSION_STRING; }

// Everything view-independent is built once, on first need, under `mutex`; the built
// objects are immutable and thread-safe, so calls run concurrently once they exist.
struct Volume::Impl {
  TetMesh mesh;
  std::mutex mutex;
  std::optional<Result<Topology>> topology;
  std::map<std::tuple<SortMethod, uint32_t, bool, uint32_t>, std::unique_ptr<VisibilitySorter>>
      sorters;
  std::optional<Result<OrderAudit>> audit;
  std::optional<Result<ReferenceRenderer>> reference;

  Result<const VisibilitySorter*> Sorter(const SortParams& p) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!topology) topology.emplace(BuildTopology(mesh));
    if (!topology->ok()) return topology->status();
    auto& s = sorters[{p.method, p.grid, p.adaptive, p.box_limit}];
    if (!s) s = MakeSorter(mesh, topology->value(), p);
    return static_cast<const VisibilitySorter*>(s.get());
  }
  Result<const OrderAudit*> Auditor() {
    std::lock_guard<std::mutex> lock(mutex);
    if (!audit) audit.emplace(OrderAudit::Create(mesh));
    if (!audit->ok()) return audit->status();
    return &audit->value();
  }
  Result<const ReferenceRenderer*> Reference() {
    std::lock_guard<std::mutex> lock(mutex);
    if (!reference) reference.emplace(ReferenceRenderer::Create(mesh));
    if (!reference->ok()) return reference->status();
    return &reference->value();
  }
};

Volume::Volume(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Volume::Volume(Volume&&) noexcept = default;
Volume& Volume::operator=(Volume&&) noexcept = default;
Volume::~Volume() = default;

Volume Volume::FromMesh(TetMesh mesh) {
  auto impl = std::make_unique<Impl>();
  impl->mesh = std::move(mesh);
  return Volume(std::move(impl));
}

Result<Volume> Volume::Load(const std::string& spec, const LoadOptions& options) {
  Result<TetMesh> mesh = LoadMesh(spec, options);
  if (!mesh.ok()) return mesh.status();
  return FromMesh(std::move(mesh).value());
}

Result<Volume> Volume::FromArrays(const CellArrays& arrays) {
  Result<TetMesh> mesh = BuildMesh(arrays);
  if (!mesh.ok()) return mesh.status();
  return FromMesh(std::move(mesh).value());
}

const TetMesh& Volume::mesh() const { return impl_->mesh; }

Result<Camera> Volume::Frame(const CameraFraming& framing) const {
  const BoundingBox b = VertexBounds(impl_->mesh);
  return FrameBox(b.lo, b.hi, framing);
}

Result<SortResult> Volume::Sort(const View& view, const SortParams& params) const {
  // The eye enters the exact predicates like a vertex (predicates.h): outside their domain
  // a sign may be wrong or an internal check fail, so the library refuses it as the CLI does.
  for (int k = 0; k < 3; ++k)
    if (!InExactRange(view.eye[k]))
      return Status::Error(std::string("eye ") + "xyz"[k] + " = " + FormatCoordinate(view.eye[k]) +
                           " " + ExactRangeProblem(view.eye[k]));
  if (view.camera) {
    CameraFrame frame;
    if (!MakeCameraFrame(*view.camera, frame))
      return Status::Error(
          "unusable camera: the target equals the eye, up is parallel to the view direction, "
          "the fov is outside (0, 180) or the image is empty");
  }
  if (params.grid == 0) return Status::Error("grid: expected at least 1 box per side");
  Result<const VisibilitySorter*> sorter = impl_->Sorter(params);
  if (!sorter.ok()) return sorter.status();
  return sorter.value()->Sort(view);
}

Result<AuditResult> Volume::Audit(const std::vector<uint32_t>& order_tets,
                                  const AuditRays& rays) const {
  Result<const OrderAudit*> audit = impl_->Auditor();
  if (!audit.ok()) return audit.status();
  return audit.value()->Run(order_tets, rays);
}

Result<Image> Volume::Render(const Camera& camera, const RenderOptions& options, RenderStats* stats,
                             SortStats* sort_stats) const {
  const TetMesh& mesh = impl_->mesh;
  Result<ScalarSource> scalar = ResolveScalar(mesh, options.field, options.cell_data);
  if (!scalar.ok()) return Status::Error("field: " + scalar.message());
  Result<TransferFunction> tf =
      TransferFunction::Create(options.transfer, scalar->lo, scalar->hi, BoundingDiagonal(mesh));
  if (!tf.ok())
    return Status::Error("transfer function for field '" + scalar->name + "': " + tf.message());
  RenderSettings settings;
  settings.camera = camera;
  settings.scalar = &scalar.value();
  settings.transfer = &tf.value();
  settings.background = options.background;
  RenderStats local;
  if (!stats) stats = &local;
  if (options.reference) {
    Result<const ReferenceRenderer*> r = impl_->Reference();
    if (!r.ok()) return r.status();
    return r.value()->Render(settings, stats);
  }
  View view;
  view.eye = camera.eye;
  view.camera = camera;  // frustum culling: only what the camera sees is ordered
  Result<SortResult> sorted = Sort(view, options.sort);
  if (!sorted.ok()) return sorted.status();
  if (sort_stats) *sort_stats = sorted->stats;
  return RenderSplat(mesh, sorted->order, settings, stats);
}

std::vector<uint32_t> Volume::InputCells(const std::vector<uint32_t>& order_tets) const {
  std::vector<uint32_t> out;
  out.reserve(order_tets.size());
  for (uint32_t t : order_tets) out.push_back(impl_->mesh.tet_input[t]);
  return out;
}

Result<std::vector<uint32_t>> Volume::TetsOfInputCells(const std::vector<uint32_t>& cells) const {
  const TetMesh& mesh = impl_->mesh;
  uint32_t max_input = 0;
  for (uint32_t i : mesh.tet_input) max_input = std::max(max_input, i);
  std::vector<uint32_t> tet_of(size_t(max_input) + 1, kNoCell);
  for (uint32_t t = 0; t < mesh.num_tets(); ++t) tet_of[mesh.tet_input[t]] = t;
  std::vector<bool> seen(mesh.num_tets(), false);
  std::vector<uint32_t> out;
  out.reserve(cells.size());
  for (size_t k = 0; k < cells.size(); ++k) {
    const uint32_t c = cells[k];
    const uint32_t t = c < tet_of.size() ? tet_of[c] : kNoCell;
    if (t == kNoCell)
      return Status::Error("order[" + std::to_string(k) + "] = " + std::to_string(c) +
                           ": not a tetrahedron of the mesh (degenerate, not a volume cell, or "
                           "out of range)");
    if (seen[t])
      return Status::Error("order[" + std::to_string(k) + "] = " + std::to_string(c) +
                           ": listed twice");
    seen[t] = true;
    out.push_back(t);
  }
  return out;
}

Result<JobOutcome> RunJob(const std::string& job_file, const JobOptions& options) {
  Result<JobSpec> job = LoadJobFile(job_file);
  if (!job.ok()) return job.status();
  if (options.threads) job->threads = options.threads;
  if (!options.out_folder.empty()) SetOutputFolder(&job.value(), options.out_folder);
  RunOptions run;
  run.range = AllFrames(job->num_frames());
  run.resume = options.resume;
  run.quiet = options.quiet;
  run.tty = false;
  Result<RunOutcome> outcome = RunFlythrough(std::move(job).value(), run);
  if (!outcome.ok()) return outcome.status();
  JobOutcome out;
  out.exit_status = outcome->exit_status;
  out.manifest_path = outcome->manifest_path;
  for (const FrameRecord& f : outcome->manifest.frames) {
    if (f.resumed) ++out.frames_resumed;
    if (f.ok)
      ++out.frames_ok;
    else
      ++out.frames_failed;
  }
  return out;
}

}  // namespace xmpvo
