// SPDX-License-Identifier: Apache-2.0
// The frame benchmark behind `xmpvo bench --frames N`: the first N frames of a flythrough
// job (default configs/default.json), each sorted, rendered and audited (every pixel, the
// job's audit mode) at every thread count, best of `repeat` runs; with a baseline binary
// (an older xmpvo), the same frames through its CLI (`render ... --audit --json` with the
// frame's camera, field, transfer function and background), interleaved with ours run for
// run, so that the ratios come from one machine in one run. The load average is read
// before and after; timings are never asserted by tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/util/status.h"

namespace xmpvo {

struct FrameBenchOptions {
  std::string job_file = "configs/default.json";
  uint32_t frames = 3;                   // N frames of the job (fewer if it has fewer):
  uint32_t frame_step = 1;               // frames 0, step, 2 step, ...
  std::vector<int> thread_counts{1, 2};  // each frame at each count
  uint32_t repeat = 3;                   // runs per (frame, threads, side); the best is kept
  std::string baseline;                  // an xmpvo binary to compare with; "" none
  bool progress = false;                 // one line per measurement on stderr
};

// The keys of one row (ours; with a baseline also base_* and the ratios x_* = base / ours):
//   frame, threads, sort_ms, render_ms, audit_ms, fragments, ns_per_fragment, rays,
//   ns_per_ray, terminated_pixels, skipped_fragments, empty_cells, violating_rays,
//   ambiguous_rays, fallback_rays, audit_all_hits_ms (the cross-check mode on the same
//   frame), x_walk (all-hits / walk), modes_agree (same counts), base_sort_ms, base_render_ms,
//   base_audit_ms, base_fragments, base_violating_rays, base_ambiguous_rays, x_sort, x_render,
//   x_audit, same_verdicts.
// The result: {machine, load_before, load_after, job, mesh, cells, size, baseline, repeat,
// rows: [...], summary: [{threads, median x_render, x_audit, x_sort}]}.
// Fails on bad options or inputs (`*input_error` set) or when the baseline cannot run.
Result<nlohmann::ordered_json> RunFrameBench(const FrameBenchOptions& options, bool* input_error);

// The rows as an aligned text table, with the machine and load above it.
std::string FrameBenchTable(const nlohmann::ordered_json& result);

}  // namespace xmpvo
