// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/sort_types.h"

namespace xmpvo {

namespace {
constexpr SortMethod kMethods[] = {SortMethod::kCentroid, SortMethod::kMpvo, SortMethod::kMpvonc,
                                   SortMethod::kXmpvo, SortMethod::kBrute};
}

const char* SortMethodName(SortMethod m) {
  switch (m) {
    case SortMethod::kCentroid:
      return "centroid";
    case SortMethod::kMpvo:
      return "mpvo";
    case SortMethod::kMpvonc:
      return "mpvonc";
    case SortMethod::kXmpvo:
      return "xmpvo";
    case SortMethod::kBrute:
      return "brute";
  }
  return "?";
}

Result<SortMethod> ParseSortMethod(std::string_view name) {
  for (SortMethod m : kMethods)
    if (name == SortMethodName(m)) return m;
  return Status::Error("unknown sort method '" + std::string(name) +
                       "' (methods: centroid, mpvo, mpvonc, xmpvo, brute)");
}

}  // namespace xmpvo
