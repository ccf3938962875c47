// SPDX-License-Identifier: Apache-2.0
// RadixSortPairs against std::stable_sort (sizes 0 to 300000, duplicate-heavy and
// full-range keys, thread counts) and FloatKey against float order.
#include "engine/sort/radix_sort.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

namespace xmpvo {
namespace {

uint64_t Mix(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

enum class Keys { kFew, kFullRange, kHighBytes, kSorted, kReversed };

std::vector<uint32_t> MakeKeys(size_t n, Keys kind, uint64_t seed) {
  std::vector<uint32_t> k(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t r = uint32_t(Mix(seed));
    switch (kind) {
      case Keys::kFew:
        k[i] = r % 7 * 0x01010101u;
        break;  // 7 values, every byte differs
      case Keys::kFullRange:
        k[i] = r;
        break;
      case Keys::kHighBytes:
        k[i] = r & 0xFF000000u;
        break;
      case Keys::kSorted:
        k[i] = uint32_t(i / 3);
        break;
      case Keys::kReversed:
        k[i] = uint32_t((n - i) / 2);
        break;
    }
  }
  return k;
}

// RadixSortPairs on (keys, values = 0..n-1 shuffled) equals std::stable_sort by key.
void ExpectMatchesStableSort(const std::vector<uint32_t>& keys, uint64_t seed) {
  const size_t n = keys.size();
  std::vector<uint32_t> values(n);
  std::iota(values.begin(), values.end(), 0u);
  for (size_t i = n; i > 1; --i) std::swap(values[i - 1], values[Mix(seed) % i]);
  std::vector<std::pair<uint32_t, uint32_t>> expected(n);
  for (size_t i = 0; i < n; ++i) expected[i] = {keys[i], values[i]};
  std::stable_sort(expected.begin(), expected.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<uint32_t> k = keys, v = values;
  RadixSortPairs(k, v);
  ASSERT_EQ(k.size(), n);
  ASSERT_EQ(v.size(), n);
  size_t bad = 0, first_bad = n;
  for (size_t i = 0; i < n; ++i)
    if (k[i] != expected[i].first || v[i] != expected[i].second) {
      if (first_bad == n) first_bad = i;
      ++bad;
    }
  EXPECT_EQ(bad, 0u) << "first mismatch at " << first_bad << " of " << n;
}

TEST(RadixSort, MatchesStableSort) {
  for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(1000), size_t(300000)})
    for (Keys kind :
         {Keys::kFew, Keys::kFullRange, Keys::kHighBytes, Keys::kSorted, Keys::kReversed}) {
      SCOPED_TRACE("n = " + std::to_string(n) + ", key kind " + std::to_string(int(kind)));
      ExpectMatchesStableSort(MakeKeys(n, kind, 17 + n), 99 + n);
    }
}

TEST(RadixSort, SameResultForEveryThreadCount) {
  const std::vector<uint32_t> keys = MakeKeys(300000, Keys::kFew, 5);
  std::vector<uint32_t> values(keys.size());
  std::iota(values.begin(), values.end(), 0u);
  std::vector<uint32_t> k1 = keys, v1 = values, k2 = keys, v2 = values;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    RadixSortPairs(k1, v1);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    RadixSortPairs(k2, v2);
  }
  EXPECT_TRUE(k1 == k2);
  EXPECT_TRUE(v1 == v2);
}

TEST(RadixSort, ExtremeKeys) {
  std::vector<uint32_t> keys = {0xFFFFFFFFu, 0, 0x80000000u, 0x7FFFFFFFu,
                                0xFFFFFFFFu, 0, 1,           0xFFFFFFFEu};
  ExpectMatchesStableSort(keys, 3);
}

float Bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

TEST(FloatKey, OrderMatchesFloatOrder) {
  const float inf = std::numeric_limits<float>::infinity();
  const float denorm = std::numeric_limits<float>::denorm_min();
  const float max = std::numeric_limits<float>::max(), min = std::numeric_limits<float>::min();
  // Increasing.
  const std::vector<float> v = {-inf,  -max,   -1e20f,  -2.0f, -1.0f,
                                -0.5f, -min,   -denorm, 0.0f,  denorm,
                                min,   1e-30f, 0.5f,    1.0f,  std::nextafter(1.0f, 2.0f),
                                2.0f,  1e20f,  max,     inf};
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t j = 0; j < v.size(); ++j)
      EXPECT_EQ(FloatKey(v[i]) < FloatKey(v[j]), i < j) << v[i] << " vs " << v[j];
  // -0 and +0 compare equal as floats; their keys are adjacent with nothing between (so
  // they sort next to each other, -0 first).
  EXPECT_EQ(FloatKey(-0.0f) + 1, FloatKey(0.0f));
  EXPECT_LT(FloatKey(-denorm), FloatKey(-0.0f));
  EXPECT_LT(FloatKey(0.0f), FloatKey(denorm));
}

TEST(FloatKey, RandomFloatsSortLikeFloats) {
  uint64_t seed = 11;
  std::vector<float> f;
  while (f.size() < 100000) {
    const float x = Bits(uint32_t(Mix(seed)));
    if (!std::isnan(x)) f.push_back(x);
  }
  std::vector<float> by_key = f;
  std::sort(by_key.begin(), by_key.end(),
            [](float a, float b) { return FloatKey(a) < FloatKey(b); });
  for (size_t i = 0; i + 1 < by_key.size(); ++i) {
    ASSERT_LE(by_key[i], by_key[i + 1]) << "at " << i;
    if (by_key[i] < by_key[i + 1]) {
      ASSERT_LT(FloatKey(by_key[i]), FloatKey(by_key[i + 1]));
    }
  }
  // Radix sorting by the keys gives the same float order.
  std::vector<uint32_t> keys(f.size()), idx(f.size());
  for (size_t i = 0; i < f.size(); ++i) keys[i] = FloatKey(f[i]), idx[i] = uint32_t(i);
  RadixSortPairs(keys, idx);
  for (size_t i = 0; i + 1 < idx.size(); ++i) ASSERT_LE(f[idx[i]], f[idx[i + 1]]) << "at " << i;
}

}  // namespace
}  // namespace xmpvo
