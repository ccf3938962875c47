// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/radix_sort.h"

#include <algorithm>
#include <array>

#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {
constexpr int kDigitBits = 11;
constexpr uint32_t kBuckets = 1u << kDigitBits;
constexpr size_t kMinChunk = 1 << 16;
}  // namespace

void RadixSortPairs(std::vector<uint32_t>& keys, std::vector<uint32_t>& values) {
  XMPVO_CHECK_EQ(keys.size(), values.size());
  const size_t n = keys.size();
  if (n < 2) return;
  const size_t threads = size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
  const size_t chunks = std::clamp<size_t>(n / kMinChunk, 1, 4 * threads);
  const size_t chunk_len = (n + chunks - 1) / chunks;
  std::vector<uint32_t> keys2(n), values2(n);
  std::vector<uint32_t> hist(chunks * kBuckets);

  for (int shift = 0; shift < 32; shift += kDigitBits) {
    // Skip a digit on which every key agrees (common for distances in a small range).
    ParallelFor<size_t>(0, chunks, 1, [&](size_t c) {
      uint32_t* h = &hist[c * kBuckets];
      std::fill(h, h + kBuckets, 0u);
      const size_t lo = c * chunk_len, hi = std::min(n, lo + chunk_len);
      for (size_t i = lo; i < hi; ++i) ++h[(keys[i] >> shift) & (kBuckets - 1)];
    });
    const uint32_t first_digit = (keys[0] >> shift) & (kBuckets - 1);
    uint64_t same = 0;
    for (size_t c = 0; c < chunks; ++c) same += hist[c * kBuckets + first_digit];
    if (same == n) continue;
    // Exclusive prefix over (bucket, chunk): chunk c's share of bucket b starts after all
    // smaller buckets and after the earlier chunks' share of b. This keeps it stable.
    uint32_t running = 0;
    for (uint32_t b = 0; b < kBuckets; ++b)
      for (size_t c = 0; c < chunks; ++c) {
        const uint32_t count = hist[c * kBuckets + b];
        hist[c * kBuckets + b] = running;
        running += count;
      }
    ParallelFor<size_t>(0, chunks, 1, [&](size_t c) {
      uint32_t* h = &hist[c * kBuckets];
      const size_t lo = c * chunk_len, hi = std::min(n, lo + chunk_len);
      for (size_t i = lo; i < hi; ++i) {
        const uint32_t pos = h[(keys[i] >> shift) & (kBuckets - 1)]++;
        keys2[pos] = keys[i];
        values2[pos] = values[i];
      }
    });
    keys.swap(keys2);
    values.swap(values2);
  }
}

}  // namespace xmpvo
