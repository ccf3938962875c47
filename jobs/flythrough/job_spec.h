// SPDX-License-Identifier: Apache-2.0
// JobSpec: a flythrough job (`xmpvo run JOB.json`) as read from its JSON file, validated and
// with every default filled in. The keys are documented in configs/job.schema.json and the
// README ("Flythrough jobs"); everything but `mesh` has a default.
//
// Loading happens in two steps, both before any frame is rendered:
//  1. LoadJobFile / ParseJob: syntax, unknown keys, types, ranges, file existence (mesh,
//     transfer function), the output pattern, the camera path's frame count. Every error
//     names the job file and the JSON path of the value, e.g.
//     "job.json: camera.keyframes[3].eye: expected 3 numbers, e.g. [1, 2.5, -3], got ...".
//  2. ResolveAgainstMesh, once the mesh is loaded: the defaults that depend on it (orbit
//     centre and radius, the scalar field, the transfer function's range and unit length),
//     and a check that every frame's camera is usable.
// Relative paths: `mesh.path` and a transfer-function file are taken from the job file's
// folder (a job travels with its data); `output.folder` from the current folder.
#pragma once

#include "engine/audit/order_audit.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/geometry/camera.h"
#include "engine/geometry/camera_path.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/sort/sort_types.h"
#include "engine/util/status.h"
#include "render/image_io.h"
#include "render/render_settings.h"
#include "render/scalar_source.h"
#include "render/transfer_function.h"

namespace xmpvo {

struct MeshSpec {
  std::string path;      // as written in the job
  std::string resolved;  // `path` taken from the job file's folder (builtin: unchanged)
  std::string field;     // scalar to render; "" = the mesh's first field, else `distance`
  // How a cell field is rendered (mesh.cell_data); unset: constant, point fields first.
  std::optional<CellDataMode> cell_data;
  bool reorder = true;   // Hilbert renumbering of meshes read from files (LoadOptions)
};

// kNone: an orders-only job (output.orders), no image and no render cost.
enum class RendererKind { kSplat, kReference, kNone };

struct RenderSpec {
  uint32_t width = 640, height = 360;
  double fov_deg = 45;  // for keyframes and orbits without their own
  double min_transmittance = RenderSettings::kDefaultMinTransmittance;  // splat early stop
  TransferFunctionSpec transfer = DefaultTransferFunction();
  std::string transfer_file;                    // as written; "" when inline or default
  std::string transfer_file_resolved;           // taken from the job file's folder
  std::array<float, 4> background{0, 0, 0, 0};  // premultiplied RGBA (transparent)
  ExrPixelType pixel_type = ExrPixelType::kHalf;
  RendererKind renderer = RendererKind::kSplat;
};

// A job's audit samples one ray per 2 x 2 pixels unless it asks for every pixel
// ("rays": "pixels"): a quarter of the audit's cost, and on the default job it finds the
// approximate orders' violations on every frame the every-pixel audit does (README, Flythrough
// jobs). The sampled rays are the pixels' own, so each sampled verdict is the full audit's.
inline constexpr uint32_t kDefaultAuditStride = 2;

struct AuditSpec {
  uint32_t every = 1;   // audit frames whose index is a multiple; 0 = never
  uint64_t rays = 0;    // 0 = through pixel centres (stride); else about this many, same frustum
  uint32_t stride = kDefaultAuditStride;  // with rays = 0: one ray per stride x stride pixels
  AuditMode mode = AuditMode::kWalk;  // kAllHits: the cross-check, same verdicts, slower
  bool fail_on_violation = true;      // exit 3 at the end when an audited frame has violations
  bool compare_reference = false;     // also render the reference image and record the error
};

struct OutputSpec {
  std::string folder;    // as written; default "out/<job file name without .json>"
  std::string resolved;  // absolute (relative folders are taken from the current folder)
  std::string pattern = "frame_%04d.exr";  // exactly one %d or %0Nd, ends in .exr, no '/'
  bool png = false;                        // also an 8-bit PNG preview per frame (sRGB)
  // Per frame, its order as a .npy file (engine/sort/order_file.h) with a sidecar
  // "<name>.json" naming the job hash and the frame's record: the file name pattern
  // (one %d or %0Nd, ends in .npy), or "" for none. `true` in a job means kDefaultOrders.
  std::string orders;
};

inline constexpr const char* kDefaultOrders = "order_%04d.npy";

struct JobSpec {
  std::string job_file;  // as given on the command line
  std::string job_dir;   // its folder, for relative input paths
  std::string description;
  MeshSpec mesh;
  CameraPathSpec camera;
  SortParams sort;
  RenderSpec render;
  AuditSpec audit;
  OutputSpec output;
  uint32_t threads = 0;           // 0 = all cores
  uint32_t frames_in_flight = 0;  // 0 = 2 (kDefaultFramesInFlight in jobs/flythrough/flythrough.h)

  uint32_t num_frames() const { return CameraFrameCount(camera); }
  bool audited(uint32_t frame) const { return audit.every != 0 && frame % audit.every == 0; }
  // The file name of frame `index` in the output folder (the pattern filled in).
  std::string FrameFileName(uint32_t index) const;
  std::string FramePath(uint32_t index) const;
  bool writes_images() const { return render.renderer != RendererKind::kNone; }
  bool writes_orders() const { return !output.orders.empty(); }
  // The order file of frame `index` (output.orders filled in), and its path; "" without.
  std::string OrderFileName(uint32_t index) const;
  std::string OrderPath(uint32_t index) const;
};

// Step 1 (see the file comment). `job_file` names the job in messages and its folder is
// where relative input paths start.
Result<JobSpec> ParseJob(const nlohmann::json& job, const std::string& job_file);
Result<JobSpec> ParseJobText(const std::string& text, const std::string& job_file);
Result<JobSpec> LoadJobFile(const std::string& job_file);
// Sets output.folder (relative to the current folder), e.g. for `xmpvo run --out DIR`.
void SetOutputFolder(JobSpec* job, const std::string& folder);

// Step 2: fills the mesh-dependent defaults into `job` (orbit centre and radius, the
// scalar's name, the transfer function's range and unit length) and checks that every
// frame's camera is usable. Returns the scalar and transfer function frames render with.
struct RenderInputs {
  ScalarSource scalar;
  TransferFunction transfer;
};
Result<RenderInputs> ResolveAgainstMesh(const TetMesh& mesh, JobSpec* job);

// The job with every key present and every default filled in; input paths absolute. It
// is itself a valid job file (ParseJob accepts it and gives the same job).
nlohmann::ordered_json ResolvedJobJson(const JobSpec& job);

// A 16-hex-digit hash (FNV-1a, 64 bits) of what decides a frame's pixels and its record:
// the mesh's content (positions, cells, the rendered scalar), the scalar's name, the camera
// path, the sorter, the render settings and the audit settings. Not the paths, the output
// settings, threads or fail_on_violation. Frames record it, so `--resume` only keeps
// frames of the same job.
std::string JobHash(const JobSpec& job, const TetMesh& mesh, const std::vector<float>& scalar);

// "frame_%04d.exr" style: false (and why) unless there is exactly one %d or %0Nd (N < 10),
// other '%' only as "%%", no path separator, and the name ends in `extension`.
bool ValidFramePattern(const std::string& pattern, std::string* why,
                       const std::string& extension = ".exr");
std::string FormatFramePattern(const std::string& pattern, uint32_t index);

}  // namespace xmpvo
