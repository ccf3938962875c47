// SPDX-License-Identifier: Apache-2.0
// xmpvo's stable facade: what a program needs to load or build a mesh, sort its cells for
// a view, audit an order, render a frame and run a flythrough job, without the CLI.
//
//   #include <xmpvo/xmpvo.h>
//   xmpvo::Result<xmpvo::Volume> v = xmpvo::Volume::Load("spx.vtk");
//   xmpvo::Result<xmpvo::Camera> cam = v->Frame({});            // like ParaView's reset camera
//   xmpvo::Result<xmpvo::Image> img = v->Render(cam.value());   // exact order, splats
//
// Every fallible call returns a Result whose message names the file, cell or option and
// the fix (the same messages as the CLI); nothing here throws or aborts on bad input.
// A Volume is thread-safe: Sort, Audit and Render may run concurrently; the topology,
// sorters and ray-casting scenes are built on first need and then shared.
// Only XMPVO_-prefixed macros come with these headers. A program makes one
// `xmpvo::WorkerThreads` at the top of main() (engine/util/worker_threads.h): it joins the
// worker threads the library's parallel loops start before the program exits.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/audit/order_audit.h"
#include "engine/geometry/camera.h"
#include "engine/geometry/camera_framing.h"
#include "engine/io/cell_arrays.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/sort/sort_types.h"
#include "engine/util/status.h"
#include "engine/util/worker_threads.h"
#include "render/image.h"
#include "render/render_settings.h"
#include "render/transfer_function.h"
#include "xmpvo/version.h"

namespace xmpvo {

// The version of the library linked (XMPVO_VERSION_STRING is the headers').
const char* LibraryVersion();

struct RenderOptions {
  std::string field;  // scalar (render/scalar_source.h); empty: the first field, else `distance`
  std::optional<CellDataMode> cell_data;  // a cell field constant per cell or averaged
  TransferFunctionSpec transfer = DefaultTransferFunction();
  std::array<float, 4> background{0, 0, 0, 0};  // premultiplied RGBA
  SortParams sort;                              // how the composited order is made
  bool reference = false;  // ray cast with Embree instead of sorting and splatting
};

class Volume {
 public:
  // A file or `builtin:SCENE[,key=value...]` (engine/io/mesh_io.h).
  static Result<Volume> Load(const std::string& spec, const LoadOptions& options = {});
  // VTK-style arrays (engine/io/cell_arrays.h); cell input indices are array positions.
  static Result<Volume> FromArrays(const CellArrays& arrays);
  // A mesh made by FinishMesh or a reader.
  static Volume FromMesh(TetMesh mesh);

  const TetMesh& mesh() const;

  // A camera that frames the whole mesh (engine/geometry/camera_framing.h).
  Result<Camera> Frame(const CameraFraming& framing) const;

  // The order of the tets (TetMesh indices), back to front. Fails on a mesh whose
  // topology cannot be built (non-manifold), an unusable camera or an eye outside the exact
  // predicates' domain (engine/geometry/predicates.h).
  Result<SortResult> Sort(const View& view, const SortParams& params = {}) const;

  // OrderAudit::Run on this mesh (its scene built on first use).
  Result<AuditResult> Audit(const std::vector<uint32_t>& order_tets, const AuditRays& rays) const;

  // Sorts for the camera (or ray casts the reference) and renders one frame.
  Result<Image> Render(const Camera& camera, const RenderOptions& options = {},
                       RenderStats* stats = nullptr, SortStats* sort_stats = nullptr) const;

  // Tet indices <-> input cell indices (TetMesh::tet_input), for orders users keep.
  std::vector<uint32_t> InputCells(const std::vector<uint32_t>& order_tets) const;
  // Fails on an index that is no tet of the mesh or one listed twice.
  Result<std::vector<uint32_t>> TetsOfInputCells(const std::vector<uint32_t>& cells) const;

  Volume(Volume&&) noexcept;
  Volume& operator=(Volume&&) noexcept;
  ~Volume();

 private:
  struct Impl;
  explicit Volume(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct JobOptions {
  std::string out_folder;  // empty: the job's output.folder
  uint32_t threads = 0;    // 0: the job's (or all cores)
  bool resume = false;     // keep frames an earlier run of the same job wrote
  bool quiet = true;       // no per-frame lines on stderr
};

struct JobOutcome {
  int exit_status = 0;  // as `xmpvo run`: 0, 1 a frame failed, 3 violations, 130 interrupted
  std::string manifest_path;
  uint32_t frames_ok = 0, frames_failed = 0, frames_resumed = 0;
};

// Runs a flythrough job file (configs/job.schema.json) in this process. Errors are bad
// input found before the first frame; frame failures are in the manifest and the outcome.
Result<JobOutcome> RunJob(const std::string& job_file, const JobOptions& options = {});

}  // namespace xmpvo
