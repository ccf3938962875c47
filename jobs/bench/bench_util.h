// SPDX-License-Identifier: Apache-2.0
// What the benchmarks share: the views they time, the machine they name, medians.
#pragma once

#include <string>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"

namespace xmpvo {

// `n` eyes on a circle around the mesh at twice its bounding radius, slightly above it,
// off the axes and the mesh's symmetry planes. `centre` receives the bounding-box centre.
std::vector<Vec3> OrbitEyes(const TetMesh& mesh, int n, Vec3* centre = nullptr);

// The CPU model from /proc/cpuinfo, for the line above every table of numbers.
std::string CpuName();

double Median(std::vector<double> v);

}  // namespace xmpvo
