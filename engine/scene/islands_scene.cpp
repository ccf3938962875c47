// SPDX-License-Identifier: Apache-2.0
// builtin:islands: well separated, seeded, randomly rotated ellipsoids.
//
// Ellipsoids have semi-axes 0.6..1 and are placed so their bounding spheres are at least
// max(1, 2.5 h) apart. Each is cut from its own block of one global lattice of spacing h,
// with h chosen so the total volume makes about `cells` tets. The gap is more than the
// 2 x 0.94 h that kept tets' corners could reach across it, so islands share no vertex.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr uint64_t kMinTetsPerIsland = 150;

struct Ellipsoid {
  double c[3];
  double axis[3];    // semi-axes
  double rot[3][3];  // rows: the ellipsoid's axes in world coordinates
  double bound() const { return std::max({axis[0], axis[1], axis[2]}); }
  bool Contains(double x, double y, double z) const {
    const double d[3] = {x - c[0], y - c[1], z - c[2]};
    double s = 0;
    for (int a = 0; a < 3; ++a) {
      const double q = (rot[a][0] * d[0] + rot[a][1] * d[1] + rot[a][2] * d[2]) / axis[a];
      s += q * q;
    }
    return s < 1;
  }
};

// A uniformly random rotation from a random unit quaternion (rejection sampling keeps it to
// +-*/ and sqrt, which round the same everywhere).
void RandomRotation(Rng& rng, double r[3][3]) {
  double q[4], n2;
  do {
    n2 = 0;
    for (double& v : q) v = rng.Uniform(-1, 1), n2 += v * v;
  } while (n2 > 1 || n2 < 1e-4);
  const double s = 1 / std::sqrt(n2);
  const double w = q[0] * s, x = q[1] * s, y = q[2] * s, z = q[3] * s;
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = m[i][j];
}

// Draws the shapes, then places them with bounding spheres `gap` apart.
std::vector<Ellipsoid> DrawIslands(int count, Rng& rng) {
  std::vector<Ellipsoid> shapes(static_cast<size_t>(count));
  for (Ellipsoid& e : shapes) {
    for (double& a : e.axis) a = rng.Uniform(0.6, 1.0);
    RandomRotation(rng, e.rot);
  }
  return shapes;
}

void PlaceIslands(double gap, Rng& rng, std::vector<Ellipsoid>& shapes) {
  const double count = static_cast<double>(shapes.size());
  // Random sequential placement in a cube of side L, enlarged until everything fits.
  double side = (2 + 2 * gap) * std::cbrt(count) + 2;
  for (;;) {
    bool placed_all = true;
    for (size_t i = 0; i < shapes.size() && placed_all; ++i) {
      Ellipsoid& e = shapes[i];
      bool placed = false;
      for (int attempt = 0; attempt < 1000 && !placed; ++attempt) {
        for (double& c : e.c) c = rng.Uniform(e.bound(), side - e.bound());
        placed = true;
        for (size_t j = 0; j < i && placed; ++j) {
          double d2 = 0;
          for (int a = 0; a < 3; ++a) d2 += (e.c[a] - shapes[j].c[a]) * (e.c[a] - shapes[j].c[a]);
          const double min_d = e.bound() + shapes[j].bound() + gap;
          placed = d2 >= min_d * min_d;
        }
      }
      placed_all = placed;
    }
    if (placed_all) return;
    side *= 1.2;
  }
}

}  // namespace

RawMesh BuildIslands(const SceneArgs& args) {
  const int count = static_cast<int>(args.Int("islands", 5, 1, 64));
  if (args.cells < kMinTetsPerIsland * static_cast<uint64_t>(count))
    args.Fail("islands=" + std::to_string(count) + " needs cells >= " +
              std::to_string(kMinTetsPerIsland * static_cast<uint64_t>(count)) + " (" +
              std::to_string(kMinTetsPerIsland) + " per island; raise cells or lower islands)");
  Rng rng(args.seed);
  std::vector<Ellipsoid> shapes = DrawIslands(count, rng);
  double volume = 0;
  for (const Ellipsoid& e : shapes) volume += 4.0 / 3.0 * kPi * e.axis[0] * e.axis[1] * e.axis[2];
  const double h = std::cbrt(6 * volume / static_cast<double>(args.cells));
  PlaceIslands(std::max(1.0, 2.5 * h), rng, shapes);

  RawMesh mesh;
  for (const Ellipsoid& e : shapes) {
    // This island's block of the global lattice, one spare layer around its bounding sphere.
    int64_t lo[3];
    int n[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<int64_t>(std::floor((e.c[a] - e.bound()) / h)) - 1;
      const int64_t hi = static_cast<int64_t>(std::ceil((e.c[a] + e.bound()) / h)) + 1;
      n[a] = static_cast<int>(hi - lo[a]);
    }
    KuhnGrid g;
    g.nx = n[0], g.ny = n[1], g.nz = n[2];
    AppendKuhnGrid(
        g,
        [&](uint64_t i, uint64_t j, uint64_t k, double* p) {
          p[0] = static_cast<double>(lo[0] + static_cast<int64_t>(i)) * h;
          p[1] = static_cast<double>(lo[1] + static_cast<int64_t>(j)) * h;
          p[2] = static_cast<double>(lo[2] + static_cast<int64_t>(k)) * h;
        },
        [&](double x, double y, double z) { return e.Contains(x, y, z); }, &mesh);
  }
  AddBlobField(&mesh);
  char note[120];
  std::snprintf(note, sizeof note, "islands: %d ellipsoids, lattice spacing %g", count, h);
  mesh.notes.push_back(note);
  return mesh;
}

}  // namespace xmpvo::scene_internal
