// SPDX-License-Identifier: Apache-2.0
#include "engine/util/parallel.h"

#include <atomic>
#include <memory>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

namespace xmpvo {
namespace {

TEST(Parallel, ForVisitsEveryIndexOnce) {
  std::vector<std::atomic<int>> hits(100003);
  ParallelFor<size_t>(0, hits.size(), 64, [&](size_t i) { hits[i]++; });
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  ParallelFor<int>(5, 5, 1, [&](int) { FAIL(); });  // empty range
}

TEST(Parallel, ChunksCoverTheRangeDisjointly) {
  std::atomic<long> sum{0}, count{0};
  ParallelForChunks<long>(10, 1010, 7, [&](long lo, long hi) {
    EXPECT_LT(lo, hi);
    for (long i = lo; i < hi; ++i) sum += i, ++count;
  });
  EXPECT_EQ(count.load(), 1000);
  EXPECT_EQ(sum.load(), (10 + 1009) * 1000 / 2);
}

TEST(Parallel, SumIsIdenticalForAnyThreadCount) {
  auto run = [](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return ParallelSum<double, int>(0, 1000000, 1000, [](int lo, int hi) {
      double s = 0;
      for (int i = lo; i < hi; ++i) s += 1.0 / (1.0 + i);
      return s;
    });
  };
  const double one = run(1), two = run(2);
  EXPECT_EQ(one, two);  // bitwise: the reduction tree does not depend on scheduling
}

TEST(Parallel, ExceptionsPropagate) {
  EXPECT_THROW(ParallelFor<int>(0, 1000, 1,
                                [](int i) {
                                  if (i == 500) throw std::runtime_error("x");
                                }),
               std::runtime_error);
}

}  // namespace
}  // namespace xmpvo
