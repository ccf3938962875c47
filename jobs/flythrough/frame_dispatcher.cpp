// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/frame_dispatcher.h"

#include <cstdio>

#include "jobs/flythrough/mpi_launch.h"

#ifndef XMPVO_HAVE_MPI  // CMake defines it to 1 where MPI was found and XMPVO_WITH_MPI is on
#define XMPVO_HAVE_MPI 0
#endif
#if XMPVO_HAVE_MPI
#include "jobs/flythrough/mpi_frame_dispatcher.h"
#endif

namespace xmpvo {

void LocalFrameDispatcher::Start(const std::vector<uint32_t>& todo, uint32_t, RemoteRecord) {
  std::lock_guard<std::mutex> lock(mutex_);
  todo_ = todo;
  next_ = 0;
}

bool LocalFrameDispatcher::Next(uint32_t* index) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (next_ >= todo_.size()) return false;
  *index = todo_[next_++];
  return true;
}

Result<std::unique_ptr<FrameDispatcher>> MakeFrameDispatcher() {
  const MpiLaunch launch = DetectMpiLaunch();
#if XMPVO_HAVE_MPI
  if (launch.launched) return MakeMpiFrameDispatcher(launch);
#else
  if (launch.launched && launch.size > 1)
    return Status::Error("started as rank " + std::to_string(launch.rank) + " of " +
                         std::to_string(launch.size) + " by an MPI launcher (" + launch.by +
                         " is set), but this xmpvo was built without MPI, so every process "
                         "would render the whole job: run it without mpirun, or rebuild it "
                         "with MPI (install libopenmpi-dev; XMPVO_WITH_MPI is on by default)");
#endif
  if (launch.unmanaged_tasks && launch.rank == 0)
    std::fprintf(stderr,
                 "xmpvo: warning: srun started %u tasks without an MPI plugin, so they cannot "
                 "share the frames and each renders the whole job; use 'srun --mpi=pmix' (or "
                 "pmi2) or mpirun\n",
                 launch.unmanaged_tasks);
  return std::unique_ptr<FrameDispatcher>(std::make_unique<LocalFrameDispatcher>());
}

}  // namespace xmpvo
