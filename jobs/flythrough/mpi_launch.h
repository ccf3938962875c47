// SPDX-License-Identifier: Apache-2.0
// Whether this process was started by an MPI launcher, read from the environment alone, so
// that a plain `xmpvo ...` never initialises MPI (and keeps its startup time).
//
// Launchers and what they set: Open MPI's mpirun/mpiexec OMPI_COMM_WORLD_SIZE and
// OMPI_COMM_WORLD_RANK; a PMIx server (`srun --mpi=pmix`, Open MPI 5's prterun) PMIX_RANK;
// PMI-1/PMI-2 (MPICH's hydra, `srun --mpi=pmi2`) PMI_SIZE and PMI_RANK. Slurm's srun with
// no MPI plugin sets only SLURM_STEP_NUM_TASKS/SLURM_PROCID: its tasks cannot talk to each
// other, which `unmanaged_tasks` reports so that `xmpvo run` can say how to launch it.
#pragma once

#include <cstdint>
#include <string>

namespace xmpvo {

struct MpiLaunch {
  bool launched = false;  // started by an MPI launcher: MPI_Init will find its peers
  std::string by;         // the variable that says so, for messages
  uint32_t size = 0;      // ranks, where the environment says (0: learnt at MPI_Init)
  uint32_t rank = 0;
  uint32_t unmanaged_tasks = 0;  // srun tasks without a process-management interface
};

MpiLaunch DetectMpiLaunch();

}  // namespace xmpvo
