// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/mpi_launch.h"

#include <algorithm>
#include <cstdlib>

namespace xmpvo {

namespace {

// A non-negative integer variable, or -1 when it is unset or not a number.
int64_t EnvNumber(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return -1;
  char* end = nullptr;
  const long long n = std::strtoll(v, &end, 10);
  return *end == '\0' && n >= 0 ? int64_t(n) : -1;
}

}  // namespace

MpiLaunch DetectMpiLaunch() {
  MpiLaunch l;
  struct Pair {
    const char *size, *rank;
  };
  // PMIx sets no size variable; under srun the step's task count is it.
  for (const Pair& p : {Pair{"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK"},
                        Pair{"PMI_SIZE", "PMI_RANK"}, Pair{"SLURM_STEP_NUM_TASKS", "PMIX_RANK"}}) {
    const int64_t rank = EnvNumber(p.rank);
    if (rank < 0) continue;
    l.launched = true;
    l.by = p.rank;
    l.rank = uint32_t(rank);
    l.size = uint32_t(std::max<int64_t>(EnvNumber(p.size), 0));
    return l;
  }
  const int64_t tasks = EnvNumber("SLURM_STEP_NUM_TASKS");
  if (tasks > 1 && EnvNumber("SLURM_PROCID") >= 0) {
    l.unmanaged_tasks = uint32_t(tasks);
    l.rank = uint32_t(EnvNumber("SLURM_PROCID"));
  }
  return l;
}

}  // namespace xmpvo
