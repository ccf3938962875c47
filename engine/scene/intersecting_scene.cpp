// SPDX-License-Identifier: Apache-2.0
// builtin:intersecting: corrupt data, cells that pass through each other.
//
// Each pair is a stick along x, (-L, -+w, 0) and (L, 0, -+w) (a horizontal edge across y at
// its low end, a vertical edge at its high end), and the same stick turned 90 degrees about
// z. Both contain the box |x|, |y|, |z| < w/4 around their crossing at the origin, so
// no visibility order of the two exists for the rays through it, and no valid mesh has
// them: a sorter can only detect and report it. cells=N makes about N/2 pairs, pair (i, j)
// at (7i, 7j, 0), each seen from above by (7i, 7j, 10).
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kHalfLength = 2.5;  // L
constexpr double kHalfWidth = 0.6;   // w
constexpr double kCopySpacing = 7.0;

}  // namespace

RawMesh BuildIntersecting(const SceneArgs& args) {
  const uint64_t pairs = std::max<uint64_t>(1, args.cells / 2);
  const uint64_t per_row = static_cast<uint64_t>(std::ceil(std::sqrt(double(pairs))));
  const double L = kHalfLength, w = kHalfWidth;
  // Ordered for positive orientation: det[p1-p0, p2-p0, p3-p0] = 8 L w^2 > 0.
  const double stick[4][3] = {{-L, w, 0}, {-L, -w, 0}, {L, 0, -w}, {L, 0, w}};
  RawMesh mesh;
  for (uint64_t pair = 0; pair < pairs; ++pair) {
    const double ox = kCopySpacing * double(pair % per_row);
    const double oy = kCopySpacing * double(pair / per_row);
    for (int turned = 0; turned < 2; ++turned) {
      const uint64_t base = mesh.num_vertices();
      for (const auto& p : stick) {
        // A quarter turn about z, (x, y) -> (-y, x), keeps the orientation.
        const double x = turned ? -p[1] : p[0], y = turned ? p[0] : p[1];
        mesh.positions.insert(mesh.positions.end(), {x + ox, y + oy, p[2]});
      }
      for (uint64_t k = 0; k < 4; ++k) mesh.tets.push_back(static_cast<uint32_t>(base + k));
    }
  }
  AddField(&mesh, "scalar", [](double x, double y, double z) {
    return 0.5 + 0.4 * std::sin(0.8 * x) * std::cos(0.6 * y) + 0.2 * z;
  });
  mesh.notes.push_back("intersecting: " + std::to_string(pairs) + " pairs of crossing sticks");
  return mesh;
}

}  // namespace xmpvo::scene_internal
