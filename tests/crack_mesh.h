// SPDX-License-Identifier: Apache-2.0
// A test mesh shared by the audit suites: two cubes of 6 Kuhn tets side by side along y,
// the second mirrored in x, so that the common square y = 0 is split along different
// diagonals on its two sides: a non-conforming crack, whose coincident boundary faces are
// crossed at the same t.
#pragma once

#include <cstdint>
#include <utility>

#include <gtest/gtest.h>

#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/tet_mesh.h"

namespace xmpvo::test {

inline TetMesh CrackMesh() {
  static constexpr int kTet[6][4] = {{0, 1, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7},
                                     {0, 1, 5, 7}, {0, 4, 6, 7}, {0, 2, 3, 7}};
  RawMesh raw;
  raw.source = "crack";
  for (int cube = 0; cube < 2; ++cube)
    for (int c = 0; c < 8; ++c) {
      const double x = c & 1, y = (c >> 1) & 1, z = (c >> 2) & 1;
      for (double p : {cube == 0 ? x : 1 - x, cube == 0 ? y : y - 1, z}) raw.positions.push_back(p);
    }
  for (int cube = 0; cube < 2; ++cube)
    for (const auto& tet : kTet)
      for (int c : tet) raw.tets.push_back(static_cast<uint32_t>(8 * cube + c));
  Result<TetMesh> mesh = FinishMesh(std::move(raw));
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  return std::move(mesh).value();
}

}  // namespace xmpvo::test
