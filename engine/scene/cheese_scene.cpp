// SPDX-License-Identifier: Apache-2.0
// builtin:cheese: a box of unit cubes with closed spherical cavities.
//
// The box is divided into a x a x a slots (a^3 >= holes) and each hole takes a seeded slot,
// radius and centre inside it, keeping a margin of 1.5 cube widths from the slot walls. A
// removed tet (centroid inside the sphere) has its corners within 0.94 cube widths of its
// centroid, so every removed tet lies strictly inside its slot and away from the box
// faces: the cubes cut by any slot wall or box face keep all their tets (each Kuhn tet
// spans its cube from corner 0 to 7), which makes a connected frame of solid around every
// cavity and keeps cavities disjoint and enclosed.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMargin = 1.5;  // cube widths between a sphere and its slot walls
constexpr double kMinRadius = 1.0;
constexpr int kMinSlot = 5;  // 2 * (kMinRadius + kMargin)

// The seeded part of the layout, independent of the grid size.
struct HoleDraw {
  int slot;
  double u_radius, u_centre[3];
};

struct Sphere {
  double c[3], r;
};

int SlotsPerAxis(int holes) {
  int a = 1;
  while (a * a * a < holes) ++a;
  return a;
}

std::vector<HoleDraw> DrawHoles(int holes, uint64_t seed) {
  const int a = SlotsPerAxis(holes);
  Rng rng(seed);
  std::vector<int> slots(static_cast<size_t>(a * a * a));
  for (size_t i = 0; i < slots.size(); ++i) slots[i] = static_cast<int>(i);
  for (size_t i = slots.size(); i > 1; --i) std::swap(slots[i - 1], slots[rng.Below(i)]);
  std::vector<HoleDraw> draws(static_cast<size_t>(holes));
  for (int h = 0; h < holes; ++h) {
    HoleDraw& d = draws[static_cast<size_t>(h)];
    d.slot = slots[static_cast<size_t>(h)];
    d.u_radius = rng.Uniform();
    for (double& u : d.u_centre) u = rng.Uniform();
  }
  return draws;
}

// Spheres in grid units for an n x n x m box; needs min(n, m) >= kMinSlot * a.
std::vector<Sphere> PlaceHoles(const std::vector<HoleDraw>& draws, int a, int n, int m) {
  const double size[3] = {double(n) / a, double(n) / a, double(m) / a};
  const double r_max = std::min(size[0], size[2]) / 2 - kMargin;
  std::vector<Sphere> spheres;
  for (const HoleDraw& d : draws) {
    Sphere s;
    s.r = kMinRadius + (r_max - kMinRadius) * (0.35 + 0.65 * d.u_radius);
    const int slot[3] = {d.slot % a, d.slot / a % a, d.slot / (a * a)};
    for (int ax = 0; ax < 3; ++ax) {
      const double lo = slot[ax] * size[ax] + s.r + kMargin;
      const double hi = (slot[ax] + 1) * size[ax] - s.r - kMargin;
      s.c[ax] = lo + (hi - lo) * d.u_centre[ax];
    }
    spheres.push_back(s);
  }
  return spheres;
}

double PredictedTets(int n, int m, const std::vector<Sphere>& spheres) {
  double volume = double(n) * n * m;
  for (const Sphere& s : spheres) volume -= 4.0 / 3.0 * kPi * s.r * s.r * s.r;
  return 6 * volume;
}

// The n x n x m box whose predicted tet count is nearest `cells`, or false when none with
// room for the holes comes within 20%.
bool ChooseGrid(double cells, const std::vector<HoleDraw>& draws, int a, int* n, int* m,
                std::vector<Sphere>* spheres) {
  const int n0 = static_cast<int>(std::cbrt(cells / 6 / 0.88));
  double best = -1;
  for (int cn = std::max(kMinSlot * a, n0 - 3); cn <= n0 + 3; ++cn)
    for (int cm = std::max(kMinSlot * a, cn - 3); cm <= cn + 3; ++cm) {
      std::vector<Sphere> s = PlaceHoles(draws, a, cn, cm);
      const double err = std::abs(PredictedTets(cn, cm, s) - cells);
      if (best < 0 || err < best) {
        best = err, *n = cn, *m = cm;
        *spheres = std::move(s);
      }
    }
  return best >= 0 && best <= 0.2 * cells;
}

}  // namespace

RawMesh BuildCheese(const SceneArgs& args) {
  int holes = static_cast<int>(args.Int("holes", 8, 1, 1000));
  const double cells = static_cast<double>(args.cells);
  int n = 0, m = 0;
  std::vector<Sphere> spheres;
  std::vector<HoleDraw> draws = DrawHoles(holes, args.seed);
  if (!ChooseGrid(cells, draws, SlotsPerAxis(holes), &n, &m, &spheres)) {
    if (args.Has("holes")) {
      const int side = kMinSlot * SlotsPerAxis(holes);
      const double need =
          PredictedTets(side, side, PlaceHoles(draws, SlotsPerAxis(holes), side, side)) / 1.2;
      args.Fail("holes=" + std::to_string(holes) + " do not fit at cells=" +
                std::to_string(args.cells) + " (each hole needs a slot of " +
                std::to_string(kMinSlot) + " cubes; raise cells to at least " +
                std::to_string(static_cast<uint64_t>(std::ceil(need / 1000)) * 1000) +
                " or lower holes)");
    }
    holes = 1;  // the default 8 needs about 5000 cells
    draws = DrawHoles(holes, args.seed);
    XMPVO_CHECK(ChooseGrid(cells, draws, 1, &n, &m, &spheres));
  }

  KuhnGrid g;
  g.nx = g.ny = n;
  g.nz = m;
  RawMesh mesh;
  AppendKuhnGrid(
      g,
      [](uint64_t i, uint64_t j, uint64_t k, double* p) {
        p[0] = static_cast<double>(i), p[1] = static_cast<double>(j), p[2] = static_cast<double>(k);
      },
      [&](double x, double y, double z) {
        for (const Sphere& s : spheres) {
          const double dx = x - s.c[0], dy = y - s.c[1], dz = z - s.c[2];
          if (dx * dx + dy * dy + dz * dz < s.r * s.r) return false;
        }
        return true;
      },
      &mesh);
  AddBlobField(&mesh);
  mesh.notes.push_back("cheese: " + std::to_string(n) + "x" + std::to_string(n) + "x" +
                       std::to_string(m) + " cubes, " + std::to_string(holes) + " holes");
  return mesh;
}

}  // namespace xmpvo::scene_internal
