// SPDX-License-Identifier: Apache-2.0
// builtin:rings: a chain of interlocked solid tori, each a swept structured grid.
//
// Ring r has core radius R = 7 and tube radius 1; it lies in the xy plane for even r and in
// the xz plane for odd r, centred at (r d, 0, 0) less the chain's half length, d = 4R/3.
// Neighbours are linked (each core passes through the other's disc at distance d - R = R/3
// from its centre) with core circles 2R - d = 2R/3 apart; rings two apart are coplanar with
// cores 2d - 2R = 2R/3 apart too. So every pair of tubes is 2R/3 - 2 = 2.67 tube radii
// apart, less at most 2 x 0.2 where straight chords cut the inner walls at 12 angle steps:
// over 2 cross-section cells (at most one tube radius) even at the coarsest grid.
//
// A ring's grid is s x u x t: u the angle around the ring (periodic), (s, t) in [-1, 1]^2
// mapped onto the unit disc by the radial stretch q -> q max(|s|, |t|) / |q|, whose
// Jacobian is positive everywhere. The cross-section split is mirrored about s = 0 and t = 0
// so every square's diagonal points away from the centre: the corner squares, whose three
// outer corners land on the circle, are then never split along the flat outer triangle.
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRingRadius = 7, kTubeRadius = 1;
constexpr double kSpacing = 4 * kRingRadius / 3;
constexpr int kMinAngleCells = 12;

}  // namespace

RawMesh BuildRings(const SceneArgs& args) {
  const int count = static_cast<int>(args.Int("rings", 3, 2, 64));
  const double per_ring = static_cast<double>(args.cells) / count;
  // Cubical cells: cross-section cell a/m, angular 2 pi R / nu with nu ~ 2 pi R m / a.
  const double cells_per_m3 = 24 * 2 * kPi * kRingRadius / kTubeRadius;
  const int m = std::max(1, static_cast<int>(std::lround(std::cbrt(per_ring / cells_per_m3))));
  const int nu = std::max(kMinAngleCells, static_cast<int>(std::lround(per_ring / (24.0 * m * m))));

  KuhnGrid g;
  g.nx = g.nz = 2 * m;
  g.ny = nu;
  g.periodic_y = true;
  g.mirror_x = g.mirror_z = true;
  RawMesh mesh;
  for (int r = 0; r < count; ++r) {
    const double shift = (r - (count - 1) / 2.0) * kSpacing;
    AppendKuhnGrid(
        g,
        [&](uint64_t i, uint64_t j, uint64_t k, double* p) {
          const double s = -1 + static_cast<double>(i) / m, t = -1 + static_cast<double>(k) / m;
          const double len = std::sqrt(s * s + t * t);
          const double stretch = len > 0 ? std::max(std::abs(s), std::abs(t)) / len : 0;
          const double u = 2 * kPi * static_cast<double>(j) / nu;
          const double rho = kRingRadius + kTubeRadius * s * stretch;
          const double x = rho * std::cos(u), y = rho * std::sin(u), z = kTubeRadius * t * stretch;
          // Odd rings are turned a quarter about the x axis: (x, y, z) -> (x, -z, y).
          p[0] = x + shift;
          p[1] = (r % 2) ? -z : y;
          p[2] = (r % 2) ? y : z;
        },
        [](double, double, double) { return true; }, &mesh);
  }
  AddBlobField(&mesh);
  mesh.notes.push_back("rings: " + std::to_string(count) + " tori of " + std::to_string(nu) +
                       " x " + std::to_string(2 * m) + " x " + std::to_string(2 * m) + " cubes");
  return mesh;
}

}  // namespace xmpvo::scene_internal
