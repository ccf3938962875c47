// SPDX-License-Identifier: Apache-2.0
// The manifest of a flythrough run (`manifest.json` in the output folder): the job as
// resolved, the machine, totals, and one record per frame. Also what a frame's EXR carries
// in its header, so `--resume` can rebuild a frame's record from the file alone, and the
// merging of the manifests of `--frames` ranges (`xmpvo merge-manifests`).
//
// Layout (keys in this order):
//   xmpvo_version, job_file, job_hash, job (ResolvedJobJson), num_frames (of the whole job),
//   range {first, end, step} (null after a merge), merged_from [paths] (merges only),
//   machine {host, cores, threads, ranks[, per_rank [RankInfo...]]},
//   setup_s, pipeline_s, interrupted, complete,
//   totals {frames, ok, failed, rendered, resumed, audited, violating_frames, violating_rays,
//           cycle_frames, sort_ms, render_ms, audit_ms, frames_per_second},
//   frames [FrameRecord...] sorted by index.
// `ranks`: MPI ranks that shared the run (1 for a single process; manifests written before
// it existed read as 1). `per_rank` and each frame's `rank` appear in runs of several ranks
// (jobs/flythrough/frame_dispatcher.h); `host` and `threads` are then rank 0's.
// `complete`: every frame of the job is listed and ok. `frames_per_second`: frames rendered
// (not resumed) per second of pipeline time (summed over the runs of a merge).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/geometry/camera.h"
#include "engine/util/status.h"
#include "jobs/flythrough/frame_range.h"

namespace xmpvo {

struct FrameAudit {
  uint64_t rays = 0, rays_hit = 0, violating_rays = 0, violating_pairs = 0, ambiguous_rays = 0;
  uint32_t missing_cells = 0;
  double audit_ms = 0;
  uint32_t stride = 1;         // one ray per stride x stride pixels (1: every pixel)
  std::string mode = "walk";   // "walk" or "all-hits" (same verdicts)
  uint64_t fallback_rays = 0;  // walk: rays re-decided with all hits
};

struct FrameReference {  // splat image against the reference ray caster
  double rmse = 0, max_abs_error = 0, reference_ms = 0;
};

struct FrameRecord {
  uint32_t index = 0;
  std::string file;      // name inside the output folder (the order's in orders-only jobs)
  std::string order;     // its order file (output.orders), "" when none: JSON "order" or null
  bool ok = false;       // "status": "ok" or "failed"
  std::string reason;    // why it failed
  bool resumed = false;  // kept from an earlier run (--resume), not rendered by this one
  // The MPI rank that rendered it, in runs of several ranks.
  std::optional<uint32_t> rank;
  Camera camera;
  std::string method;
  double sort_ms = 0, render_ms = 0, write_ms = 0;
  uint64_t mpvo_arcs = 0, boundary_arcs = 0, facet_pairs_tested = 0;
  uint64_t exact_fallbacks = 0;  // this frame's sort's, counted per sort (work_counters.h)
  uint32_t cycles = 0, cycle_cells = 0, skipped_cells = 0;
  uint64_t cell_fragments = 0, covered_pixels = 0;
  // The splat compositor's savings (render/render_settings.h RenderStats); 0 in records
  // written before they were reported.
  uint64_t terminated_pixels = 0, skipped_fragments = 0, empty_cells = 0;
  std::optional<FrameAudit> audit;          // null when the frame is not audited
  std::optional<FrameReference> reference;  // with audit.compare_reference

  bool violating() const { return audit && (audit->violating_rays > 0 || audit->missing_cells); }
};

nlohmann::ordered_json FrameRecordJson(const FrameRecord& r);
// Reads a record written by FrameRecordJson; the error names `source` and the key.
Result<FrameRecord> FrameRecordFromJson(const nlohmann::json& j, const std::string& source);

// One rank of an MPI run.
struct RankInfo {
  uint32_t rank = 0;
  std::string host;
  uint32_t threads = 0;
  uint32_t frames = 0;  // frames it rendered (ok or failed)
  double setup_s = 0;   // its mesh load, topology, sorter and audit scene
  bool interrupted = false;
};

nlohmann::ordered_json RankInfoJson(const RankInfo& r);
Result<RankInfo> RankInfoFromJson(const nlohmann::json& j, const std::string& source);

struct Manifest {
  std::string job_file, job_hash;
  nlohmann::ordered_json job;  // resolved
  uint32_t num_frames = 0;
  std::optional<FrameRange> range;  // null for a merge
  std::vector<std::string> merged_from;
  std::string host;
  uint32_t cores = 0, threads = 0;
  uint32_t ranks = 1;
  std::vector<RankInfo> per_rank;  // runs of several ranks, by rank
  double setup_s = 0, pipeline_s = 0;
  bool interrupted = false;
  std::vector<FrameRecord> frames;  // sorted by index, each index once
};

nlohmann::ordered_json ManifestJson(const Manifest& m);
Result<Manifest> ManifestFromJson(const nlohmann::json& j, const std::string& source);
Result<Manifest> ReadManifest(const std::string& path);
// Atomic (temporary name and rename).
Status WriteManifest(const std::string& path, const Manifest& m);

// Merges the manifests of one job (same job_hash, else an error naming the file): frames
// by index; where two list the same frame, an ok record wins over a failed one, and the
// first one listed wins among equals. Timings add up; the machine is the first one's.
Result<Manifest> MergeManifests(const std::vector<Manifest>& parts,
                                const std::vector<std::string>& sources);

}  // namespace xmpvo
