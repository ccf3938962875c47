// SPDX-License-Identifier: Apache-2.0
// Where a flythrough run's frames come from, and where their records go: the one seam
// between RunFlythrough (jobs/flythrough/flythrough.h) and the processes that share a job.
//
// LocalFrameDispatcher is a single-process run: it hands out the frames to render in
// order, and every collective step is the identity. MpiFrameDispatcher
// (jobs/flythrough/mpi_frame_dispatcher.h, built only with MPI) shares them among the ranks of an
// MPI job: rank 0 hands out batches on request and collects every rank's records.
//
// Every rank of a run calls the collective members (Agree, ShareTodo, Start, Finish,
// AgreeOnExit) in the same order, so a step that fails on one rank fails on all of them
// instead of leaving the others waiting.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/util/status.h"
#include "jobs/flythrough/manifest.h"

namespace xmpvo {

class FrameDispatcher {
 public:
  // Receives, on rank 0, a frame record another rank sent (from a server thread, while
  // rank 0's own frames are being rendered; never two calls at a time).
  using RemoteRecord = std::function<void(FrameRecord)>;

  virtual ~FrameDispatcher() = default;

  virtual uint32_t rank() const = 0;
  virtual uint32_t ranks() const = 0;
  virtual uint32_t ranks_on_node() const = 0;  // ranks sharing this machine, this one included

  // Collective. Ok when `local` is Ok on every rank; otherwise, on every rank, the error of
  // the lowest failing rank ("rank N: " in front when N is not 0).
  virtual Status Agree(const Status& local) = 0;
  // Collective. Rank 0's list replaces the others' (the frames left after a resume scan).
  virtual void ShareTodo(std::vector<uint32_t>* todo) = 0;
  // Collective. Begins handing out `todo` (rank 0's, as shared). `frames_in_flight` sizes
  // the batches; `on_remote` gets the other ranks' records on rank 0.
  virtual void Start(const std::vector<uint32_t>& todo, uint32_t frames_in_flight,
                     RemoteRecord on_remote) = 0;
  // The next frame this process renders; false when there is none left for it.
  // Thread-safe (called by the flow graph's input node).
  virtual bool Next(uint32_t* index) = 0;
  // A frame this process finished (written or failed). Thread-safe.
  virtual void Finished(const FrameRecord& record) = 0;
  // Collective, once this process's graph has drained: the records not sent yet go to
  // rank 0, which waits for every rank. Rank 0 gets every rank's summary (by rank; its own
  // is `mine`), the others an empty list.
  virtual std::vector<RankInfo> Finish(const RankInfo& mine) = 0;
  // Collective: rank 0's exit status, on every rank.
  virtual int AgreeOnExit(int status) = 0;
  // Ends every rank of the job with `status` (a fatal error on one rank must not leave the
  // others waiting). A single process does nothing and the caller returns as usual.
  virtual void Abort(int status) = 0;
};

// A single process: the frames in order; every collective step is the identity.
class LocalFrameDispatcher final : public FrameDispatcher {
 public:
  uint32_t rank() const override { return 0; }
  uint32_t ranks() const override { return 1; }
  uint32_t ranks_on_node() const override { return 1; }
  Status Agree(const Status& local) override { return local; }
  void ShareTodo(std::vector<uint32_t>*) override {}
  void Start(const std::vector<uint32_t>& todo, uint32_t, RemoteRecord) override;
  bool Next(uint32_t* index) override;
  void Finished(const FrameRecord&) override {}
  std::vector<RankInfo> Finish(const RankInfo& mine) override { return {mine}; }
  int AgreeOnExit(int status) override { return status; }
  void Abort(int) override {}

 private:
  std::mutex mutex_;
  std::vector<uint32_t> todo_;
  size_t next_ = 0;
};

// The dispatcher for this process: MPI's when an MPI launcher started it
// (jobs/flythrough/mpi_launch.h) and xmpvo was built with MPI, else the local one. Errors: MPI
// without thread support; several ranks launched but no MPI in this build (each would run the whole
// job).
Result<std::unique_ptr<FrameDispatcher>> MakeFrameDispatcher();

}  // namespace xmpvo
