// SPDX-License-Identifier: Apache-2.0
// FNV-1a, 64 bits: the content hashes of jobs (JobHash) and of order files (their sidecars).
// Not cryptographic; it tells a changed input or a damaged file from the one recorded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace xmpvo {

inline constexpr uint64_t kFnvOffset = 14695981039346656037ull;
inline constexpr uint64_t kFnvPrime = 1099511628211ull;

inline uint64_t Fnv1a(const void* data, size_t n, uint64_t h = kFnvOffset) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
  return h;
}

// 16 lower-case hex digits.
inline std::string HashHex(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace xmpvo
