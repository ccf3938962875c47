// SPDX-License-Identifier: Apache-2.0
// The frames of one `xmpvo run` shared among the ranks of an MPI job (built only where
// CMake found MPI: XMPVO_HAVE_MPI; C API only).
//
// Rank 0 is coordinator and worker. A server thread on rank 0 answers the other ranks'
// requests with batches of frames from one pool, while rank 0's own flow graph takes its
// frames from the same pool one at a time (a mutex, no MPI). A rank asks for a batch when
// its last one is used up; batches are guided, max(1, remaining / (2 * ranks *
// frames_in_flight)) frames, so they start large (few messages) and end with single frames
// (a slow frame near the end does not hold others back). Finished records travel to rank 0
// as JSON (FrameRecordJson) on the next request, the rest with a final message; rank 0 then
// has every record and writes the manifest. When a rank is interrupted (SIGINT/SIGTERM)
// it stops asking; when rank 0 is, it hands out no more frames.
//
// Messages (MPI_COMM_WORLD): tag 1, rank N -> 0, a JSON text {"records": [...]} and, in the
// last message of a rank, "final": RankInfoJson; tag 2, 0 -> rank N, the batch as uint32
// frame indices (none: no frames left). Collectives (Agree, ShareTodo, AgreeOnExit) are
// MPI_Iallreduce and MPI_Ibcast.
//
// No call blocks inside MPI: every wait polls (MPI_Test, MPI_Improbe) with a sleep that
// backs off to 1 ms, because Open MPI's blocking calls spin a core: rank 0's server thread,
// spinning in MPI_Mprobe on rank 0's core, halved its renderer (docs/design-notes.md).
//
// Threads: MPI_Init_thread asks for MPI_THREAD_MULTIPLE and accepts MPI_THREAD_SERIALIZED;
// every MPI call holds one mutex either way, released between polls. MPI_Finalize runs when
// the dispatcher is destroyed; Abort is MPI_Abort.
#pragma once

#include <memory>

#include "engine/util/status.h"
#include "jobs/flythrough/frame_dispatcher.h"
#include "jobs/flythrough/mpi_launch.h"

namespace xmpvo {

// Initialises MPI. An error (after MPI_Finalize) when MPI offers less than
// MPI_THREAD_SERIALIZED.
Result<std::unique_ptr<FrameDispatcher>> MakeMpiFrameDispatcher(const MpiLaunch& launch);

}  // namespace xmpvo
