// SPDX-License-Identifier: Apache-2.0
// A method as the benchmark jobs name it: a sorter with its parameters under a label, e.g.
// "xmpvo-g64" (xmpvo on a 64 x 64 grid) or "xmpvo-adaptive", or "vtk" (VTK's
// vtkCellCenterDepthSort, timed by the optional xmpvo_vtk_bench executable).
#pragma once

#include <string>
#include <vector>

#include "engine/sort/sort_types.h"
#include "engine/util/status.h"

namespace xmpvo {

struct BenchMethod {
  std::string label;  // as printed and written to CSV
  SortParams params;
  bool vtk = false;  // VTK's sort through xmpvo_vtk_bench (params unused)
};

// Accepted names: centroid, mpvo, mpvonc, brute, xmpvo (= xmpvo-g20), xmpvo-gN (N 1..4096),
// xmpvo-adaptive, vtk. The error lists them.
Result<BenchMethod> ParseBenchMethod(const std::string& name);

// centroid, mpvo, mpvonc, xmpvo-g10, xmpvo-g20, xmpvo-g64, xmpvo-adaptive, brute.
std::vector<BenchMethod> DefaultBenchMethods();

}  // namespace xmpvo
