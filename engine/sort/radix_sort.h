// SPDX-License-Identifier: Apache-2.0
// Stable LSD radix sort of (32-bit key, 32-bit value) pairs, ascending by key, parallel
// over chunks. Being stable, the result is unique and independent of the thread count.
#pragma once

#include <cstdint>
#include <vector>

namespace xmpvo {

// Sorts `values` by `keys` (both of the same length); `keys` is permuted alongside.
void RadixSortPairs(std::vector<uint32_t>& keys, std::vector<uint32_t>& values);

// The order-preserving 32-bit key of a float: a < b  <=>  FloatKey(a) < FloatKey(b)
// (NaN excluded).
inline uint32_t FloatKey(float f) {
  uint32_t u;
  static_assert(sizeof u == sizeof f);
  __builtin_memcpy(&u, &f, sizeof u);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

}  // namespace xmpvo
