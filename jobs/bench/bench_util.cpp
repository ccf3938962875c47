// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/bench_util.h"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace xmpvo {

std::vector<Vec3> OrbitEyes(const TetMesh& mesh, int n, Vec3* centre) {
  const auto [lo, hi] = VertexBounds(mesh);
  const Vec3 c = Scale(Add(lo, hi), 0.5);
  if (centre) *centre = c;
  const double r = Length(Sub(hi, lo));  // twice the bounding radius
  std::vector<Vec3> eyes;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * (i + 0.123) / n;
    eyes.push_back({c[0] + r * std::cos(a), c[1] + r * std::sin(a), c[2] + 0.37 * r});
  }
  return eyes;
}

std::string CpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

}  // namespace xmpvo
