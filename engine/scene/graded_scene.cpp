// SPDX-License-Identifier: Apache-2.0
// builtin:graded: the paper's F117 difficulty in miniature. A box whose grid lines are
// graded per axis toward the centre, x_i = L g(i/n) with
//   g(t) = 1/2 + A sinh(beta (t - 1/2)),  A = 1/(2 sinh(beta/2)),  cosh(beta/2) = ratio,
// so the widest cell (at the faces) is `ratio` times the narrowest (at the centre, in the
// fine-grid limit), and a small spherical cavity at the centre: every non-hull boundary
// facet is among the finest cells, and all of them project into one small area of the
// screen.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {

RawMesh BuildGraded(const SceneArgs& args) {
  const double ratio = args.Real("ratio", 50, 1, 1000);
  const double beta = 2 * std::acosh(ratio);
  const double amp = beta > 1e-6 ? 0.5 / std::sinh(beta / 2) : 0;
  auto grade = [&](double t) { return beta > 1e-6 ? 0.5 + amp * std::sinh(beta * (t - 0.5)) : t; };

  KuhnGrid g;
  ChooseBoxGrid(static_cast<double>(args.cells) / 0.99, &g.nx, &g.nz);  // cavity ~1%
  g.ny = g.nx;
  const int n = g.nx, m = g.nz;
  // The cavity spans 10% of the grid lines on either side of the centre, at least 1.2 lines
  // so it is never empty. Along each axis its tets' corners stay within t_radius * n + 0.75
  // lines of the centre, short of the faces when n >= 4 (cells >= 1000 gives n, m >= 4).
  XMPVO_CHECK_GE(std::min(n, m), 4);
  const double t_radius = std::max(0.1, 1.2 / std::min(n, m));
  const double radius = std::min(n, m) * (grade(0.5 + t_radius) - 0.5);
  const double centre[3] = {n / 2.0, n / 2.0, m / 2.0};

  RawMesh mesh;
  AppendKuhnGrid(
      g,
      [&](uint64_t i, uint64_t j, uint64_t k, double* p) {
        p[0] = n * grade(static_cast<double>(i) / n);
        p[1] = n * grade(static_cast<double>(j) / n);
        p[2] = m * grade(static_cast<double>(k) / m);
      },
      [&](double x, double y, double z) {
        const double dx = x - centre[0], dy = y - centre[1], dz = z - centre[2];
        return dx * dx + dy * dy + dz * dz >= radius * radius;
      },
      &mesh);
  // Blobs over the box plus shells around the cavity, so the fine region has detail too.
  AddField(&mesh, "scalar", [&](double x, double y, double z) {
    const double dx = x - centre[0], dy = y - centre[1], dz = z - centre[2];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz) / radius;
    constexpr double kPi = 3.14159265358979323846;
    return BlobField(x / n, y / n, z / m) + 0.6 * std::cos(kPi * r) * std::exp(-r / 3);
  });
  char note[160];
  std::snprintf(note, sizeof note, "graded: %dx%dx%d cubes, ratio %g, cavity radius %g", n, n, m,
                ratio, radius);
  mesh.notes.push_back(note);
  return mesh;
}

}  // namespace xmpvo::scene_internal
