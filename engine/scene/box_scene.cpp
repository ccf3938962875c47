// SPDX-License-Identifier: Apache-2.0
// builtin:box: the tetrahedralized rectilinear grid, the paper's convex case.
#include <string>

#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {

RawMesh BuildBox(const SceneArgs& args) {
  KuhnGrid g;
  ChooseBoxGrid(static_cast<double>(args.cells), &g.nx, &g.nz);
  g.ny = g.nx;
  RawMesh mesh;
  // Integer coordinates: tests put the eye exactly on grid planes.
  AppendKuhnGrid(
      g,
      [](uint64_t i, uint64_t j, uint64_t k, double* p) {
        p[0] = static_cast<double>(i), p[1] = static_cast<double>(j), p[2] = static_cast<double>(k);
      },
      [](double, double, double) { return true; }, &mesh);
  AddBlobField(&mesh);
  mesh.notes.push_back("box: " + std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" +
                       std::to_string(g.nz) + " cubes");
  return mesh;
}

}  // namespace xmpvo::scene_internal
