// SPDX-License-Identifier: Apache-2.0
// ValueType: the scalar type of one value of a binary array in VTK's file formats (legacy
// .vtk and XML .vtu name them differently, their lookups stay in each reader), and loading
// one such value from raw bytes as double or int64.
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "engine/io/byte_reader.h"

namespace xmpvo {

enum class ValueKind : uint8_t { kBit, kInt, kUInt, kFloat };  // kBit: legacy files only

struct ValueType {
  ValueKind kind = ValueKind::kFloat;
  int size = 4;  // bytes (0 for kBit)
};

// One value of type T at p, byte-swapped when `swap`.
template <class T>
T LoadValue(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return swap ? ByteReader::ByteSwap(v) : v;
}

// An integer of t.size bytes (1, 2, 4, else 8), signed for kInt, as R (double or int64_t).
// A uint64 above the int64 range saturates as int64 (and then fails a range check).
template <class R>
R LoadInteger(const char* p, const ValueType& t, bool swap) {
  const bool s = t.kind == ValueKind::kInt;
  switch (t.size) {
    case 1:
      return s ? R(LoadValue<int8_t>(p, swap)) : R(LoadValue<uint8_t>(p, swap));
    case 2:
      return s ? R(LoadValue<int16_t>(p, swap)) : R(LoadValue<uint16_t>(p, swap));
    case 4:
      return s ? R(LoadValue<int32_t>(p, swap)) : R(LoadValue<uint32_t>(p, swap));
    default: {
      if (s) return R(LoadValue<int64_t>(p, swap));
      const uint64_t u = LoadValue<uint64_t>(p, swap);
      if constexpr (std::is_integral_v<R>)
        return u > uint64_t(std::numeric_limits<int64_t>::max()) ? std::numeric_limits<R>::max()
                                                                 : R(u);
      return R(u);
    }
  }
}

// A float (4 or 8 bytes) or integer value as double.
inline double LoadDouble(const char* p, const ValueType& t, bool swap) {
  if (t.kind == ValueKind::kFloat)
    return t.size == 4 ? double(LoadValue<float>(p, swap)) : LoadValue<double>(p, swap);
  return LoadInteger<double>(p, t, swap);
}

// An integer value as int64.
inline int64_t LoadInt(const char* p, const ValueType& t, bool swap) {
  return LoadInteger<int64_t>(p, t, swap);
}

}  // namespace xmpvo
