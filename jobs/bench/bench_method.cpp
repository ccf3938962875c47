// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/bench_method.h"

#include <charconv>

namespace xmpvo {

Result<BenchMethod> ParseBenchMethod(const std::string& name) {
  BenchMethod m;
  m.label = name;
  if (name == "vtk") {
    m.vtk = true;
    return m;
  }
  if (name == "xmpvo") {
    m.label = "xmpvo-g20";
    return m;
  }
  if (name == "xmpvo-adaptive") {
    m.params.adaptive = true;
    return m;
  }
  if (name.rfind("xmpvo-g", 0) == 0) {
    const char* begin = name.data() + 7;
    const char* end = name.data() + name.size();
    uint32_t grid = 0;
    auto [p, ec] = std::from_chars(begin, end, grid);
    if (begin != end && ec == std::errc() && p == end && grid >= 1 && grid <= 4096) {
      m.params.grid = grid;
      return m;
    }
  }
  Result<SortMethod> method = ParseSortMethod(name);
  if (!method.ok() || method.value() == SortMethod::kXmpvo)
    return Status::Error("unknown method '" + name +
                         "' (methods: centroid, mpvo, mpvonc, xmpvo, xmpvo-gN with N 1..4096, "
                         "xmpvo-adaptive, brute, vtk)");
  m.params.method = method.value();
  return m;
}

std::vector<BenchMethod> DefaultBenchMethods() {
  std::vector<BenchMethod> out;
  for (const char* name : {"centroid", "mpvo", "mpvonc", "xmpvo-g10", "xmpvo-g20", "xmpvo-g64",
                           "xmpvo-adaptive", "brute"})
    out.push_back(ParseBenchMethod(name).value());
  return out;
}

}  // namespace xmpvo
