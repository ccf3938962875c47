// SPDX-License-Identifier: Apache-2.0
// Exact convex hull classification of boundary facets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace xmpvo {

// For each triangle (3 vertex indices into `positions`, x,y,z per vertex, oriented so
// that its normal (b-a) x (c-a) points out of the mesh), returns 1 when the triangle lies
// in the boundary of the convex hull of all the triangles' vertices with its outward
// normal pointing out of the hull, else 0. Decided with exact predicates only: a triangle
// on a hull face, even one of many coplanar triangles tiling that face, is 1; a triangle
// whose plane has some vertex strictly on its outer side is 0. When all vertices are
// coplanar (no 3D hull) every triangle is 0.
std::vector<uint8_t> TrianglesOnConvexHull(const double* positions, const uint32_t* triangles,
                                           size_t num_triangles);

}  // namespace xmpvo
