// SPDX-License-Identifier: Apache-2.0
// Proof that the sanitizer run can fail (README, Reliability): built only with
// -DXMPVO_SANITIZE, each mode commits one error that ctest expects the sanitizers to
// report, under the very options and suppressions every test runs with.
//   leak-in-parallel  a leak inside a parallel loop's body, run on oneTBB's threads: the
//                     dependencies' suppressions (.ci/lsan.supp) must not hide it
//   overflow          signed integer overflow: UBSan must stop the process
//   heap-overflow     a read past a heap block: ASan must stop the process
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "engine/util/parallel.h"

// Each new block overwrites the last one's address here: it escapes (no allocation can be
// optimised away) and the blocks before are unreachable, i.e. leaked.
int* volatile g_last = nullptr;

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "";
  volatile int sink = 0;
  if (std::strcmp(mode, "leak-in-parallel") == 0) {
    xmpvo::ParallelFor(0, 64, 1, [&](int i) {
      int* block = new int[16 + i];  // never freed, on purpose
      block[0] = i;
      g_last = block;
    });
  } else if (std::strcmp(mode, "overflow") == 0) {
    volatile int big = 2147483647;
    sink = big + argc;  // argc >= 2
  } else if (std::strcmp(mode, "heap-overflow") == 0) {
    std::vector<int> v(8, 1);
    volatile size_t past = v.size();
    sink = v.data()[past];
  } else {
    std::fprintf(stderr, "usage: xmpvo_sanitizer_probe leak-in-parallel|overflow|heap-overflow\n");
    return 2;
  }
  std::printf("probe %s finished without a report (%d)\n", mode, int(sink));
  return 0;
}
