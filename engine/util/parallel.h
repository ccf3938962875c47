// SPDX-License-Identifier: Apache-2.0
// The one thin wrapper through which xmpvo runs parallel loops (Embree's parallel_for.h,
// pbrt's ParallelFor): blocked ranges with a grain size, the body called once per chunk
// (no std::function per element), exceptions and cancellation propagated by oneTBB.
// Every chunk runs with the caller's WorkCounters installed (work_counters.h), so counts
// made inside a loop go to the work that started it, whichever thread runs the chunk.
#pragma once

#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include "engine/util/work_counters.h"

namespace xmpvo {

// Calls body(lo, hi) on disjoint chunks covering [begin, end), in parallel.
template <class Index, class Body>
void ParallelForChunks(Index begin, Index end, Index grain, const Body& body) {
  if (end <= begin) return;
  WorkCounters* counters = CurrentWorkCounters();
  tbb::parallel_for(tbb::blocked_range<Index>(begin, end, grain < 1 ? Index(1) : grain),
                    [&](const tbb::blocked_range<Index>& r) {
                      ScopedWorkCounters scope(counters);
                      body(r.begin(), r.end());
                    });
}

// Calls body(i) for every i in [begin, end), in parallel.
template <class Index, class Body>
void ParallelFor(Index begin, Index end, Index grain, const Body& body) {
  ParallelForChunks(begin, end, grain, [&](Index lo, Index hi) {
    for (Index i = lo; i < hi; ++i) body(i);
  });
}

// Deterministic sum over [begin, end): chunks are combined in a fixed tree, so the result
// is the same for any thread count (tbb::parallel_deterministic_reduce).
template <class T, class Index, class Body>
T ParallelSum(Index begin, Index end, Index grain, const Body& chunk_sum) {
  if (end <= begin) return T{};
  WorkCounters* counters = CurrentWorkCounters();
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<Index>(begin, end, grain < 1 ? Index(1) : grain), T{},
      [&](const tbb::blocked_range<Index>& r, T acc) {
        ScopedWorkCounters scope(counters);
        return acc + chunk_sum(r.begin(), r.end());
      },
      [](T a, T b) { return a + b; });
}

// Runs f() with `counters` installed, isolated: while f waits for its parallel loops, this
// thread runs only their chunks, never a task of other work that would count into them.
template <class F>
void RunCounted(WorkCounters* counters, const F& f) {
  tbb::this_task_arena::isolate([&] {
    ScopedWorkCounters scope(counters);
    f();
  });
}

// Runs f() and g() in parallel.
template <class F, class G>
void ParallelInvoke(const F& f, const G& g) {
  WorkCounters* counters = CurrentWorkCounters();
  tbb::parallel_invoke(
      [&] {
        ScopedWorkCounters scope(counters);
        f();
      },
      [&] {
        ScopedWorkCounters scope(counters);
        g();
      });
}

}  // namespace xmpvo
