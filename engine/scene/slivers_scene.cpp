// SPDX-License-Identifier: Apache-2.0
// builtin:slivers: ill-shaped cells, where predicates see nearly coplanar planes.
//
// Three disjoint parts:
//  * a lattice of free cells, each a sliver or a needle, randomly turned. A sliver is two
//    crossing edges of length 2, 2*flat apart: (+-1, 0, flat), (0, +-1, -flat), four
//    vertices near a circle, volume 4*flat/3. A needle is a triangle of circumradius flat
//    at z = -1 and a vertex at z = +1. Both fit in a ball of radius sqrt(1 + 0.5^2) < 1.12
//    around their centre, and sites are kSpacing = 2.3 apart, so no two cells meet, while
//    from any direction their projections overlap (the sorters need boundary arcs).
//  * a slab under the lattice (its top 1.3 below the lowest centres, clear of every free
//    cell): a Kuhn grid of 8 x 8 x 1 cubes, each s x s x flat*s: flat cells sharing faces
//    (MPVO arcs across nearly coplanar faces).
//  * a bundle beside the lattice: a Kuhn grid of 2 x 2 x 12 cubes of flat*s x flat*s x s:
//    needle cells sharing faces.
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/geometry/predicates.h"
#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kSpacing = 2.3;
constexpr int kSlabCubes = 8, kBundleCubes = 2, kBundleLength = 12;
constexpr uint64_t kSlabTets = 6 * kSlabCubes * kSlabCubes;
constexpr uint64_t kBundleTets = 6 * kBundleCubes * kBundleCubes * kBundleLength;

// A uniformly random rotation (Shoemake's quaternion), as a row-major 3 x 3 matrix.
void RandomRotation(Rng& rng, double r[9]) {
  const double u1 = rng.Uniform(), u2 = 2 * M_PI * rng.Uniform(), u3 = 2 * M_PI * rng.Uniform();
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double w = a * std::sin(u2), x = a * std::cos(u2), y = b * std::sin(u3),
               z = b * std::cos(u3);
  r[0] = 1 - 2 * (y * y + z * z), r[1] = 2 * (x * y - w * z), r[2] = 2 * (x * z + w * y);
  r[3] = 2 * (x * y + w * z), r[4] = 1 - 2 * (x * x + z * z), r[5] = 2 * (y * z - w * x);
  r[6] = 2 * (x * z - w * y), r[7] = 2 * (y * z + w * x), r[8] = 1 - 2 * (x * x + y * y);
}

}  // namespace

RawMesh BuildSlivers(const SceneArgs& args) {
  const double flat = args.Real("flat", 1e-3, 1e-6, 0.5);
  if (args.cells < kSlabTets + kBundleTets + 8)
    args.Fail("cells=" + std::to_string(args.cells) + " is too small (at least " +
              std::to_string(kSlabTets + kBundleTets + 8) + ")");
  const uint64_t free_cells = args.cells - kSlabTets - kBundleTets;
  const int q = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(free_cells))));
  const double extent = kSpacing * q;  // the lattice spans [-kSpacing/2, extent - kSpacing/2]

  RawMesh mesh;
  Rng rng(args.seed);
  for (uint64_t i = 0; i < free_cells; ++i) {
    const double centre[3] = {kSpacing * double(i % q), kSpacing * double(i / q % q),
                              kSpacing * double(i / (uint64_t(q) * q))};
    double local[4][3];
    if (rng.Below(2) == 0) {
      const double s[4][3] = {{1, 0, flat}, {-1, 0, flat}, {0, 1, -flat}, {0, -1, -flat}};
      std::copy(&s[0][0], &s[0][0] + 12, &local[0][0]);
    } else {
      for (int k = 0; k < 3; ++k) {
        const double a = 2 * M_PI * k / 3;
        local[k][0] = flat * std::cos(a), local[k][1] = flat * std::sin(a), local[k][2] = -1;
      }
      local[3][0] = local[3][1] = 0, local[3][2] = 1;
    }
    double r[9];
    RandomRotation(rng, r);
    const uint64_t base = mesh.num_vertices();
    for (const auto& p : local)
      for (int k = 0; k < 3; ++k)
        mesh.positions.push_back(centre[k] + r[3 * k] * p[0] + r[3 * k + 1] * p[1] +
                                 r[3 * k + 2] * p[2]);
    uint32_t t[4] = {uint32_t(base), uint32_t(base + 1), uint32_t(base + 2), uint32_t(base + 3)};
    const double* p = mesh.positions.data();
    const int o = Orient3d(p + 3 * t[0], p + 3 * t[1], p + 3 * t[2], p + 3 * t[3]);
    XMPVO_CHECK(o != 0);
    if (o < 0) std::swap(t[1], t[2]);
    mesh.tets.insert(mesh.tets.end(), t, t + 4);
  }

  // The slab: as wide as the lattice, its top 1.3 below the lowest centres.
  const double lo = -kSpacing / 2, s_slab = extent / kSlabCubes;
  KuhnGrid slab;
  slab.nx = slab.ny = kSlabCubes;
  slab.nz = 1;
  AppendKuhnGrid(
      slab,
      [&](uint64_t i, uint64_t j, uint64_t k, double* p) {
        p[0] = lo + s_slab * double(i), p[1] = lo + s_slab * double(j);
        p[2] = -1.3 - flat * s_slab * (1 - double(k));
      },
      [](double, double, double) { return true; }, &mesh);

  // The bundle: standing beside the lattice, as tall as it.
  const double s_bundle = extent / kBundleLength;
  KuhnGrid bundle;
  bundle.nx = bundle.ny = kBundleCubes;
  bundle.nz = kBundleLength;
  AppendKuhnGrid(
      bundle,
      [&](uint64_t i, uint64_t j, uint64_t k, double* p) {
        p[0] = extent + flat * s_bundle * double(i);
        p[1] = extent / 2 + flat * s_bundle * double(j);
        p[2] = lo + s_bundle * double(k);
      },
      [](double, double, double) { return true; }, &mesh);

  AddBlobField(&mesh);
  mesh.notes.push_back("slivers: " + std::to_string(free_cells) + " free cells on a " +
                       std::to_string(q) + "^3 lattice, a slab of " + std::to_string(kSlabTets) +
                       " flat tets and a bundle of " + std::to_string(kBundleTets) +
                       " needle tets");
  return mesh;
}

}  // namespace xmpvo::scene_internal
