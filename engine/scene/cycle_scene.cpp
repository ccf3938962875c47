// SPDX-License-Identifier: Apache-2.0
// builtin:cycle: three disjoint cells whose behind relation has a cycle.
//
// Each cell is a long thin tetrahedron (a "stick"): stick 0 runs along x from -L to L on
// the line y = -d, with a horizontal edge across y at its low end (x = -L, z = -aL) and a
// vertical edge at its high end (x = L, z = aL), so its mid-height rises as z = a x.
// Sticks 1 and 2 are stick 0 turned 120 and 240 degrees about the z axis. Seen from above,
// the three lines y = -d (turned) bound an equilateral triangle; stick k crosses stick k+1
// at its own x = +sqrt(3) d, where it is high (z = +sqrt(3) a d), and stick k+1 meets that
// crossing at its x = -sqrt(3) d, where it is low (z = -sqrt(3) a d). So from an eye above
// the middle, (0, 0, 10), stick 0 hides part of stick 1, 1 part of 2 and 2 part of 0: no
// order of the three is back to front along every ray. The heights differ by 2 sqrt(3) a d
// = 1.04 at the crossings, far more than the sticks' thickness there, so they are disjoint.
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kHalfLength = 2.5;  // L
constexpr double kOffset = 1.0;      // d
constexpr double kSlope = 0.3;       // a
constexpr double kHalfWidth = 0.3;   // of the low end's horizontal edge
constexpr double kHalfHeight = 0.3;  // of the high end's vertical edge
constexpr double kCopySpacing = 7.0;

}  // namespace

RawMesh BuildCycle(const SceneArgs& args) {
  const uint64_t copies = std::max<uint64_t>(1, (args.cells + 1) / 3);
  const uint64_t per_row = static_cast<uint64_t>(std::ceil(std::sqrt(double(copies))));
  // Stick 0, ordered for positive orientation: det[p1-p0, p2-p0, p3-p0] = 8 w L h > 0.
  const double L = kHalfLength, d = kOffset, a = kSlope;
  const double stick[4][3] = {{-L, -d + kHalfWidth, -a * L},
                              {-L, -d - kHalfWidth, -a * L},
                              {L, -d, a * L - kHalfHeight},
                              {L, -d, a * L + kHalfHeight}};
  const double c = -0.5, s = std::sqrt(3.0) / 2;  // cos and sin of 120 degrees
  double sticks[3][4][3];
  for (int q = 0; q < 4; ++q) {
    const double* p = stick[q];
    for (int k = 0; k < 3; ++k) sticks[0][q][k] = p[k];
    sticks[1][q][0] = c * p[0] - s * p[1], sticks[1][q][1] = s * p[0] + c * p[1];
    sticks[2][q][0] = c * p[0] + s * p[1], sticks[2][q][1] = -s * p[0] + c * p[1];
    sticks[1][q][2] = sticks[2][q][2] = p[2];
  }

  RawMesh mesh;
  mesh.positions.resize(copies * 36);
  mesh.tets.resize(copies * 12);
  ParallelFor<uint64_t>(0, copies, 1024, [&](uint64_t copy) {
    const double ox = kCopySpacing * static_cast<double>(copy % per_row);
    const double oy = kCopySpacing * static_cast<double>(copy / per_row);
    double* p = &mesh.positions[36 * copy];
    for (int k = 0; k < 3; ++k)
      for (int q = 0; q < 4; ++q, p += 3) {
        p[0] = sticks[k][q][0] + ox, p[1] = sticks[k][q][1] + oy, p[2] = sticks[k][q][2];
      }
    for (uint32_t i = 0; i < 12; ++i)
      mesh.tets[12 * copy + i] = static_cast<uint32_t>(12 * copy + i);
  });
  AddField(&mesh, "scalar", [](double x, double y, double z) {
    return 0.5 + 0.5 * std::sin(0.9 * x + 0.4 * y) * std::cos(0.7 * y - z) + 0.3 * z;
  });
  mesh.notes.push_back("cycle: " + std::to_string(copies) + " copies of 3 sticks, " +
                       std::to_string(per_row) + " per row");
  return mesh;
}

}  // namespace xmpvo::scene_internal
