// SPDX-License-Identifier: Apache-2.0
// `xmpvo run JOB.json`: the flythrough job (jobs/flythrough/flythrough.h).
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <memory>

#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "jobs/flythrough/flythrough.h"
#include "jobs/flythrough/frame_dispatcher.h"
#include "jobs/flythrough/job_spec.h"
#include "jobs/flythrough/mpi_launch.h"
#include "jobs/flythrough/progress.h"

namespace xmpvo {

namespace {

// The job and its options, from the command line.
Status ReadRun(const Args& args, JobSpec* job, RunOptions* options) {
  const std::string job_file = args.positional()[0];
  Result<JobSpec> loaded = LoadJobFile(job_file);
  if (!loaded.ok()) return loaded.status();
  *job = std::move(loaded).value();
  if (args.Has("threads")) job->threads = uint32_t(args.GetInt("threads", 0, 0, 4096).value());
  if (args.Has("out")) {
    if (args.Get("out").empty()) return Status::Error("--out: give a folder");
    SetOutputFolder(job, args.Get("out"));
  }
  if (args.Has("audit-stride")) {
    Result<int64_t> stride = args.GetInt("audit-stride", 1, 1, 4096);
    if (!stride.ok()) return stride.status();
    job->audit.rays = 0;  // a stride samples the pixels
    job->audit.stride = uint32_t(stride.value());
  }
  if (args.Has("audit-mode")) {
    Result<AuditMode> mode = ParseAuditMode(args.Get("audit-mode"));
    if (!mode.ok()) return Status::Error("--audit-mode: " + mode.message());
    job->audit.mode = mode.value();
  }
  const uint32_t num_frames = job->num_frames();
  options->range = AllFrames(num_frames);
  if (args.Has("frames")) {
    Result<FrameRange> range = ParseFrameRange(args.Get("frames"), num_frames);
    if (!range.ok()) return Status::Error(job_file + ": " + range.message());
    options->range = range.value();
  }
  options->resume = args.Has("resume");
  options->quiet = args.Has("quiet");
  options->coherent = args.Has("coherent");
  options->tty = isatty(STDERR_FILENO) != 0;
  options->check_only = args.Has("check");
  return Status::Ok();
}

// One rank's part (every rank of an MPI run calls the dispatcher's collective steps in the
// same order, whatever fails); only rank 0 prints.
int RunJob(const Args& args, FrameDispatcher& dispatcher) {
  const bool lead = dispatcher.rank() == 0;
  const std::string job_file = args.positional()[0];
  JobSpec job;
  RunOptions options;
  if (Status st = dispatcher.Agree(ReadRun(args, &job, &options)); !st.ok())
    return lead ? BadInput(st.message()) : kExitBadInput;
  options.dispatcher = &dispatcher;
  if (!lead) {  // rank 0 reports every rank's frames
    options.quiet = true;
    options.tty = false;
  }
  Result<RunOutcome> outcome = RunFlythrough(std::move(job), options);
  if (!outcome.ok()) return lead ? BadInput(outcome.message()) : kExitBadInput;
  if (!lead) return outcome->exit_status;
  const Manifest& m = outcome->manifest;
  if (options.check_only) {
    nlohmann::ordered_json j;
    j["job_file"] = m.job_file;
    j["job_hash"] = m.job_hash;
    j["num_frames"] = m.num_frames;
    j["job"] = m.job;
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  if (!outcome->manifest_error.empty())
    std::fprintf(stderr, "xmpvo: error: cannot write the manifest: %s\n",
                 outcome->manifest_error.c_str());
  const nlohmann::ordered_json mj = ManifestJson(m);
  const nlohmann::ordered_json& t = mj["totals"];
  if (args.Has("json")) {
    nlohmann::ordered_json j;
    j["manifest"] = outcome->manifest_path;
    if (!outcome->manifest_error.empty()) j["manifest_error"] = outcome->manifest_error;
    j["exit_status"] = outcome->exit_status;
    j["complete"] = mj["complete"];
    j["interrupted"] = m.interrupted;
    j["setup_s"] = m.setup_s;
    j["pipeline_s"] = m.pipeline_s;
    j["totals"] = t;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf(
        "%s: %u frames ok, %u failed, %u kept from an earlier run; %u rendered in %s "
        "(%.2f frames/s, setup %s)\n",
        job_file.c_str(), t["ok"].get<uint32_t>(), t["failed"].get<uint32_t>(),
        t["resumed"].get<uint32_t>(), t["rendered"].get<uint32_t>(),
        FormatSeconds(m.pipeline_s).c_str(), t["frames_per_second"].get<double>(),
        FormatSeconds(m.setup_s).c_str());
    if (t["audited"].get<uint32_t>())
      std::printf("audit: %u frames audited, %u with cells out of order (%llu violating rays)\n",
                  t["audited"].get<uint32_t>(), t["violating_frames"].get<uint32_t>(),
                  static_cast<unsigned long long>(t["violating_rays"].get<uint64_t>()));
    if (t["cycle_frames"].get<uint32_t>())
      std::printf("cycles: %u frames have a cyclic behind relation (no exact order exists)\n",
                  t["cycle_frames"].get<uint32_t>());
    // A manifest that could not be written is not claimed (a full disk once did).
    const bool written = outcome->manifest_error.empty();
    if (written)
      std::printf("manifest: %s%s\n", outcome->manifest_path.c_str(),
                  m.interrupted ? " (interrupted: run again with --resume to finish)" : "");
    else
      std::printf("manifest: NOT written (%s); free space and run again with --resume\n",
                  outcome->manifest_path.c_str());
    if (t["failed"].get<uint32_t>())
      std::printf("%u frames failed (reasons %s); exit status 1\n", t["failed"].get<uint32_t>(),
                  written ? "in the manifest" : "above");
    else if (!written)
      std::printf("exit status 1: the manifest could not be written\n");
    else if (outcome->exit_status == kExitViolations)
      std::printf("exit status 3: an audited frame has cells out of order (fail_on_violation)\n");
  }
  return outcome->exit_status;
}

int RunRun(const Args& args) {
  Result<std::unique_ptr<FrameDispatcher>> dispatcher = MakeFrameDispatcher();
  if (!dispatcher.ok()) {
    // Several processes hit this alike; the first says why.
    if (DetectMpiLaunch().rank == 0) BadInput(dispatcher.message());
    return kExitBadInput;
  }
  FrameDispatcher& d = *dispatcher.value();
  int status = kExitInternal;
  try {
    status = RunJob(args, d);
  } catch (const std::exception& e) {
    if (d.ranks() == 1) throw;  // main reports it, as for every command
    std::fprintf(stderr, "xmpvo: internal error: rank %u: %s\n", d.rank(), e.what());
    d.Abort(kExitInternal);  // the other ranks would wait for this one forever
  }
  // The exit status of every rank is rank 0's, so that mpirun and srun report that one.
  return d.AgreeOnExit(status);
}

}  // namespace

const Command& RunCommand() {
  static const Command command{
      {"run",
       "Run a flythrough job: sort, audit and render every frame of a camera path to EXR.",
       "JOB.json [--resume] [--frames A:B[:S]] [--out DIR] [--coherent] [--check] [--quiet] "
       "[--json]",
       "The job file (JSON; keys in configs/job.schema.json, examples in configs/) names the\n"
       "mesh, the camera path, the sorter, the render and audit settings and the output. Every\n"
       "key but the mesh has a default. Relative mesh and transfer-function paths are taken "
       "from\n"
       "the job file's folder, the output folder from the current folder.\n"
       "The output folder gets frame_0000.exr, ... (output.pattern) and manifest.json (the job "
       "as\n"
       "resolved, the machine, totals, one record per frame); a --frames part writes\n"
       "manifest_frames_A-B.json instead, to be merged with 'xmpvo merge-manifests'.\n"
       "Ctrl-C finishes the frames in flight and writes the manifest; --resume then keeps every\n"
       "frame whose EXR reads back with this job's hash.\n"
       "Under mpirun (or srun --mpi=pmix) the ranks share the frames: each loads the mesh and\n"
       "uses its cores (threads 0: the cores it may run on, shared among the ranks of one\n"
       "machine); rank 0 prints, writes the manifest and gives the exit status of every rank.\n"
       "Exit status: 0, 1 when a frame failed (I/O), 2 bad job (nothing rendered), 3 when an\n"
       "audited frame has cells out of order and audit.fail_on_violation is true, 130 "
       "interrupted.",
       {{"resume", "", "keep the frames already written by this job; render the rest"},
        {"frames", "A:B[:S]",
         "render frames A, A+S, ... below B only (half-open; A or B may be left out)"},
        {"out", "DIR", "output folder instead of the job's output.folder"},
        {"coherent", "",
         "sort each frame reusing a nearby frame's face classification (the same orders; "
         "faster only when consecutive eyes are very close: see the README)"},
        {"check", "", "validate the job and its mesh, print the resolved job, render nothing"},
        {"quiet", "", "no progress output, only failures and the summary"},
        {"audit-stride", "N",
         "audit one ray per N x N pixels (overrides the job's audit.rays; a job without: 2)"},
        {"audit-mode", "MODE", "walk (default) or all-hits: the audit's method, same verdicts"},
        {"json", "", "print the summary as one JSON object"}},
       1,
       1},
      RunRun};
  return command;
}

}  // namespace xmpvo
