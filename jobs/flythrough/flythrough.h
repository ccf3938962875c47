// SPDX-License-Identifier: Apache-2.0
// The flythrough pipeline behind `xmpvo run`: one oneTBB flow graph per run,
//
//   frames -> limiter -> camera -> sort -+-> audit  --+-> join (by frame) -> write
//                ^                       +-> render --+                      |
//                +---------------- one frame leaves ------------------------+
//
// The limiter bounds the frames in flight (memory: each holds an order, an image and an
// audit's rays), so a long path runs in constant memory. The mesh, its topology, the sorter
// (with its view-independent preprocessing), the OrderAudit and the reference renderer are
// built once and shared by every frame; the graph and the parallel loops inside sorting
// (per box), auditing and rendering (per tile) run in one tbb::task_arena sized by the
// job's thread count. Orders and images do not depend on the thread count.
//
// Frames go to `<output folder>/<pattern>` through a temporary name and a rename (WriteExr),
// with their header naming the job hash, the frame index and the frame's manifest record;
// the manifest is written the same way when the run ends, also after Ctrl-C (the frames in
// flight finish first). With `resume`, a frame whose EXR reads back with this job's hash
// is kept, its record taken from the file, and not rendered again. With output.orders, each
// frame's order goes to a .npy file and then its sidecar (job hash, size, checksum, record);
// --resume keeps a frame only when its order matches its sidecar too. An orders-only job
// (render.renderer "none") renders and writes no image; its record comes from the sidecar.
//
// Cost of a frame with an audit: the audit and the splat render take almost all of it (inside
// a mesh a pixel meets many cells), the sort very little (figures: docs/design-notes.md).
//
// MPI (`mpirun -np P xmpvo run JOB.json`, RunOptions::dispatcher,
// jobs/flythrough/frame_dispatcher.h): every rank loads the mesh and builds its topology, sorter
// and audit scene once, and runs this same graph with its own cores; only the input node's source
// differs: rank 0 hands out frames in guided batches on request (a slow frame does not hold up the
// others) and collects the records. Setup errors are agreed among ranks before any frame (every
// rank returns the same error), the resume scan is rank 0's, and rank 0 alone prints and writes the
// manifest (machine.ranks, machine.per_rank, each frame's rank). A frame's pixels do not depend on
// the rank or the thread count that rendered it. A rank killed outright leaves its frames in flight
// unwritten (never truncated: temporary name and rename), mpirun ends the others, and `--resume`
// renders what is missing.
//
// Coherence between frames (RunOptions::coherent): each frame is sorted with
// VisibilitySorter::SortAlong and a sort state that served a nearby frame before (one state per
// frame being sorted at a time), which reuses the face classification of the frames it
// sorted, evaluating only the cells the eye's move may have changed
// (engine/sort/face_coherence.h); the order is still exactly Sort's, a function of the camera
// alone, so it depends on no chunking or schedule.
//
// Test hook (not for users): the environment variable XMPVO_TEST_STOP_AFTER=kill:N or
// int:N makes the process raise SIGKILL or SIGINT on itself right after its N-th frame is
// written, to test interrupted runs and --resume (under mpirun: each rank after its own N-th).
#pragma once

#include <cstdint>
#include <string>

#include "engine/util/exit_status.h"
#include "engine/util/status.h"
#include "jobs/flythrough/frame_range.h"
#include "jobs/flythrough/job_spec.h"
#include "jobs/flythrough/manifest.h"

namespace xmpvo {

class FrameDispatcher;

struct RunOptions {
  FrameRange range;  // which frames (validated against the job)
  bool resume = false;
  bool quiet = false;  // only failures and the summary
  // Sort with VisibilitySorter::SortAlong (SortStates in flythrough.cpp): the same orders,
  // a different cost. Off by default: on 96-frame paths through 1M cells it costs more than
  // it saves (README, Performance).
  bool coherent = false;
  bool tty = false;  // draw a progress bar
  // Stop after resolving the job against its mesh (outcome.manifest.job and job_hash set,
  // nothing written, the output folder not created).
  bool check_only = false;
  // Where the frames come from (jobs/flythrough/frame_dispatcher.h): null for this process alone;
  // an MPI dispatcher shares them among ranks, and only rank 0's outcome has a manifest.
  FrameDispatcher* dispatcher = nullptr;
};

// Frames in flight when the job says 0. A frame already runs its audit and render side by
// side with parallel loops inside both; 1 and 2 frames in flight measured equal within
// noise, 3 slower (memory traffic; docs/design-notes.md), so 2, which also hides one
// frame's sequential parts (the topological sort, the EXR write) behind another's parallel
// work.
inline constexpr uint32_t kDefaultFramesInFlight = 2;

struct RunOutcome {
  Manifest manifest;
  std::string manifest_path;
  std::string manifest_error;  // the manifest could not be written (then the status is 1)
  // 130 interrupted, else 1 when a frame failed, else 3 when an audited frame has violating
  // rays and the job says fail_on_violation, else 0.
  int exit_status = 0;
};

// The manifest's file name: manifest.json for the whole job, manifest_frames_A-B.json
// (and _stepS) for a part of it, so parts run into one folder do not overwrite each other.
std::string ManifestFileName(const FrameRange& range, uint32_t num_frames);

// Runs `job` (validated by LoadJobFile). An error is bad input found before the first
// frame (output folder, mesh, field, transfer function, cameras): nothing was rendered.
// Frame failures are recorded in the manifest, not returned as errors.
Result<RunOutcome> RunFlythrough(JobSpec job, const RunOptions& options);

}  // namespace xmpvo
